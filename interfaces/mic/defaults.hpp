// The numbers mic and its plugins default to, written once. Here, in the
// contract, because plugins read some of them too (the action limit their
// context reports unless an experiment sets another). Constants only: no
// type of the ABI changes with them.
#pragma once

namespace mic::defaults {

// REVERIE's action limit per episode (an experiment's `max_actions`,
// PluginContext::max_actions()).
inline constexpr int kMaxActions = 15;

// Scans of REVERIE train held out as the scan-disjoint validation split
// "train_heldout" of mic::TrainingWorld (the experiment axis training.heldout_scans).
inline constexpr int kHeldoutScans = 6;

}  // namespace mic::defaults
