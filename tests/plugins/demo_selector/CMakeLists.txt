# The selectors that need no model (tfidf, glove, fixed, random).
mic_test(test_selectors test_selectors.cpp LIBS mic_plugin_registry mic::formats)
add_dependencies(test_selectors mic_demo_selector_tfidf mic_demo_selector_glove mic_demo_selector_fixed
                 mic_demo_selector_random)
