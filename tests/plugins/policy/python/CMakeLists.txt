if(MIC_WITH_PYTHON)
  mic_pytest(plugins_policy_python)
endif()
