if(MIC_WITH_PYTHON)
  mic_pytest(examples_python)
endif()
