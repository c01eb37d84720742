mic_core_area(lm_cache DEPS mic_common SQLite::SQLite3 Threads::Threads)
