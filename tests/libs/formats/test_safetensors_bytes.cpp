// write_safetensors_bytes: int64 / bool / float tensors read back as written.
#include <gtest/gtest.h>

#include <cstring>

#include "mic/formats/safetensors.hpp"
#include "scratch.hpp"

namespace {

template <class T>
std::vector<unsigned char> bytes_of(const std::vector<T>& values) {
  std::vector<unsigned char> out(values.size() * sizeof(T));
  std::memcpy(out.data(), values.data(), out.size());
  return out;
}

TEST(SafetensorsBytes, RoundTripOfEveryDtype) {
  const auto path = (mic::testing::process_scratch() / "bytes.safetensors").string();
  const std::vector<int64_t> ids = {-2, -1, 0, 7, 1'000'000'000'000};
  const std::vector<unsigned char> mask = {1, 0, 1, 1};
  const std::vector<float> x = {0.5f, -1.25f};
  mic_support::write_safetensors_bytes(path, {{"ids", "I64", {5}, bytes_of(ids)},
                                              {"mask", "BOOL", {2, 2}, mask},
                                              {"x", "F32", {2, 1}, bytes_of(x)}},
                                       {{"format", "pt"}});
  const mic_support::SafetensorsFile f(path);
  EXPECT_EQ(f.metadata().at("format"), "pt");
  const auto& t = f.tensor("ids");
  EXPECT_EQ(t.dtype, "I64");
  EXPECT_EQ(t.shape, std::vector<int64_t>{5});
  EXPECT_EQ(std::memcmp(t.data, ids.data(), t.nbytes), 0);
  EXPECT_EQ(f.tensor("mask").shape, (std::vector<int64_t>{2, 2}));
  EXPECT_EQ(std::memcmp(f.tensor("mask").data, mask.data(), 4), 0);
  EXPECT_EQ(f.to_float32(f.tensor("x")), x);
}

TEST(SafetensorsBytes, WrongByteCountIsAnErrorNamingTheTensor) {
  const auto path = (mic::testing::process_scratch() / "bad.safetensors").string();
  try {
    mic_support::write_safetensors_bytes(path, {{"ids", "I64", {3}, std::vector<unsigned char>(16)}});
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'ids' has 16 bytes"), std::string::npos) << e.what();
  }
}

}  // namespace
