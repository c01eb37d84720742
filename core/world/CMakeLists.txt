mic_core_area(world DEPS mic_base yaml-cpp Threads::Threads xxhash)
# MatterSim's float32 arithmetic, rounding for rounding: no fused multiply-adds,
# and no SLP vectorizing (Debian 12's GCC 12.2 at -O2/-O3 drops the double ->
# float rounding of a position's x and y when both are converted back to
# double: (double)(float)d becomes d).
set_source_files_properties(mattersim.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off;-fno-tree-slp-vectorize")
