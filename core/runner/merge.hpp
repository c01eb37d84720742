// `mic merge`: joins the output folders of `mic run --shard K/N` (one per
// shard) into one output as an unsharded run would have written it, after
// checking that every shard 1..N is there once, that every episode of every
// cell is there, and that none is there twice.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "runner/table.hpp"

namespace mic::core {

struct MergeOptions {
  std::vector<std::filesystem::path> shards;
  std::filesystem::path out;
  std::string data_root;  // --data (the data the cells were run on, to score them)
};

// Throws std::runtime_error listing what is missing or duplicated.
MatrixTable merge_shards(const MergeOptions& options);

}  // namespace mic::core
