# scripts/setup.sh: what its build leaves out without --torch (configured
# only: building it would repeat the suite's own build).
if(MIC_WITH_PYTHON)
  mic_pytest(scripts_setup)
endif()
