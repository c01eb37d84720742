// A plugin's `device` parameter as a torch::Device: "cpu"; "cuda" (an error
// naming the plugin when libtorch sees no CUDA device, e.g. Debian's CPU-only
// libtorch: build against a CUDA libtorch with -DTorch_DIR=..., see the
// README); "auto" = CUDA when libtorch sees one, else the CPU.
#pragma once

#include <string>

#include <torch/torch.h>

namespace mic::torch_device {

torch::Device pick(const std::string& request, const std::string& plugin);

// What pick() would choose, as text ("cpu" or "cuda"), for logs.
std::string describe(const torch::Device& device);

}  // namespace mic::torch_device
