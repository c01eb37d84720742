// A reader for the Python literals that datasets write with repr(): FGR2R's
// `new_instructions` (a list of lists of word lists, as a string) and the
// header dict of a .npy file. Lists and tuples become JSON arrays, dicts
// objects (string keys), str strings, int/float numbers, True/False/None
// booleans/null. Anything else (expressions, sets, bytes) is refused.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

namespace mic_support {

// Parses one literal. Throws InputError(`where`, "", "... at offset N") on a
// syntax error, so the message names the file (and field) that held it.
nlohmann::json parse_python_literal(const std::string& text, const std::string& where);

}  // namespace mic_support
