# `mic report`'s folder against reading the run's episode files alone,
# measured in the same run.
add_executable(bench_report bench_report.cpp)
target_link_libraries(bench_report PRIVATE mic_report)
target_compile_options(bench_report PRIVATE ${MIC_WARNINGS})
