# scripts/duet_checkpoint.py on torch.save files in DUET's layouts (full-size
# config), loaded and run by mic-duet-forward.
if(MIC_WITH_PYTHON)
  mic_pytest(plugins_policy_duet_python)
  set_property(TEST plugins_policy_duet_python APPEND PROPERTY ENVIRONMENT
               "MIC_DUET_FORWARD=$<TARGET_FILE:mic-duet-forward>")
endif()
