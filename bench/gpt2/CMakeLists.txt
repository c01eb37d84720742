# Not part of ctest: run build/bin/bench_gpt2 by hand (bench/RESULTS.md).
if(MIC_WITH_TORCH)
  add_executable(bench_gpt2 gpt2_bench.cpp ${PROJECT_SOURCE_DIR}/plugins/lm/gpt2/gpt2_model.cpp)
  target_link_libraries(bench_gpt2 PRIVATE mic::formats ${TORCH_LIBRARIES})
  target_include_directories(bench_gpt2 PRIVATE ${PROJECT_SOURCE_DIR}/plugins/lm/gpt2 ${PROJECT_SOURCE_DIR}/tests/plugins/lm/gpt2)
  target_compile_options(bench_gpt2 PRIVATE ${MIC_WARNINGS})
  target_compile_definitions(bench_gpt2 PRIVATE MIC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
