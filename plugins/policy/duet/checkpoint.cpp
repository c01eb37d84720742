#include "checkpoint.hpp"

#include <set>
#include <sstream>
#include <stdexcept>

#include "mic/formats/safetensors.hpp"

namespace mic_duet {

namespace {

std::string shape_text(const std::vector<int64_t>& shape) {
  std::ostringstream s;
  s << "[";
  for (size_t i = 0; i < shape.size(); ++i) s << (i ? ", " : "") << shape[i];
  s << "]";
  return s.str();
}

std::runtime_error weight_error(const std::string& path, const std::string& key, const std::string& what) {
  return std::runtime_error(path + ": " + key + ": " + what);
}

}  // namespace

void load_weights(GlocalTextPathNavCMT& model, const std::string& path) {
  const mic_support::SafetensorsFile file(path);
  const auto params = model->named_parameters(/*recurse=*/true);
  // Check everything first, so that a refused file leaves the model as it was.
  std::set<std::string> expected;
  for (const auto& p : params) {
    expected.insert(p.key());
    if (!file.contains(p.key()))
      throw weight_error(path, p.key(), "missing (the model expects shape " + shape_text(p.value().sizes().vec()) +
                                            "; is this file written by scripts/duet_checkpoint.py for this config?)");
    const auto& t = file.tensor(p.key());
    if (t.shape != p.value().sizes().vec())
      throw weight_error(path, p.key(), "shape " + shape_text(t.shape) + " in the file, the model expects " +
                                            shape_text(p.value().sizes().vec()));
    if (t.dtype != "F32" && t.dtype != "F16" && t.dtype != "BF16" && t.dtype != "F64")
      throw weight_error(path, p.key(), "dtype " + t.dtype + ", expected a float type");
  }
  for (const auto& name : file.names())
    if (!expected.count(name)) throw weight_error(path, name, "unexpected key (the model has no such parameter)");
  torch::NoGradGuard no_grad;
  for (auto& p : params) {
    std::vector<float> values = file.to_float32(file.tensor(p.key()));
    const auto source = torch::from_blob(values.data(), p.value().sizes(), torch::kFloat);
    p.value().copy_(source);
  }
}

void save_weights(const GlocalTextPathNavCMT& model, const std::string& path) {
  std::vector<mic_support::SafeTensorF32> tensors;
  for (const auto& p : model->named_parameters(/*recurse=*/true)) {
    const auto t = p.value().detach().to(torch::kCPU, torch::kFloat).contiguous();
    tensors.push_back({p.key(), t.sizes().vec(), std::vector<float>(t.data_ptr<float>(), t.data_ptr<float>() + t.numel())});
  }
  mic_support::write_safetensors(path, tensors, {{"format", "pt"}});
}

}  // namespace mic_duet
