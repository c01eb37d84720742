mic_core_area(training DEPS mic_records mic_runner mic_world mic_plugin_registry mic_base mic_reverie mic_text yaml-cpp)
