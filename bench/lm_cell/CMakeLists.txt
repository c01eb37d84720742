# Not part of ctest: bench/lm_cell/cell_throughput.py runs it (bench/RESULTS.md).
add_executable(bench_write_gpt2_124m write_gpt2_124m.cpp)
target_link_libraries(bench_write_gpt2_124m PRIVATE mic::formats nlohmann_json::nlohmann_json)
target_include_directories(bench_write_gpt2_124m PRIVATE ${PROJECT_SOURCE_DIR}/tests/plugins/lm/gpt2)
target_compile_options(bench_write_gpt2_124m PRIVATE ${MIC_WARNINGS})
