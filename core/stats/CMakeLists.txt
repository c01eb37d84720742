mic_core_area(stats)
