// Errors a plugin throws to say "not my logic, the world around me failed".
//
// InfrastructureError: what a plugin depends on failed (a server unreachable
// or answering 5xx, a request timed out, a malformed answer, a cache file
// unusable). Retrying later may succeed, so the runner never keeps such an
// episode as a result: it is left unfinished (not written to episodes.jsonl,
// rerun by the next `mic run`), its cell stops and `mic run` exits 1 naming
// the failure. Any other exception from a plugin is that plugin's error: the
// episode is logged as failed and counted.
#pragma once

#include <stdexcept>

#include "mic/abi.hpp"

namespace mic {
MIC_ABI_NAMESPACE_BEGIN

class InfrastructureError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

MIC_ABI_NAMESPACE_END
}  // namespace mic
