#include "mic/reverie/object_names.hpp"

#include <stdexcept>

namespace mic_support {

const mic::Annotations* object_names_source(const mic::Params& params, const mic::PluginContext& ctx,
                                            const std::string& plugin) {
  const std::string& mode = params.get_string("object_names");
  if (mode == "none") return nullptr;
  if (mode != "annotations") {
    throw std::invalid_argument("plugin " + plugin + ": parameter 'object_names': expected \"none\" or " +
                                "\"annotations\", got \"" + mode + "\"");
  }
  const mic::Annotations* annotations = ctx.annotations();
  if (!annotations) {
    throw std::runtime_error("plugin " + plugin +
                             ": object_names: annotations, but the context offers no mic::Annotations (the plugin "
                             "declares kReadsAnnotations for this value; is the core granting it?)");
  }
  return annotations;
}

}  // namespace mic_support
