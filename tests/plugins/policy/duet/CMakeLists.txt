# DUET's model port: parity with DUET's outputs (fixtures/, made by
# scripts/duet_parity.py), weights round trip and refused files, config errors.
mic_test(test_duet_model test_duet_model.cpp $<TARGET_OBJECTS:mic_duet_model>
         LIBS mic::base mic::formats ${TORCH_LIBRARIES})
target_include_directories(test_duet_model PRIVATE ${PROJECT_SOURCE_DIR}/plugins/policy/duet)
target_compile_definitions(test_duet_model PRIVATE MIC_DUET_FIXTURES="${CMAKE_CURRENT_SOURCE_DIR}/fixtures")
