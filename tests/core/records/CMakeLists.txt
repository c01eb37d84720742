# The episode record's codec and the episode log's readers.
mic_test(test_records test_episode_record.cpp test_episode_log.cpp LIBS mic_records)
target_compile_definitions(test_records PRIVATE MIC_RECORDS_FIXTURES="${CMAKE_CURRENT_SOURCE_DIR}/fixtures")
