mic_core_area(lm_cache DEPS mic_base SQLite::SQLite3 Threads::Threads)
