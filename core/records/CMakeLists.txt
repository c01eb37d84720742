# The episode record (one type, one versioned codec) and the episode log's reader.
mic_core_area(records DEPS mic_world mic_lm_cache mic_base)
