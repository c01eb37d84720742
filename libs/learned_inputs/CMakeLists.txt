# What the learned policy's model reads and how its scores become actions:
# the features of one decision (features), the padded tensors of a batch of
# them (batch) and the stop rule (decider). Shared by policy/learned, which
# trains and runs the model, and policy/torchscript, which runs a learned
# model exported to TorchScript with the same inputs and the same decisions.
mic_library(learned_inputs INTERNAL DEPS mic_interfaces mic_base mic_features mic_navigation mic_reverie mic_text
            ${TORCH_LIBRARIES})
