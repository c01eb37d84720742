#include "lm/lm_usage.hpp"

#include <cstdio>

namespace mic::core {
using nlohmann::json;

namespace {
thread_local LmUsage* t_current = nullptr;
}  // namespace

void LmTally::add(const mic::LmCompletion& c) {
  ++answers;
  if (c.prompt_tokens < 0 || c.completion_tokens < 0) {
    ++uncounted;
  } else {
    prompt_tokens += static_cast<std::uint64_t>(c.prompt_tokens);
    completion_tokens += static_cast<std::uint64_t>(c.completion_tokens);
  }
  if (c.cost >= 0) {
    ++priced;
    cost += c.cost;
  }
}

LmTally& LmTally::operator+=(const LmTally& o) {
  answers += o.answers;
  calls += o.calls;
  prompt_tokens += o.prompt_tokens;
  completion_tokens += o.completion_tokens;
  uncounted += o.uncounted;
  priced += o.priced;
  cost += o.cost;
  seconds += o.seconds;
  return *this;
}

json LmTally::to_json() const {
  return {{"answers", answers}, {"calls", calls},       {"prompt_tokens", prompt_tokens},
          {"completion_tokens", completion_tokens},     {"uncounted", uncounted},
          {"priced", priced},   {"cost", cost},         {"seconds", seconds}};
}

LmTally LmTally::from_json(const json& j) {
  LmTally t;
  t.answers = j.at("answers").get<std::uint64_t>();
  t.calls = j.at("calls").get<std::uint64_t>();
  t.prompt_tokens = j.at("prompt_tokens").get<std::uint64_t>();
  t.completion_tokens = j.at("completion_tokens").get<std::uint64_t>();
  t.uncounted = j.at("uncounted").get<std::uint64_t>();
  t.priced = j.at("priced").get<std::uint64_t>();
  t.cost = j.at("cost").get<double>();
  t.seconds = j.at("seconds").get<double>();
  return t;
}

void LmUsage::add_call(const std::vector<mic::LmCompletion>& answers, double seconds) {
  bool computed = false;
  for (const auto& a : answers) {
    (a.cached ? cache : model).add(a);
    computed = computed || !a.cached;
  }
  if (answers.empty()) return;
  LmTally& t = computed ? model : cache;
  ++t.calls;
  t.seconds += seconds;
}

LmUsage& LmUsage::operator+=(const LmUsage& o) {
  model += o.model;
  cache += o.cache;
  return *this;
}

json LmUsage::to_json() const { return {{"model", model.to_json()}, {"cache", cache.to_json()}}; }

LmUsage LmUsage::from_json(const json& j) {
  return {LmTally::from_json(j.at("model")), LmTally::from_json(j.at("cache"))};
}

LmUsage LmUsage::of_record(const json& record) {
  auto it = record.find("lm");
  return it == record.end() || it->is_null() ? LmUsage{} : from_json(*it);
}

LmUsageScope::LmUsageScope(LmUsage& into) : previous_(t_current) { t_current = &into; }
LmUsageScope::~LmUsageScope() { t_current = previous_; }

void LmUsageScope::record(const std::vector<mic::LmCompletion>& answers, double seconds) {
  if (t_current) t_current->add_call(answers, seconds);
}

std::string thousands(std::uint64_t n) {
  std::string digits = std::to_string(n), out;
  for (std::size_t i = 0; i < digits.size(); ++i) {
    if (i && (digits.size() - i) % 3 == 0) out += ',';
    out += digits[i];
  }
  return out;
}

namespace {
std::string tally_text(const LmTally& t) {
  char secs[32];
  std::snprintf(secs, sizeof secs, "%.1f", t.seconds);
  std::string s = thousands(t.answers) + " answer(s) in " + thousands(t.calls) + " call(s), " +
                  thousands(t.prompt_tokens) + " prompt + " + thousands(t.completion_tokens) +
                  " completion tokens, " + secs + " s waited";
  if (t.uncounted) s += " (" + thousands(t.uncounted) + " answer(s) without token counts)";
  return s;
}
}  // namespace

std::string usage_text(const LmUsage& u) {
  if (u.empty()) return "";
  std::string out = "LM model calls: " + tally_text(u.model) + "\n";
  out += "LM cache answers: " + tally_text(u.cache) + " (tokens as first computed, not paid again)\n";
  if (u.model.priced) {
    char cost[48];
    std::snprintf(cost, sizeof cost, "$%.4f", u.model.cost);
    out += std::string("LM estimated cost: ") + cost + " for " + thousands(u.model.priced) + " priced answer(s)";
    if (u.model.priced < u.model.answers) out += " (" + thousands(u.model.answers - u.model.priced) + " unpriced)";
    out += "\n";
  }
  return out;
}

}  // namespace mic::core
