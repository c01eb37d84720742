#include "mic/python/bridge.hpp"

#include <dlfcn.h>

#include <algorithm>
#include <filesystem>
#include <mutex>

#include <pybind11/embed.h>

namespace mic::python {
namespace {
namespace fs = std::filesystem;

// Starts the interpreter unless the process has one (mic inside Python).
void ensure_interpreter() {
  static std::mutex mutex;  // plugins are made on one thread; this guards a library's own callers
  std::lock_guard<std::mutex> lock(mutex);
  if (Py_IsInitialized()) return;
  // This plugin was loaded RTLD_LOCAL, and libpython with it: make libpython's
  // symbols global, or the extension modules the interpreter imports (the
  // standard library's, mic's) cannot resolve them.
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&Py_Initialize), &info) && info.dli_fname)
    dlopen(info.dli_fname, RTLD_NOW | RTLD_NOLOAD | RTLD_GLOBAL);
  py::initialize_interpreter(/*init_signal_handlers=*/false, 0, nullptr, /*add_program_dir_to_path=*/false);
  PyEval_SaveThread();  // released: each call takes the GIL (never finalized: plugins may outlive main)
}

// Where this plugin's own `mic` module is: build/plugins/X.so -> build/python,
// <prefix>/lib/mic/plugins/X.so -> <prefix>/lib/python3/dist-packages.
std::vector<fs::path> own_module_dirs() {
  Dl_info info{};
  if (!dladdr(reinterpret_cast<void*>(&ensure_interpreter), &info) || !info.dli_fname) return {};
  const fs::path dir = fs::absolute(info.dli_fname).parent_path();
  std::vector<fs::path> out;
  for (const fs::path& d : {dir.parent_path() / "python", dir.parent_path().parent_path() / "python3" / "dist-packages"})
    if (fs::exists(d / "mic" / "__init__.py")) out.push_back(d);
  return out;
}

void put_first_on_path(const std::vector<std::string>& folders) {
  py::list sys_path = py::module_::import("sys").attr("path");
  for (auto it = folders.rbegin(); it != folders.rend(); ++it) {
    const std::string dir = fs::absolute(*it).lexically_normal().string();
    if (!sys_path.contains(dir)) sys_path.insert(0, dir);
  }
}

unsigned declared_capabilities(const mic::Params& p) {
  unsigned out = mic::kNoCapabilities;
  if (p.get_bool("reads_annotations")) out |= mic::kReadsAnnotations;
  if (p.get_bool("reads_oracle")) out |= mic::kReadsOracle;
  if (p.get_bool("needs_language_model")) out |= mic::kNeedsLanguageModel;
  if (p.get_bool("needs_demo_selector")) out |= mic::kNeedsDemoSelector;
  return out;
}

const std::pair<const char*, unsigned> kCapabilityParams[] = {
    {"reads_annotations", mic::kReadsAnnotations}, {"reads_oracle", mic::kReadsOracle},
    {"needs_language_model", mic::kNeedsLanguageModel}, {"needs_demo_selector", mic::kNeedsDemoSelector}};

// The class's `capabilities` must all be declared by its configuration.
void check_class_capabilities(const py::object& cls, unsigned granted, const std::string& label) {
  if (!py::hasattr(cls, "capabilities")) return;
  for (const py::handle item : cls.attr("capabilities")) {
    const std::string name = py::str(item);
    const auto* known = std::find_if(std::begin(kCapabilityParams), std::end(kCapabilityParams),
                                     [&](const auto& c) { return name == c.first; });
    if (known == std::end(kCapabilityParams))
      throw std::runtime_error(label + ": `capabilities` names '" + name +
                               "'; known: reads_annotations, reads_oracle, needs_language_model, needs_demo_selector");
    if (!(granted & known->second))
      throw std::runtime_error(label + ": the class needs '" + name + "' but its configuration does not declare it: add `" +
                               name + ": true` to its params (rows that read annotations or ground truth are marked)");
  }
}

// One key=value arg converted to the type of the declared default.
py::object convert_arg(const py::handle& fallback, const std::string& key, const std::string& text,
                       const std::string& label) {
  auto bad = [&](const char* type) {
    return std::runtime_error(label + ": parameter 'args': '" + key + "=" + text + "': '" + key + "' is " + type +
                              " (its default is " + std::string(py::repr(fallback)) + ")");
  };
  if (py::isinstance<py::bool_>(fallback)) {
    if (text == "true") return py::bool_(true);
    if (text == "false") return py::bool_(false);
    throw bad("a bool (true or false)");
  }
  try {
    std::size_t used = 0;
    if (py::isinstance<py::int_>(fallback)) {
      const long long v = std::stoll(text, &used);
      if (used == text.size()) return py::int_(v);
    } else if (py::isinstance<py::float_>(fallback)) {
      const double v = std::stod(text, &used);
      if (used == text.size()) return py::float_(v);
    } else if (py::isinstance<py::str>(fallback)) {
      return py::str(text);
    } else {
      throw std::runtime_error(label + ": parameter '" + key + "' has a default of type " +
                               std::string(py::str(fallback.get_type().attr("__name__"))) +
                               "; a class's params must default to a bool, int, float or str");
    }
  } catch (const std::invalid_argument&) {
  } catch (const std::out_of_range&) {
  }
  throw bad(py::isinstance<py::int_>(fallback) ? "an int" : "a float");
}

// The class's declared params, overridden by `args`.
py::dict class_params(const py::object& cls, const std::vector<std::string>& args, const std::string& label) {
  py::dict declared = py::hasattr(cls, "params") ? py::dict(cls.attr("params")) : py::dict();
  py::dict out;
  for (auto item : declared) out[item.first] = item.second;
  for (const std::string& arg : args) {
    const auto eq = arg.find('=');
    if (eq == std::string::npos || eq == 0)
      throw std::runtime_error(label + ": parameter 'args': '" + arg + "' is not of the form key=value");
    const std::string key = arg.substr(0, eq);
    if (!declared.contains(key)) {
      std::string known;
      for (auto item : declared) known += (known.empty() ? "" : ", ") + std::string(py::str(item.first));
      throw std::runtime_error(label + ": parameter 'args': unknown key '" + key + "'; the class declares: " +
                               (known.empty() ? "no params" : known));
    }
    out[py::str(key)] = convert_arg(declared[py::str(key)], key, arg.substr(eq + 1), label);
  }
  return out;
}

py::object import_class(const std::string& spec, const std::string& label) {
  const auto colon = spec.find(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == spec.size())
    throw std::runtime_error(label + ": parameter 'class': '" + spec + "' is not of the form module:Class");
  py::object cls = py::module_::import(spec.substr(0, colon).c_str());
  for (std::size_t at = colon + 1; at <= spec.size();) {  // Outer.Inner
    const auto dot = std::min(spec.find('.', at), spec.size());
    cls = cls.attr(spec.substr(at, dot - at).c_str());
    at = dot + 1;
  }
  return cls;
}

}  // namespace

void rethrow_python_error(py::error_already_set& e) {
  const std::string what = e.what();
  py::module_ mic = py::module_::import("mic");
  if (e.matches(mic.attr("InfrastructureError"))) throw mic::InfrastructureError(what);
  throw std::runtime_error(what);
}

Instance::Instance(const mic::Params& params, mic::PluginContext& ctx, mic::PluginKind kind,
                   const std::vector<std::string>& required_methods, const std::vector<std::string>& optional_methods)
    : label_(std::string(mic::to_string(kind)) + " python(class=" + params.get_string("class") + ")") {
  ensure_interpreter();
  py::gil_scoped_acquire gil;
  try {
    std::vector<std::string> folders;
    for (const fs::path& d : own_module_dirs()) folders.push_back(d.string());
    for (const std::string& d : params.get_list("path")) folders.push_back(d);
    put_first_on_path(folders);
    py::module_::import("mic");  // registers mic's types before anything is converted
    const py::object cls = import_class(params.get_string("class"), label_);
    const unsigned granted = declared_capabilities(params);
    check_class_capabilities(cls, granted, label_);
    for (const std::string& m : required_methods)
      if (!py::hasattr(cls, m.c_str())) throw std::runtime_error(label_ + ": the class has no method '" + m + "'");
    for (const std::string& m : optional_methods)
      if (py::hasattr(cls, m.c_str())) methods_.push_back(m);
    py::dict args = class_params(cls, params.get_list("args"), label_);
    self_ = cls(args, std::make_shared<ContextView>(ctx, granted, label_));
  } catch (py::error_already_set& e) {
    throw std::runtime_error(label_ + ": " + e.what());
  }
}

Instance::~Instance() {
  py::gil_scoped_acquire gil;
  self_ = py::object();
}

bool Instance::has_method(const std::string& name) const {
  return std::find(methods_.begin(), methods_.end(), name) != methods_.end();
}

void Instance::bad_result(const py::handle& value, const char* method, const char* expected) const {
  throw std::runtime_error(label_ + ": " + method + "() returned " +
                           std::string(py::str(value.get_type().attr("__name__"))) + ", expected " + expected);
}

}  // namespace mic::python
