# The report's pages: trajectory maps, episode pages, cell comparisons.
mic_core_area(report DEPS mic_records mic_runner mic_world mic_base)
