# The report's pages: unit tests on fixtures the tests build.
mic_test(test_report_pages test_map_svg.cpp test_episode_facts.cpp test_episode_page.cpp test_cell_pages.cpp
         LIBS mic_report)

# The pages in a real browser: a small seeded matrix on the real data,
# `mic report`, then headless Chromium (Debian's, from scripts/setup.sh), in
# a temporary folder.
add_test(NAME report_browser
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/browser_check.py --mic $<TARGET_FILE:mic> --data ${MIC_TEST_DATA})
set_tests_properties(report_browser PROPERTIES TIMEOUT 600)
