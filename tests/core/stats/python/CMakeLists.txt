# mic.stats (core/stats) against an independent reference: Debian's
# python3-scipy (binomtest, bootstrap) and Holm written out here.
if(MIC_WITH_PYTHON)
  mic_pytest(stats_scipy)
endif()
