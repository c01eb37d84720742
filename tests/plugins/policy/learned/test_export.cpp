// mic-learned-export (export.hpp): a trained model written as TorchScript
// scores a batch as the C++ model does, and policy/torchscript runs it to the
// learned plugin's actions on every step; mismatches are refused by name.
#include <gtest/gtest.h>

#include <cstdlib>
#include <limits>

#include "agent.hpp"
#include "error_of.hpp"
#include "export.hpp"
#include "learned_fixture.hpp"
#include "mic/learned_inputs/batch.hpp"
#include "mic/reverie/codebook.hpp"
#include "run_command.hpp"

namespace fs = std::filesystem;
using namespace mic::testing::learned;

namespace {

// What `mic train` records of the cell: the policy's parameters.
const char* kCellConfig =
    R"({"policy": {"name": "learned", "params": {"object_names": "annotations",
        "codebook": "mic/ROASP/reverie_label_name_clean.json"}}})";

mic::testing::CommandResult run_export(const fs::path& folder, const fs::path& out) {
  using mic::testing::shell_quote;
  return mic::testing::run_command(shell_quote(MIC_LEARNED_EXPORT) + " " + shell_quote(folder.string()) + " " +
                                   shell_quote(out.string()));
}

// A trained tiny model (names and cues) and its export.
struct Exported {
  Fixture f{"export"};
  std::unique_ptr<mic::core::CellTrainingWorld> world = f.training(kCellConfig);
  fs::path file = f.dir / "exported.pt";
  mic::testing::CommandResult export_run;
  Exported() {
    f.policy()->as_trainable()->train(*world);
    export_run = run_export(f.dir, file);
    EXPECT_EQ(export_run.status, 0) << export_run.err;
  }
  std::shared_ptr<mic::Policy> torchscript(const std::string& object_names = "annotations") {
    return mic::testing::load_plugin<mic::Policy>(
        "torchscript", "{model: '" + file.string() + "', object_names: " + object_names + "}", f.ctx);
  }
};

// Scores of the same decisions agree: -inf where the model's are, else to float rounding.
void expect_close(const torch::Tensor& model, const torch::Tensor& exported, const char* what) {
  ASSERT_EQ(model.sizes(), exported.sizes()) << what;
  const torch::Tensor inf = model.isinf();
  EXPECT_TRUE(torch::equal(inf, exported.isinf())) << what;
  const torch::Tensor a = model.masked_fill(inf, 0), b = exported.masked_fill(inf, 0);
  EXPECT_TRUE(torch::allclose(a, b, 1e-5, 1e-6)) << what << ": largest difference "
                                                  << (a - b).abs().max().item<double>();
}

}  // namespace

TEST(LearnedExport, TorchscriptActsAsTheLearnedPolicyOnEveryStep) {
  Exported e;
  EXPECT_NE(e.export_run.out.find("object_names: annotations"), std::string::npos)
      << "the tool prints the policy line to use";
  auto learned = e.f.policy();
  auto exported = e.torchscript();
  EXPECT_FALSE(actions(*e.world, *learned, exported.get()).empty());
  const mic::NavMetrics a = e.world->evaluate(learned, "val_seen"), b = e.world->evaluate(exported, "val_seen");
  EXPECT_EQ(a.sr, b.sr);
  EXPECT_EQ(a.spl, b.spl);
  EXPECT_EQ(a.rgs, b.rgs);
}

namespace {
// Every decision of the val_seen episodes as the learned policy walks them,
// collated into one padded batch (the decisions differ in N, M and L).
std::vector<mic_learned::StepInput> val_seen_decisions(Exported& e, const mic_learned::Agent& agent) {
  const auto lexicon = std::make_unique<mic_support::ObjectLexicon>(
      mic_support::ObjectCodebook::load(e.f.ctx.data_path("mic/ROASP/reverie_label_name_clean.json")).class_names());
  mic_learned::EpisodeState state({&e.f.names, lexicon.get(), nullptr, nullptr});
  std::vector<mic_learned::StepInput> inputs;
  auto learned = e.f.policy();
  for (const auto& id : e.world->episodes("val_seen")) {
    auto ep = e.world->start("val_seen", id);
    state.reset();
    learned->begin_episode(ep->view(), ep->instruction());
    while (!ep->done()) {
      inputs.push_back(state.observe(ep->observation(), ep->perception(), ep->instruction(), agent.vocab,
                                     agent.config.max_text, 15));
      ep->step(learned->act(ep->observation(), ep->perception(), ep->instruction()));
    }
  }
  return inputs;
}

mic_learned::Batch collate_all(const std::vector<mic_learned::StepInput>& inputs) {
  std::vector<const mic_learned::StepInput*> rows;
  for (const auto& in : inputs) rows.push_back(&in);
  return mic_learned::collate(rows, torch::kCPU);
}
}  // namespace

TEST(LearnedExport, ABatchOfDecisionsScoresAsTheModelDoes) {
  Exported e;
  mic_learned::Agent agent = mic_learned::load_agent(e.f.dir.string(), torch::kCPU);
  torch::jit::Module module = torch::jit::load(e.file.string());
  EXPECT_EQ(module.attr("stop_threshold").toDouble(), agent.stop.threshold);
  const std::vector<mic_learned::StepInput> inputs = val_seen_decisions(e, agent);
  ASSERT_GT(inputs.size(), 4u);
  mic_learned::Batch batch = collate_all(inputs);
  torch::NoGradGuard no_grad;
  const mic_learned::Scores model = agent.net->forward(batch);
  const auto out = module.forward({mic_learned::as_dict(batch)}).toTuple()->elements();
  expect_close(model.actions, out[0].toTensor(), "actions");
  expect_close(model.objects, out[1].toTensor(), "objects");
  expect_close(model.progress, out[2].toTensor(), "progress");
}

#ifdef MIC_TEST_PYTHON
// Researchers' Python: torch.jit.load reads the module, and its forward on a
// batch saved here (torch::pickle_save, read by torch.load) gives the model's scores.
TEST(LearnedExport, PythonTorchLoadsTheModuleAndScoresTheSame) {
  Exported e;
  mic_learned::Agent agent = mic_learned::load_agent(e.f.dir.string(), torch::kCPU);
  mic_learned::Batch batch = collate_all(val_seen_decisions(e, agent));
  torch::NoGradGuard no_grad;
  const mic_learned::Scores model = agent.net->forward(batch);
  auto save = [](const c10::IValue& value, const fs::path& file) {
    const std::vector<char> bytes = torch::pickle_save(value);
    std::ofstream(file, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  };
  save(mic_learned::as_dict(batch), e.f.dir / "batch.pt");
  save(c10::ivalue::Tuple::create({model.actions, model.objects, model.progress}), e.f.dir / "expected.pt");
  using mic::testing::shell_quote;
  const auto python = mic::testing::run_command(
      shell_quote(MIC_TEST_PYTHON) + " " +
      shell_quote(std::string(MIC_TEST_SOURCE_DIR) + "/tests/plugins/policy/learned/score_export.py") + " " +
      shell_quote(e.file.string()) + " " + shell_quote((e.f.dir / "batch.pt").string()) + " " +
      shell_quote((e.f.dir / "expected.pt").string()));
  EXPECT_EQ(python.status, 0) << python.out << python.err;
}
#endif

TEST(LearnedExport, MismatchesAreRefusedByName) {
  using mic::testing::error_of;
  Exported e;
  const std::string unmarked = error_of([&] { e.torchscript("none"); });
  EXPECT_NE(unmarked.find("object_names: annotations"), std::string::npos) << "a names model ran unmarked: " << unmarked;
  // Another contract version.
  torch::jit::Module module = torch::jit::load(e.file.string());
  module.setattr("mic_contract", std::string("mic-learned-graph/99"));
  module.save(e.file.string());
  const std::string other = error_of([&] { e.torchscript(); });
  EXPECT_NE(other.find("mic_contract"), std::string::npos) << other;
  EXPECT_NE(other.find("mic-learned-graph/99"), std::string::npos) << other;
  // The tool on a folder without a finished training.
  fs::remove(e.f.dir / "finished.json");
  const auto again = run_export(e.f.dir, e.f.dir / "again.pt");
  EXPECT_EQ(again.status, 1);
  EXPECT_NE(again.err.find("finished.json"), std::string::npos) << again.err;
}
