# libs/navigation and the goal/step cues of libs/reverie that policies read.
mic_test(test_navigation test_navigation.cpp LIBS mic::navigation mic::reverie)
