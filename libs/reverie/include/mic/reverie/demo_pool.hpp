// Demonstration pools for the DemoSelector plugins, read as published:
// - "mic":   the MiC authors' `mic/Demonstration Set.json`, a list of strings
//            "\nStep 1: ...\nStep 2: ..."; key = the step texts joined by
//            spaces; repeated entries count once (10,466 entries, 4,227 distinct).
// - "fgr2r": an FGR2R file (R2R episodes with `new_instructions`, a Python
//            literal: per instruction a list of sub-instructions, each a word
//            list or a string); key = the full instruction; steps = its
//            sub-instructions as "Step k: ...".
// Every demonstration records its origin "<pool>:<file>" and its index in
// the pool. best_matches ranks a pool by the rule of ranking.hpp.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "mic/plugin.hpp"

namespace mic_support {

inline constexpr const char* kMicPoolFile = "mic/Demonstration Set.json";
inline constexpr const char* kFgr2rPoolFile = "fgr2r/FGR2R_val_seen.json";

struct DemoPool {
  std::string name;                      // "mic" or "fgr2r"
  std::string file;                      // as the user named it (recorded in origins)
  std::vector<mic::Demonstration> demos;  // distinct keys, in first-seen order
  std::size_t entries_read = 0;          // entries in the file, repeats included
  std::size_t skipped = 0;               // fgr2r instructions with no sub-instruction list

  std::string origin() const { return name + ":" + file; }
  // A hash of every key and step, for cache file names.
  std::uint64_t content_hash() const;
};

// `path` is the file to read, `shown_file` the name recorded in origins.
DemoPool load_mic_pool(const std::string& path, const std::string& shown_file);
DemoPool load_fgr2r_pool(const std::string& path, const std::string& shown_file);

// The text of one demonstration step without its label ("Step 3: turn left"
// -> "turn left", as mic::Step::text holds it); a line without the label is
// kept whole.
std::string step_text(const std::string& step);

// The pool parameters every selector declares ...
mic::ParamSpec pool_param();       // pool: "mic" | "fgr2r"
mic::ParamSpec pool_file_param();  // pool_file: "" = the default file of that pool
// ... and the pool they name; the file is resolved with ctx.data_path().
DemoPool load_pool(const mic::Params& params, const mic::PluginContext& ctx);

// The n best demonstrations by score (higher first; equal scores by lower
// pool index; NaN last), with their scores. n is capped at the pool size.
std::vector<mic::DemoMatch> best_matches(const DemoPool& pool, const Eigen::VectorXd& scores, std::size_t n);

}  // namespace mic_support
