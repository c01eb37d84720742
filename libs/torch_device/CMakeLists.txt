# The one reading of a plugin's `device` parameter (auto | cpu | cuda), for
# the plugins that link libtorch (gpt2, learned, duet).
mic_library(torch_device INTERNAL DEPS ${TORCH_LIBRARIES})
