// The `object_names` parameter of policies that may read annotated object
// names: "none" (the default: names are not read) or "annotations" (names
// through PluginContext::annotations(), granted by the capability rule
// mic::capability_when(mic::kReadsAnnotations, "object_names", "annotations")
// that such a plugin declares next to the parameter, where it registers).
#pragma once

#include <string>

#include "mic/plugin.hpp"

namespace mic_support {

// The annotations to read names from: nullptr for "none"; the context's for
// "annotations". Throws std::invalid_argument for any other value and
// std::runtime_error when "annotations" is asked for but the context grants
// none; `plugin` ("policy/explorer") names the plugin in both messages.
const mic::Annotations* object_names_source(const mic::Params& params, const mic::PluginContext& ctx,
                                            const std::string& plugin);

}  // namespace mic_support
