// The `device` parameter of the libtorch plugins (gpt2, learned, duet). The
// CUDA test runs where libtorch sees a device (a CUDA build of libtorch,
// -DTorch_DIR=...) and is reported by ctest as skipped elsewhere.
#include <gtest/gtest.h>

#include "error_of.hpp"
#include "mic/torch_device/device.hpp"

using mic::testing::error_of;
using mic::torch_device::pick;

TEST(TorchDevice, CpuAndAutoWithoutCudaAreTheCpu) {
  EXPECT_TRUE(pick("cpu", "p").is_cpu());
  EXPECT_EQ(pick("auto", "p").is_cuda(), torch::cuda::is_available());
}

TEST(TorchDevice, BadRequestsNameThePluginAndTheChoices) {
  const std::string bad = error_of([] { pick("gpu", "duet"); });
  EXPECT_NE(bad.find("duet: device: expected auto, cpu or cuda, got 'gpu'"), std::string::npos) << bad;
  if (!torch::cuda::is_available()) {
    const std::string none = error_of([] { pick("cuda", "learned"); });
    EXPECT_NE(none.find("learned: device: cuda requested, but libtorch sees no CUDA device"), std::string::npos) << none;
  }
}

TEST(TorchDevice, RunsOnCudaWhenADeviceExists) {
  if (!torch::cuda::is_available())
    GTEST_SKIP() << "no CUDA device (this libtorch: CUDA " << (torch::cuda::is_available() ? "on" : "off")
                 << "); build against a CUDA libtorch with -DTorch_DIR=... on a GPU machine to run it";
  torch::manual_seed(0);
  const torch::Tensor a = torch::randn({64, 32}), b = torch::randn({32, 16});
  const torch::Tensor on_gpu = torch::matmul(a.to(pick("cuda", "test")), b.to(pick("auto", "test"))).cpu();
  EXPECT_LT((on_gpu - torch::matmul(a, b)).abs().max().item<double>(), 1e-4);
}
