mic_core_area(runner DEPS mic_records mic_world mic_stats mic_plugin_registry mic_lm_cache mic_base yaml-cpp Threads::Threads)
