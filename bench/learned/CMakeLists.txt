# The learned policy's speeds on the real data: teacher-forced decisions/s,
# optimiser updates/s, single-decision inference (as `mic run` acts) and
# batched rollouts (validation, DAgger). Compiles the plugin's sources in.
if(MIC_WITH_TORCH)
  set(learned_dir ${PROJECT_SOURCE_DIR}/plugins/policy/learned)
  add_executable(bench_learned bench_learned.cpp ${learned_dir}/dataset.cpp ${learned_dir}/trainer.cpp
                 $<TARGET_OBJECTS:mic_learned_model>)
  target_include_directories(bench_learned PRIVATE ${learned_dir})
  target_link_libraries(bench_learned PRIVATE mic_training mic_plugin_registry mic::base mic::formats mic::features mic::navigation mic::reverie mic::text mic::learned_inputs mic::torch_device ${TORCH_LIBRARIES})
  target_compile_options(bench_learned PRIVATE ${MIC_WARNINGS})
  target_compile_definitions(bench_learned PRIVATE MIC_BENCH_DATA="${PROJECT_SOURCE_DIR}/../shared/data"
                             MIC_BENCH_PLUGIN_DIR="${MIC_PLUGIN_OUTPUT_DIR}")
  add_dependencies(bench_learned mic_perceiver_roasp_clip_labels)
endif()
