#include "mic/text/prompting.hpp"

#include <cctype>
#include <cstdio>
#include <stdexcept>

namespace mic_support {

std::string trim(const std::string& text) {
  std::size_t b = 0, e = text.size();
  while (b < e && std::isspace(static_cast<unsigned char>(text[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(text[e - 1]))) --e;
  return text.substr(b, e - b);
}

std::string cut_answer(const std::string& completion) {
  return trim(completion.substr(0, completion.find_first_of("\n.")));
}

std::string strip_article(const std::string& phrase) {
  std::string p = trim(phrase);
  for (const char* article : {"a ", "an ", "the "}) {
    const std::string a(article);
    if (p.size() > a.size()) {
      bool same = true;
      for (std::size_t i = 0; i < a.size(); ++i) {
        same = same && std::tolower(static_cast<unsigned char>(p[i])) == a[i];
      }
      if (same) return trim(p.substr(a.size()));
    }
  }
  return p;
}

std::string task_sentence(const std::string& instruction) {
  std::string i = trim(instruction);
  while (!i.empty() && (i.back() == '.' || std::isspace(static_cast<unsigned char>(i.back())))) i.pop_back();
  return "Task: " + i + ".";
}

mic::Decoding decoding_from_params(const mic::Params& params, std::uint64_t seed, const std::string& prefix) {
  mic::Decoding d;
  d.max_new_tokens = static_cast<int>(params.get_int(prefix + "max_new_tokens"));
  d.temperature = params.get_double(prefix + "temperature");
  d.top_k = static_cast<int>(params.get_int("top_k"));
  d.stop = params.get_list(prefix + "stop");
  d.seed = seed;
  return d;
}

std::string ask(mic::LanguageModel& lm, const std::string& source, const std::string& prompt,
                const mic::Decoding& decoding, std::vector<mic::PromptRecord>& prompts) {
  std::vector<mic::LmCompletion> out = lm.complete({mic::LmRequest{prompt, decoding}});
  if (out.size() != 1) {
    throw std::runtime_error(source + ": the language model '" + lm.model_id() + "' returned " +
                             std::to_string(out.size()) + " completions for 1 prompt");
  }
  prompts.push_back({source, prompt, out[0].text, out[0].cached, out[0].prompt_tokens, out[0].completion_tokens,
                     out[0].cost, out[0].seconds});
  return out[0].text;
}

mic::PromptRecord demonstration_record(const std::string& source, const std::string& query,
                                       const mic::DemoMatch& match) {
  char score[32];
  std::snprintf(score, sizeof score, "%.4f", match.score);
  std::string head = "[" + match.demo.origin + " #" + std::to_string(match.demo.index) + ", score " + score + "]";
  return {source, query, head + "\n" + mic::demonstration_text(match.demo), false};
}

mic::DemoMatch select_demonstration(const mic::DemoSelector& selector, const mic::EpisodeView& episode,
                                    const std::string& planner) {
  std::vector<mic::DemoMatch> best = selector.select(episode, 1);
  if (best.empty()) {
    throw std::runtime_error(planner + ": the demonstration selector returned no demonstration for episode " +
                             episode.instr_id + " (is its pool empty?)");
  }
  return best.front();
}

}  // namespace mic_support
