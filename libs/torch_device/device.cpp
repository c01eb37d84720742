#include "mic/torch_device/device.hpp"

#include <stdexcept>

namespace mic::torch_device {

torch::Device pick(const std::string& request, const std::string& plugin) {
  if (request == "cpu") return torch::kCPU;
  if (request == "cuda" || request == "auto") {
    if (torch::cuda::is_available()) return torch::kCUDA;
    if (request == "cuda")
      throw std::runtime_error(plugin + ": device: cuda requested, but libtorch sees no CUDA device (Debian's "
                               "libtorch is CPU-only: build mic against a CUDA libtorch with -DTorch_DIR=...)");
    return torch::kCPU;
  }
  throw std::runtime_error(plugin + ": device: expected auto, cpu or cuda, got '" + request + "'");
}

std::string describe(const torch::Device& device) { return device.is_cuda() ? "cuda" : "cpu"; }

}  // namespace mic::torch_device
