mic_core_area(world DEPS mic_common yaml-cpp Threads::Threads)
