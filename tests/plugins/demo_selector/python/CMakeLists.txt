if(MIC_WITH_PYTHON)
  mic_pytest(plugins_demo_selector_python)
endif()
