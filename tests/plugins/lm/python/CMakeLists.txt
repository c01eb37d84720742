if(MIC_WITH_PYTHON)
  mic_pytest(plugins_lm_python)
endif()
