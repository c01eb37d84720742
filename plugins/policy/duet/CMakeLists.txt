# DUET's model (GlocalTextPathNavCMT, model.hpp) and its checkpoints, compiled
# once for the plugin and for the mic-duet-forward tool.
add_library(mic_duet_model OBJECT config.cpp model_layers.cpp model.cpp checkpoint.cpp forward_io.cpp)
target_link_libraries(mic_duet_model PRIVATE mic_interfaces mic::base mic::formats ${TORCH_LIBRARIES})
target_compile_options(mic_duet_model PRIVATE ${MIC_WARNINGS})
set_target_properties(mic_duet_model PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden
                      VISIBILITY_INLINES_HIDDEN ON)

# DUET's REVERIE agent (geometry, graph map, the batched rollout), compiled
# once for the plugin and its tests (a trainer reuses the rollout).
add_library(mic_duet_agent OBJECT geometry.cpp graph_map.cpp rollout.cpp)
target_link_libraries(mic_duet_agent PRIVATE mic_interfaces mic::base mic::features ${TORCH_LIBRARIES})
target_compile_options(mic_duet_agent PRIVATE ${MIC_WARNINGS})
set_target_properties(mic_duet_agent PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden
                      VISIBILITY_INLINES_HIDDEN ON)

# The duet policy plugin: the agent, its fine-tuning (trainer.*,
# train_rollout.*, teacher.*) and the model objects.
mic_plugin(duet.cpp TORCH SOURCES teacher.cpp train_rollout.cpp trainer.cpp
           $<TARGET_OBJECTS:mic_duet_agent> $<TARGET_OBJECTS:mic_duet_model>
           LIBS mic::base mic::formats mic::features mic::tokenizers)

# mic-duet-forward: the three forward modes on named tensors (forward_io.hpp),
# for scripts/duet_parity.py and bench/bench_duet.py.
add_executable(mic-duet-forward forward_main.cpp $<TARGET_OBJECTS:mic_duet_model>)
target_link_libraries(mic-duet-forward PRIVATE mic_interfaces mic::base mic::formats ${TORCH_LIBRARIES})
target_compile_options(mic-duet-forward PRIVATE ${MIC_WARNINGS})
install(TARGETS mic-duet-forward RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
