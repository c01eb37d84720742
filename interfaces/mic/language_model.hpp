// LanguageModel: batched prompts -> completions. Shared by all workers of a
// cell (complete() must be thread-safe). The core puts the shared SQLite
// response cache in front of it, keyed by (backend, model_id, decoding,
// prompt), so implementations need not cache. An implementation sets each
// completion's prompt_tokens and completion_tokens when it can tell (its
// tokenizer, a server's usage) and cost when it is priced; the core sets
// cached and seconds.
#pragma once

#include <string>
#include <vector>

#include "mic/plugin.hpp"

namespace mic {
MIC_ABI_NAMESPACE_BEGIN

class LanguageModel : public Plugin {
 public:
  static constexpr PluginKind kKind = PluginKind::LanguageModel;
  // Identifies the weights or remote model, e.g. "gpt2-xl@<config hash>".
  virtual std::string model_id() const = 0;
  // One completion per request, in order. Greedy decoding is deterministic.
  virtual std::vector<LmCompletion> complete(const std::vector<LmRequest>& batch) = 0;
};

MIC_ABI_NAMESPACE_END
}  // namespace mic
