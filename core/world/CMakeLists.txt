mic_core_area(world DEPS mic_base yaml-cpp Threads::Threads xxhash)
