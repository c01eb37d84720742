// The torchscript policy on tiny modules that the test scripts and saves in
// C++: it must follow the tensor contract and take the argmax.
#include <gtest/gtest.h>
#include <torch/script.h>

#include <filesystem>

#include "plugin_loader.hpp"
#include "test_context.hpp"

namespace {

namespace fs = std::filesystem;
constexpr int kHashDim = 8;
constexpr int kWidth = 6 + kHashDim;

// Saves a module whose forward() is `body` (TorchScript source after the
// signature) with one parameter `weight` Float[kWidth].
std::string save_module(const std::string& name, const std::string& body, torch::Tensor weight) {
  torch::jit::Module m(name);
  m.register_parameter("weight", std::move(weight), false);
  m.define("def forward(self, instr_ids, instr_mask, cand_feats, cand_mask, hist, obj_feats, obj_mask):\n" + body);
  const fs::path file = mic::testing::process_scratch() / (name + ".pt");
  m.save(file.string());
  return file.string();
}

std::shared_ptr<mic::Policy> load(mic::testing::TestContext& ctx, const std::string& model,
                                  const std::string& extra = "") {
  return mic::testing::load_plugin<mic::Policy>(
      "torchscript", "{model: '" + model + "', hash_dim: " + std::to_string(kHashDim) + extra + "}", ctx);
}

mic::Observation observation(int step = 0) {
  mic::Observation obs;
  obs.scan = "s";
  obs.viewpoint = "here";
  obs.step = step;
  const double distances[] = {1.0, 3.0, 2.0};
  for (int i = 0; i < 3; ++i) {
    mic::Candidate c;
    c.viewpoint = "c" + std::to_string(i);
    c.distance = distances[i];
    c.rel_heading = 0.5 * i;
    c.view_index = 12 + i;
    obs.candidates.push_back(c);
  }
  auto object = [](int id, int w, int h) {
    mic::VisibleObject o;
    o.obj_id = id;
    o.view_indices = {13};
    o.boxes = {{0, 0, w, h}};
    return o;
  };
  obs.objects = {object(40, 10, 10), object(41, 200, 100), object(42, 5, 5)};
  return obs;
}

const mic::Instruction kW{"Go to the lounge and bring me the cup", {"cup", "", {}, "test"}, {}};

TEST(TorchScriptPolicy, MovesToTheArgmaxCandidate) {
  // Score = distance: the farthest candidate (c1, 3 m) beats STOP (0).
  auto weight = torch::zeros({kWidth});
  weight[4] = 1.0;
  const auto model = save_module("farthest", "    return ((cand_feats * self.weight).sum(-1), obj_feats[:, :, 5])\n", weight);
  mic::testing::TestContext ctx;
  auto policy = load(ctx, model);
  policy->begin_episode({"1_1_0", "s", "here", 0.0, kW.high_level}, kW);
  const auto a = policy->act(observation(), {}, kW);
  EXPECT_EQ(a.kind, mic::Action::Kind::Move);
  EXPECT_EQ(a.viewpoint, "c1");
}

TEST(TorchScriptPolicy, StopsOnRowZeroAndGroundsTheArgmaxObject) {
  // Negative distance: STOP (row 0, score 0) wins; objects scored by box area.
  auto weight = torch::zeros({kWidth});
  weight[4] = -1.0;
  const auto model = save_module("stopper", "    return ((cand_feats * self.weight).sum(-1), obj_feats[:, :, 5])\n", weight);
  mic::testing::TestContext ctx;
  auto policy = load(ctx, model, ", tokenizer: words, vocab: glove/train_vocab.txt");
  policy->begin_episode({"1_1_0", "s", "here", 0.0, kW.high_level}, kW);
  const auto a = policy->act(observation(), {}, kW);
  EXPECT_EQ(a.kind, mic::Action::Kind::Stop);
  EXPECT_EQ(a.obj_id, 41);  // the sofa covers the most of the image
  auto none = observation();
  none.objects.clear();
  EXPECT_EQ(policy->act(none, {}, kW).obj_id, -1);
}

TEST(TorchScriptPolicy, SeesHistoryAndInstructionTokens) {
  // STOP scores 10 * H - 15 (H = visited viewpoints): moves first, stops at
  // the second viewpoint. The module also asserts that W's tokens arrive.
  const auto model = save_module(
      "history",
      "    stop = torch.full([1, 1], float(hist.size(1)) * 10.0 - 15.0)\n"
      "    scores = torch.cat([stop, cand_feats[:, 1:, 4]], dim=1)\n"
      "    assert bool(instr_mask.all()) and instr_ids.size(1) > 3\n"
      "    return (scores, obj_feats[:, :, 5] + self.weight[0])\n",
      torch::zeros({kWidth}));
  mic::testing::TestContext ctx;
  auto policy = load(ctx, model);
  policy->begin_episode({"1_1_0", "s", "here", 0.0, kW.high_level}, kW);
  const auto first = policy->act(observation(), {}, kW);
  ASSERT_EQ(first.kind, mic::Action::Kind::Move);
  auto there = observation(1);
  there.viewpoint = first.viewpoint;
  const auto second = policy->act(there, {}, kW);
  EXPECT_EQ(second.kind, mic::Action::Kind::Stop);
  // A new episode forgets the history: it moves again.
  policy->begin_episode({"1_1_1", "s", "here", 0.0, kW.high_level}, kW);
  EXPECT_EQ(policy->act(observation(), {}, kW).kind, mic::Action::Kind::Move);
}

TEST(TorchScriptPolicy, StopsOnTheLastAllowedAction) {
  auto weight = torch::zeros({kWidth});
  weight[4] = 1.0;
  const auto model = save_module("farthest2", "    return ((cand_feats * self.weight).sum(-1), obj_feats[:, :, 5])\n", weight);
  mic::testing::TestContext ctx;
  ctx.max_actions_ = 15;
  auto policy = load(ctx, model);
  policy->begin_episode({"1_1_0", "s", "here", 0.0, kW.high_level}, kW);
  EXPECT_EQ(policy->act(observation(13), {}, kW).kind, mic::Action::Kind::Move);
  EXPECT_EQ(policy->act(observation(14), {}, kW).kind, mic::Action::Kind::Stop);
  // The limit is the context's (the experiment's max_actions), not a parameter.
  ctx.max_actions_ = 5;
  auto shorter = load(ctx, model);
  shorter->begin_episode({"1_1_0", "s", "here", 0.0, kW.high_level}, kW);
  EXPECT_EQ(shorter->act(observation(4), {}, kW).kind, mic::Action::Kind::Stop);
}

TEST(TorchScriptPolicy, ObjectNameWordsOnlyWithObjectNamesAnnotations) {
  // STOP wins; each object scores the sum of its name's hashed words.
  auto weight = torch::zeros({kWidth});
  weight[4] = -1.0;
  const auto model =
      save_module("names", "    return ((cand_feats * self.weight).sum(-1), obj_feats[:, :, 6:].sum(-1))\n", weight);
  const auto& info = mic::testing::find_plugin(mic::PluginKind::Policy, "torchscript");
  auto caps = [&](const std::string& names) {
    return info.descriptor.capabilities_for(mic::testing::plugin_params(info, "{model: x" + names + "}"));
  };
  EXPECT_EQ(caps(""), unsigned{mic::kNoCapabilities});
  EXPECT_EQ(caps(", object_names: annotations"), unsigned{mic::kReadsAnnotations});

  mic::testing::MapAnnotations names;
  names.set("s", "here", 40, "lamp");
  names.set("s", "here", 41, "big sofa bed");
  names.set("s", "here", 42, "cup");
  mic::testing::TestContext ctx;
  ctx.annotations_ = &names;
  auto named = load(ctx, model, ", object_names: annotations");
  named->begin_episode({"1_1_0", "s", "here", 0.0, kW.high_level}, kW);
  EXPECT_EQ(named->act(observation(), {}, kW).obj_id, 41);  // three words
  auto unnamed = load(ctx, model);  // object_names: none: the name features are all zero
  unnamed->begin_episode({"1_1_0", "s", "here", 0.0, kW.high_level}, kW);
  EXPECT_EQ(unnamed->act(observation(), {}, kW).obj_id, 40);  // all tie at 0: the first row

  ctx.granted_ = mic::testing::kAllCapabilities & ~unsigned{mic::kReadsAnnotations};
  try {
    load(ctx, model, ", object_names: annotations");
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("kReadsAnnotations"), std::string::npos) << e.what();
  }
  EXPECT_THROW(load(ctx, model, ", object_names: maybe"), std::invalid_argument);
}

TEST(TorchScriptPolicy, WrongOutputsAreClearErrors) {
  const auto model = save_module("bad_shape", "    return (cand_feats[:, :2, 4], obj_feats[:, :, 5])\n", torch::zeros({kWidth}));
  mic::testing::TestContext ctx;
  auto policy = load(ctx, model);
  policy->begin_episode({"1_1_0", "s", "here", 0.0, kW.high_level}, kW);
  try {
    policy->act(observation(), {}, kW);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cand_scores must be Float[1, 4]"), std::string::npos) << e.what();
  }
}

TEST(TorchScriptPolicy, MissingOrBrokenModelNamesTheFile) {
  mic::testing::TestContext ctx;
  const fs::path junk = mic::testing::process_scratch() / "not_a_module.pt";
  { std::ofstream(junk) << "not a zip"; }
  for (const std::string& file : {std::string("/nonexistent/policy.pt"), junk.string()}) {
    try {
      load(ctx, file);
      FAIL() << "expected an error for " << file;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << e.what();
    }
  }
}

}  // namespace
