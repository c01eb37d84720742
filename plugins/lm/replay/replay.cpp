// replay: answers from a JSONL file of {"prompt": ..., "completion": ...}
// lines recorded by an earlier run (other fields, such as "finish_reason",
// "source" or "cached", are kept or ignored; "prompt_tokens" and
// "completion_tokens", as episodes.jsonl records them, are the answer's token
// counts, unknown without them). A prompt that is not in the
// file is an error, never a guess: replaying reproduces a run exactly or
// says where it diverged.
#include <fstream>
#include <unordered_map>

#include <nlohmann/json.hpp>

#include "mic/base/hash.hpp"
#include "mic/mic.hpp"

namespace {

class ReplayLanguageModel : public mic::LanguageModel {
 public:
  ReplayLanguageModel(const mic::Params& p, mic::PluginContext&) : file_(p.get_string("file")) {
    std::ifstream in(file_, std::ios::binary);
    if (!in) throw std::runtime_error("replay: " + file_ + ": cannot open the recorded prompts (file)");
    std::string line;
    int line_no = 0;
    std::uint64_t h = mic::kFnv1aOffset;  // of the whole file, for model_id()
    while (std::getline(in, line)) {
      ++line_no;
      line += '\n';
      h = mic::fnv1a(line.data(), line.size(), h);
      line.pop_back();
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      const std::string where = file_ + ":" + std::to_string(line_no) + ": ";
      nlohmann::json j;
      try {
        j = nlohmann::json::parse(line);
      } catch (const std::exception& e) {
        throw std::runtime_error("replay: " + where + "not valid JSON: " + e.what());
      }
      if (!j.is_object() || !j.contains("prompt") || !j["prompt"].is_string() || !j.contains("completion") ||
          !j["completion"].is_string()) {
        throw std::runtime_error("replay: " + where + "expected {\"prompt\": string, \"completion\": string}");
      }
      mic::LmCompletion c{j["completion"].get<std::string>(),
                          j.value("finish_reason", std::string("stop")), false};
      for (auto [field, count] :
           {std::pair{"prompt_tokens", &c.prompt_tokens}, std::pair{"completion_tokens", &c.completion_tokens}}) {
        if (!j.contains(field)) continue;
        if (!j[field].is_number_integer() || j[field].get<std::int64_t>() < mic::kUnknownTokens) {
          throw std::runtime_error("replay: " + where + field + ": expected a token count (an integer, -1: unknown), got " +
                                   j[field].dump());
        }
        *count = j[field].get<std::int64_t>();
      }
      const std::string prompt = j["prompt"].get<std::string>();
      auto [it, added] = answers_.emplace(prompt, std::make_pair(c, line_no));
      if (!added && it->second.first.text != c.text) {
        throw std::runtime_error("replay: " + where + "this prompt was recorded on line " +
                                 std::to_string(it->second.second) + " with another completion");
      }
    }
    model_id_ = "replay@" + mic::base::hex64(h);
  }

  std::string model_id() const override { return model_id_; }

  std::vector<mic::LmCompletion> complete(const std::vector<mic::LmRequest>& batch) override {
    std::vector<mic::LmCompletion> out;
    for (const auto& r : batch) {
      auto it = answers_.find(r.prompt);
      if (it == answers_.end()) {
        const bool cut = r.prompt.size() > 80;
        throw std::runtime_error("replay: " + file_ + " has no completion for the prompt \"" +
                                 r.prompt.substr(0, 80) + (cut ? "...\"" : "\"") + " (" +
                                 std::to_string(answers_.size()) + " prompts recorded)");
      }
      out.push_back(it->second.first);
    }
    return out;
  }

 private:
  std::string file_;
  std::string model_id_;
  std::unordered_map<std::string, std::pair<mic::LmCompletion, int>> answers_;  // prompt -> answer, line
};

}  // namespace

MIC_PLUGIN(ReplayLanguageModel, "replay", "1.1.0",
           "answers from a JSONL file of {prompt, completion} recorded by an earlier run; unknown prompts are errors",
           mic::required("file", mic::ParamType::String, "the JSONL file (relative paths: to the working directory)"));
