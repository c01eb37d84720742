# `mic train` and the model preparer of `mic run` (core/training), through
# the real path, on the runner's fixture world with a train split and its
# trainable fixture policy (test-walker with trainable: true).
mic_test(test_train_cell test_train_cell.cpp LIBS mic_training mic_runner)
target_include_directories(test_train_cell PRIVATE ${PROJECT_SOURCE_DIR}/tests/core/runner)
target_compile_definitions(test_train_cell PRIVATE
  MIC_RUNNER_FIXTURE_PLUGINS="${CMAKE_BINARY_DIR}/tests/core/runner/fixture_plugins")
add_dependencies(test_train_cell mic mic_planner_hli mic_test_fixture_walker_policy mic_test_fixture_rooms_perceiver)
# The synthetic REVERIE-style training episodes (unit, and on ../shared/data).
mic_test(test_synthetic_episodes test_synthetic_episodes.cpp LIBS mic_training)
# The training world's splits on ../shared/data (synthetic, R2R).
mic_test(test_training_world test_training_world.cpp LIBS mic_training)
