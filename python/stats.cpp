// mic.stats: the statistics behind the tables' intervals and `mic compare`
// (core/stats), for scripts and for the tests against scipy.
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "stats/stats.hpp"

namespace mic::python {
using namespace mic::core;

namespace {
stats::BootstrapOptions options_of(std::size_t resamples, std::uint64_t seed, double level, bool by_scan) {
  stats::BootstrapOptions o;
  o.resamples = resamples, o.seed = seed, o.level = level, o.by_scan = by_scan;
  return o;
}
}  // namespace

void bind_stats(py::module_& m) {
  py::module_ s = m.def_submodule("stats", "bootstrap intervals, McNemar, Holm (core/stats/stats.hpp)");
  s.def("bootstrap_means",
        [](const std::vector<std::vector<double>>& columns, const std::vector<std::string>& scans, std::size_t resamples,
           std::uint64_t seed, double level, bool by_scan) {
          std::vector<std::pair<double, double>> out;
          for (const auto& i : stats::bootstrap_means(columns, stats::cluster_index(scans),
                                                      options_of(resamples, seed, level, by_scan)))
            out.emplace_back(i.lo, i.hi);
          return out;
        },
        py::arg("columns"), py::arg("scans") = std::vector<std::string>{}, py::arg("resamples") = 2000,
        py::arg("seed") = 0, py::arg("level") = 0.95, py::arg("by_scan") = true,
        "percentile intervals [(lo, hi)] of each column's mean; by_scan draws whole scans (scans: one per value)");
  s.def("bootstrap_distribution",
        [](const std::vector<std::vector<double>>& columns, const std::vector<std::string>& scans, std::size_t resamples,
           std::uint64_t seed, bool by_scan) {
          return stats::bootstrap_distribution(columns, stats::cluster_index(scans),
                                               options_of(resamples, seed, 0.95, by_scan));
        },
        py::arg("columns"), py::arg("scans") = std::vector<std::string>{}, py::arg("resamples") = 2000,
        py::arg("seed") = 0, py::arg("by_scan") = true, "the resampled means, resamples x columns");
  s.def("quantile", &stats::quantile, py::arg("values"), py::arg("q"), "linear interpolation (numpy's default)");
  s.def("bootstrap_p", &stats::bootstrap_p, py::arg("distribution"));
  s.def("mcnemar_exact_p", &stats::mcnemar_exact_p, py::arg("b"), py::arg("c"),
        "two-sided exact McNemar p on the discordant counts (binomtest(b, b + c, 0.5))");
  s.def("holm_adjust", &stats::holm_adjust, py::arg("p"), "Holm's step-down adjusted p-values, in input order");
}

}  // namespace mic::python
