// Helpers shared by the LM-prompting planners (gosp, sodp): decoding
// parameters read the same way, one prompt -> one recorded completion, and
// the answer clean-up the paper's prompts need.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "mic/mic.hpp"

namespace mic_support {

// Leading and trailing white space removed.
std::string trim(const std::string& text);

// The answer part of a completion: cut before the first newline or period,
// then trimmed (" washing machine.\nTask: ..." -> "washing machine").
std::string cut_answer(const std::string& completion);

// Drops one leading English article ("a", "an", "the"), so that the answer
// " a washing machine" fits the template "The target object is a {object}".
std::string strip_article(const std::string& phrase);

// "Task: {I}." with the instruction's own trailing period and white space
// removed first, so that "Go to the bathroom." does not end in "..".
std::string task_sentence(const std::string& instruction);

// Decoding from the parameters `<prefix>max_new_tokens` (int),
// `<prefix>temperature` (double, 0 = greedy), `top_k` (int) and
// `<prefix>stop` (string list); `seed` is used when sampling (pass
// mic::key_seed(ctx.seed(), episode.instr_id), the episode key's seed, so
// results do not depend on workers).
mic::Decoding decoding_from_params(const mic::Params& params, std::uint64_t seed, const std::string& prefix = "");

// Sends one prompt, appends {source, prompt, completion, cached} to
// `prompts` and returns the raw completion text.
std::string ask(mic::LanguageModel& lm, const std::string& source, const std::string& prompt,
                const mic::Decoding& decoding, std::vector<mic::PromptRecord>& prompts);

// The demonstration selected for an episode, as a record: the prompt is the
// selector's query (the instruction), the completion names the pick
// ("[origin #index, score 0.8123]") followed by its steps.
mic::PromptRecord demonstration_record(const std::string& source, const std::string& query,
                                       const mic::DemoMatch& match);

// The best demonstration for the episode from `selector`; throws
// std::runtime_error naming the planner and episode when it returns none.
mic::DemoMatch select_demonstration(const mic::DemoSelector& selector, const mic::EpisodeView& episode,
                                    const std::string& planner);

}  // namespace mic_support
