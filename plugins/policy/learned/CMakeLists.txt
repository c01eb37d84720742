# The model, its checkpoints and its TorchScript export, compiled once for the
# plugin and for the mic-learned-export tool.
add_library(mic_learned_model OBJECT model.cpp agent.cpp export.cpp)
target_link_libraries(mic_learned_model PRIVATE mic_interfaces mic::learned_inputs ${TORCH_LIBRARIES})
target_compile_options(mic_learned_model PRIVATE ${MIC_WARNINGS})
set_target_properties(mic_learned_model PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden
                      VISIBILITY_INLINES_HIDDEN ON)

mic_plugin(learned.cpp TORCH SOURCES dataset.cpp trainer.cpp $<TARGET_OBJECTS:mic_learned_model>
           LIBS mic::base mic::features mic::formats mic::navigation mic::reverie mic::text mic::learned_inputs
                mic::torch_device)

# mic-learned-export MODEL_FOLDER OUTPUT.pt (export.hpp): a finished model for policy/torchscript.
add_executable(mic-learned-export export_main.cpp $<TARGET_OBJECTS:mic_learned_model>)
target_link_libraries(mic-learned-export PRIVATE mic_interfaces mic::learned_inputs mic::base ${TORCH_LIBRARIES})
target_compile_options(mic-learned-export PRIVATE ${MIC_WARNINGS})
install(TARGETS mic-learned-export RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
