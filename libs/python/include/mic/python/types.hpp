// What the `mic` module (python/) and the Python plugins' bridge (libs/python)
// must agree on, so that a value crosses between them as the same Python type:
// which vectors are Python objects of their own (W_S is edited in place), and
// the context a Python plugin is given.
#pragma once

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl_bind.h>

#include "mic/mic.hpp"

// W_S as a list-like object of its own: `w.steps.append(mic.Step(...))` edits
// W itself (a converted std::vector would be a copy, and the append lost).
PYBIND11_MAKE_OPAQUE(std::vector<mic::Step>)

namespace mic::python {

// A capability-gated accessor asked for by a plugin whose configuration does
// not declare it (Python sees it as mic.CapabilityError, a PermissionError).
class CapabilityError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A Python plugin's context: PluginContext's accessors, each capability-gated
// one answering only when the plugin's configuration declares the capability
// (its `reads_annotations`, `reads_oracle`, ... parameters): the same rule the
// core applies to C++ plugins, checked here again so that a Python plugin can
// never see more than a C++ one configured alike. Valid while the plugin lives.
class ContextView {
 public:
  ContextView(mic::PluginContext& ctx, unsigned granted, std::string plugin)
      : ctx_(ctx), granted_(granted), plugin_(std::move(plugin)) {}

  std::string data_path(const std::string& path) const { return ctx_.data_path(path); }
  std::string cache_dir() const { return ctx_.cache_dir(); }
  std::uint64_t seed() const { return ctx_.seed(); }
  int max_actions() const { return ctx_.max_actions(); }
  unsigned granted() const { return granted_; }

  const mic::Annotations& annotations() const {
    require(mic::kReadsAnnotations, "reads_annotations");
    return granted_object(ctx_.annotations(), "annotations");
  }
  const mic::Oracle& oracle() const {
    require(mic::kReadsOracle, "reads_oracle");
    return granted_object(ctx_.oracle(), "oracle");
  }
  std::shared_ptr<mic::LanguageModel> language_model() const {
    require(mic::kNeedsLanguageModel, "needs_language_model");
    return ctx_.language_model();
  }
  std::shared_ptr<mic::DemoSelector> demo_selector() const {
    require(mic::kNeedsDemoSelector, "needs_demo_selector");
    return ctx_.demo_selector();
  }

 private:
  void require(unsigned capability, const char* param) const {
    if (!(granted_ & capability))
      throw CapabilityError(plugin_ + ": the context offers this only to plugins configured with `" + param +
                            ": true` (add it to the plugin's params; rows that read annotations or ground truth "
                            "are marked)");
  }
  template <class T>
  const T& granted_object(const T* object, const char* what) const {
    if (!object) throw std::logic_error(plugin_ + ": the core granted no " + std::string(what));
    return *object;
  }

  mic::PluginContext& ctx_;
  unsigned granted_;
  std::string plugin_;
};

}  // namespace mic::python
