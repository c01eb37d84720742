# The runner's tests. They run on a fixture world the tests write and on
# fixture plugins (fixtures/), built into this folder, not the real plugin
# folder, so that `mic plugins` never lists them.
mic_test(test_runner test_experiment.cpp test_runner.cpp test_cli.cpp test_failures.cpp test_report.cpp
         test_code_identity.cpp test_episode_keys.cpp
         test_lm_accounting.cpp test_lm_cache_runs.cpp LIBS mic_runner)
mic_test(test_table test_table.cpp LIBS mic_runner)
mic_test(test_progress test_progress.cpp LIBS mic_runner)
mic_test(test_crash_journal test_crash_journal.cpp LIBS mic_runner)
mic_test(test_configs test_configs.cpp LIBS mic_runner)

# Experiment files' cell names and labels, and command-line overrides (on
# the real plugins and the fixtures below).
mic_test(test_experiment_files test_experiment_names.cpp test_experiment_overrides.cpp LIBS mic_runner mic_report)
target_compile_definitions(test_experiment_files PRIVATE
  MIC_RUNNER_FIXTURE_PLUGINS="${CMAKE_CURRENT_BINARY_DIR}/fixture_plugins")
add_dependencies(test_experiment_files mic mic_planner_hli mic_policy_oracle mic_planner_python)

# Integration: the main job's config end to end on a few real val_seen
# episodes per cell, scored against the world tests' reference scorer.
mic_test(test_config_runs test_config_runs.cpp LIBS mic_runner)
target_include_directories(test_config_runs PRIVATE ${PROJECT_SOURCE_DIR}/tests/core/world)
target_compile_definitions(test_config_runs PRIVATE MIC_CONFIGS_DIR="${PROJECT_SOURCE_DIR}/configs")
add_dependencies(test_config_runs mic_planner_hli mic_planner_gosp_prior mic_planner_sodp_retrieval
                 mic_perceiver_roasp_clip_labels mic_demo_selector_tfidf mic_policy_explorer)

set(MIC_PLUGIN_OUTPUT_DIR ${CMAKE_CURRENT_BINARY_DIR}/fixture_plugins)
unset(MIC_PLUGIN_INSTALL_DIR)
set(fixtures counting_lm lm_planner rooms_perceiver walker_policy probe_planner probe_policy)
foreach(f ${fixtures})
  mic_plugin(fixtures/${f}.cpp NAME mic_test_fixture_${f})
  add_dependencies(test_runner mic_test_fixture_${f})
  add_dependencies(test_experiment_files mic_test_fixture_${f})
endforeach()
target_compile_definitions(test_runner PRIVATE MIC_RUNNER_FIXTURE_PLUGINS="${MIC_PLUGIN_OUTPUT_DIR}"
                           MIC_TEST_VERSION="${PROJECT_VERSION}")
add_dependencies(test_runner mic mic_planner_hli mic_policy_oracle mic_perceiver_annotations mic_perceiver_none mic_lm_openai
                 mic_policy_random mic_policy_explorer mic_planner_gosp)
if(MIC_WITH_PYTHON)  # --dry-run imports Python classes (test_failures.cpp)
  add_dependencies(test_runner mic_planner_python mic_python_module)
  target_compile_definitions(test_runner PRIVATE MIC_TEST_HAS_PYTHON=1)
endif()
if(MIC_WITH_TORCH)  # --dry-run loads GPT-2 (test_failures.cpp)
  add_dependencies(test_runner mic_lm_gpt2)
  target_compile_definitions(test_runner PRIVATE MIC_TEST_HAS_GPT2=1)
endif()

# Every ready experiment in configs/ must expand and validate against the
# real plugins.
target_compile_definitions(test_configs PRIVATE MIC_CONFIGS_DIR="${PROJECT_SOURCE_DIR}/configs")
# Every shipped config is validated against every in-tree plugin.
get_property(in_tree_targets GLOBAL PROPERTY MIC_IN_TREE_PLUGINS)
add_dependencies(test_configs ${in_tree_targets})
