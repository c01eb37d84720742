// Text helpers shared by in-tree plugins: object-name normalisation and word
// tokenisation, so that every plugin matches names the same way.
#pragma once

#include <string>
#include <vector>

namespace mic_support {

// "kitchen#cabinet " -> "kitchen cabinet": '#' and '_' become spaces, lower
// case, runs of white space folded, ends trimmed.
std::string normalize_name(const std::string& name);

// Lower-cased alphanumeric words ("Go to the bed-room." -> go, to, the, bed, room).
std::vector<std::string> words(const std::string& text);

// A crude English singular ("boxes" -> "box", "shelves" -> "shelf").
std::string singular(const std::string& word);

}  // namespace mic_support
