# Loading the world and scoring val_seen, against straightforward reference
# code (tests/core/world/reference_scorer.hpp) measured in the same run.
if(benchmark_FOUND)
  add_executable(bench_world bench_world.cpp)
  target_link_libraries(bench_world PRIVATE mic_world benchmark::benchmark)
  target_include_directories(bench_world PRIVATE ${PROJECT_SOURCE_DIR}/tests/core/world)
  target_compile_options(bench_world PRIVATE ${MIC_WARNINGS})
  target_compile_definitions(bench_world PRIVATE MIC_BENCH_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
endif()
