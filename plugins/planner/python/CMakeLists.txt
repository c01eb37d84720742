if(MIC_WITH_PYTHON)  # needs python3-dev and pybind11-dev
  mic_plugin(python.cpp LIBS mic::python)
endif()
