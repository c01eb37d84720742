if(MIC_WITH_PYTHON)
  mic_pytest(plugins_planner_python)
endif()
