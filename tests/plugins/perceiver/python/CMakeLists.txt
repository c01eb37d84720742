if(MIC_WITH_PYTHON)
  mic_pytest(plugins_perceiver_python)
endif()
