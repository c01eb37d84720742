# bench_selectors: every demonstration selector over all val_seen instructions
# and the MiC pool; also prints what each picks for one instruction (--show).
add_executable(bench_selectors bench_selectors.cpp)
target_link_libraries(bench_selectors PRIVATE mic_plugin_registry mic_world Boost::program_options)
# The tests' PluginContext and plugin loader, rather than a third copy of them.
target_include_directories(bench_selectors PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(bench_selectors PRIVATE MIC_TEST_DATA="${PROJECT_SOURCE_DIR}/../shared/data"
                           MIC_TEST_PLUGIN_DIR="${MIC_PLUGIN_OUTPUT_DIR}")
target_compile_options(bench_selectors PRIVATE ${MIC_WARNINGS})
add_dependencies(bench_selectors mic_demo_selector_tfidf mic_demo_selector_glove mic_demo_selector_fixed
                 mic_demo_selector_random)
if(TARGET mic_demo_selector_sentence_embedding)
  add_dependencies(bench_selectors mic_demo_selector_sentence_embedding)
endif()
