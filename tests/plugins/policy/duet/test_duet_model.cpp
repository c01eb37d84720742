// mic's port of DUET's GlocalTextPathNavCMT: its outputs against DUET's own
// (fixtures/, made by scripts/duet_parity.py from DUET's code), its weights
// files, and the errors of bad weights and configs.
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "checkpoint.hpp"
#include "forward_io.hpp"
#include "mic/formats/safetensors.hpp"
#include "model.hpp"
#include "scratch.hpp"

namespace {

const std::string kFixtures = MIC_DUET_FIXTURES;

mic_duet::GlocalTextPathNavCMT fixture_model() {
  mic_duet::GlocalTextPathNavCMT model(mic_duet::DuetConfig::from_json_file(kFixtures + "/config.json"));
  mic_duet::load_weights(model, kFixtures + "/weights.safetensors");
  model->eval();
  return model;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

// Every output within 1e-5 of DUET's, -inf exactly where DUET has it, masks equal.
void expect_outputs_match(const std::string& tag) {
  auto model = fixture_model();
  torch::InferenceMode inference;
  const auto ours = mic_duet::run_modes(model, mic_duet::read_tensors(kFixtures + "/inputs_" + tag + ".safetensors"));
  const auto theirs = mic_duet::read_tensors(kFixtures + "/outputs_" + tag + ".safetensors");
  ASSERT_EQ(ours.size(), theirs.size());
  for (const auto& [name, ref] : theirs) {
    SCOPED_TRACE(tag + " " + name);
    ASSERT_TRUE(ours.count(name));
    const auto& got = ours.at(name);
    ASSERT_EQ(got.sizes(), ref.sizes());
    ASSERT_EQ(got.scalar_type(), ref.scalar_type());
    if (ref.scalar_type() == torch::kBool) {
      EXPECT_TRUE(torch::equal(got, ref));
      continue;
    }
    const auto finite = torch::isfinite(ref);
    EXPECT_TRUE(torch::equal(finite, torch::isfinite(got)));
    EXPECT_TRUE(torch::equal(got.masked_select(~finite), ref.masked_select(~finite)));
    EXPECT_LE((got - ref).masked_select(finite).abs().max().item<float>(), 1e-5f);
  }
}

TEST(DuetModel, OutputsEqualDuetsWithObjects) { expect_outputs_match("objects"); }
TEST(DuetModel, OutputsEqualDuetsWithoutObjects) { expect_outputs_match("no_objects"); }

TEST(DuetModel, ParameterNamesAreDuetsKeys) {
  auto model = fixture_model();
  const mic_support::SafetensorsFile file(kFixtures + "/weights.safetensors");
  EXPECT_EQ(model->named_parameters().size(), file.names().size());
  EXPECT_TRUE(file.contains("lang_encoder.layer.1.attention.self.query.weight"));
  EXPECT_TRUE(file.contains("img_embeddings.pano_encoder.layers.0.self_attn.in_proj_weight"));
  EXPECT_TRUE(file.contains("global_encoder.encoder.x_layers.1.visual_attention.att.key.bias"));
  EXPECT_TRUE(file.contains("sap_fuse_linear.net.3.weight"));
}

TEST(DuetModel, DropoutOnlyInTraining) {
  auto model = fixture_model();
  const auto ids = torch::randint(1, 60, {2, 7}, torch::kLong);
  const auto masks = torch::ones({2, 7}, torch::kBool);
  torch::NoGradGuard no_grad;
  EXPECT_TRUE(torch::equal(model->forward_text(ids, masks), model->forward_text(ids, masks)));
  model->train();
  EXPECT_FALSE(torch::equal(model->forward_text(ids, masks), model->forward_text(ids, masks)));
}

TEST(DuetWeights, RoundTrip) {
  const auto config = mic_duet::DuetConfig::from_json_file(kFixtures + "/config.json");
  torch::manual_seed(1);
  mic_duet::GlocalTextPathNavCMT a(config);
  torch::manual_seed(2);
  mic_duet::GlocalTextPathNavCMT b(config);
  const auto path = (mic::testing::process_scratch() / "round_trip.safetensors").string();
  mic_duet::save_weights(a, path);
  mic_duet::load_weights(b, path);
  const auto pb = b->named_parameters();
  for (const auto& p : a->named_parameters()) EXPECT_TRUE(torch::equal(p.value(), pb[p.key()])) << p.key();
}

// The fixture's weights with one tensor renamed, reshaped, or added.
std::string altered_weights(const std::string& name, const std::function<void(mic_support::SafeTensorF32&)>& alter,
                            bool extra = false) {
  const mic_support::SafetensorsFile file(kFixtures + "/weights.safetensors");
  std::vector<mic_support::SafeTensorF32> tensors;
  for (const auto& key : file.names()) {
    const auto& t = file.tensor(key);
    tensors.push_back({key, t.shape, file.to_float32(t)});
    if (key == "global_encoder.sprel_linear.weight") alter(tensors.back());
  }
  if (extra) tensors.push_back({"og_head.net.9.weight", {1}, {0.f}});
  const auto path = (mic::testing::process_scratch() / (name + ".safetensors")).string();
  mic_support::write_safetensors(path, tensors);
  return path;
}

TEST(DuetWeights, MisKeyedFileIsRefusedNamingTheKey) {
  const auto path = altered_weights("mis_keyed", [](auto& t) { t.name = "global_encoder.sprel.weight"; });
  auto model = mic_duet::GlocalTextPathNavCMT(mic_duet::DuetConfig::from_json_file(kFixtures + "/config.json"));
  const auto error = error_of([&] { mic_duet::load_weights(model, path); });
  EXPECT_NE(error.find(path), std::string::npos) << error;
  EXPECT_NE(error.find("global_encoder.sprel_linear.weight: missing"), std::string::npos) << error;

  const auto extra = altered_weights("extra_key", [](auto&) {}, true);
  const auto extra_error = error_of([&] { mic_duet::load_weights(model, extra); });
  EXPECT_NE(extra_error.find("og_head.net.9.weight: unexpected key"), std::string::npos) << extra_error;
}

TEST(DuetWeights, MisShapedFileIsRefusedNamingTheKey) {
  const auto path = altered_weights("mis_shaped", [](auto& t) {
    t.shape = {1, 2};
    t.values = {0.f, 0.f};
  });
  auto model = mic_duet::GlocalTextPathNavCMT(mic_duet::DuetConfig::from_json_file(kFixtures + "/config.json"));
  const auto before = model->named_parameters()["embeddings.word_embeddings.weight"].clone();
  const auto error = error_of([&] { mic_duet::load_weights(model, path); });
  EXPECT_NE(error.find("global_encoder.sprel_linear.weight: shape [1, 2] in the file, the model expects [1, 1]"),
            std::string::npos)
      << error;
  // Refused files load nothing.
  EXPECT_TRUE(torch::equal(before, model->named_parameters()["embeddings.word_embeddings.weight"]));
}

TEST(DuetConfig, MissingFieldIsNamed) {
  const auto path = (mic::testing::process_scratch() / "bad_config.json").string();
  std::ofstream(path) << R"({"hidden_size": 32, "num_attention_heads": 2})";
  const auto error = error_of([&] { mic_duet::DuetConfig::from_json_file(path); });
  EXPECT_NE(error.find(path), std::string::npos) << error;
  EXPECT_NE(error.find("intermediate_size"), std::string::npos) << error;
}

TEST(DuetForwardIo, UnknownInputIsAnError) {
  auto model = fixture_model();
  auto inputs = mic_duet::read_tensors(kFixtures + "/inputs_objects.safetensors");
  inputs["gmap_visited_mask"] = torch::zeros({1});
  const auto error = error_of([&] { mic_duet::run_modes(model, inputs); });
  EXPECT_NE(error.find("gmap_visited_mask is read by no mode"), std::string::npos) << error;
}

}  // namespace

namespace {

TEST(DuetModel, TextMemoryGivesTheSameNavigation) {
  auto model = fixture_model();
  torch::InferenceMode inference;
  auto nav = mic_duet::navigation_input(mic_duet::read_tensors(kFixtures + "/inputs_objects.safetensors"));
  const auto plain = model->forward_navigation(nav);
  nav.txt_memory = model->text_memory(nav.txt_embeds);
  const auto cached = model->forward_navigation(nav);
  EXPECT_TRUE(torch::equal(plain.gmap_embeds, cached.gmap_embeds));
  EXPECT_TRUE(torch::equal(plain.vp_embeds, cached.vp_embeds));
  EXPECT_TRUE(torch::equal(plain.fused_logits, cached.fused_logits));
  EXPECT_TRUE(torch::equal(plain.obj_logits, cached.obj_logits));
}

}  // namespace

// The port is device-neutral: on a CUDA device (a CUDA libtorch,
// docs/gpu.md) the fixture's outputs equal the CPU's; elsewhere ctest
// reports this test as skipped.
TEST(DuetModel, RunsOnCudaAsOnTheCpu) {
  if (!torch::cuda::is_available())
    GTEST_SKIP() << "no CUDA device (Debian's libtorch is CPU-only; build with -DTorch_DIR=<a CUDA libtorch>)";
  auto model = fixture_model();
  torch::InferenceMode inference;
  const auto inputs = mic_duet::read_tensors(kFixtures + "/inputs_objects.safetensors");
  const auto on_cpu = mic_duet::run_modes(model, inputs);
  model->to(torch::kCUDA);
  std::map<std::string, torch::Tensor> on_device;
  // Viewpoint id lists stay on the host, where the agent keeps them.
  for (const auto& [name, t] : inputs)
    on_device[name] = name.find("vpids") == std::string::npos ? t.to(torch::kCUDA) : t;
  const auto on_gpu = mic_duet::run_modes(model, on_device);
  ASSERT_EQ(on_gpu.size(), on_cpu.size());
  for (const auto& [name, ref] : on_cpu) {
    SCOPED_TRACE(name);
    const auto got = on_gpu.at(name).cpu();
    ASSERT_EQ(got.sizes(), ref.sizes());
    if (ref.scalar_type() == torch::kBool) {
      EXPECT_TRUE(torch::equal(got, ref));
      continue;
    }
    const auto finite = torch::isfinite(ref);
    EXPECT_TRUE(torch::equal(finite, torch::isfinite(got)));
    EXPECT_LE((got - ref).masked_select(finite).abs().max().item<float>(), 1e-4f);
  }
}
