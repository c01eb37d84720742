if(MIC_WITH_PYTHON)
  mic_pytest(python_module)
endif()
