// What a call throws, for tests that check an error's message: the
// exception's what(), or "(no error)" when it returns.
#pragma once

#include <exception>
#include <functional>
#include <string>

namespace mic::testing {

inline std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace mic::testing
