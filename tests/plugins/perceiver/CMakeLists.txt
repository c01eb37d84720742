# The perceivers (none, roasp-clip-labels, annotations, roasp-clip), loaded as users run them.
mic_test(test_perceivers test_perceivers.cpp LIBS mic_plugin_registry mic::formats)
add_dependencies(test_perceivers mic_perceiver_none mic_perceiver_roasp_clip_labels mic_perceiver_annotations
                 mic_perceiver_roasp_clip)
