// fixed: the same demonstration for every task, the paper's "w/o dynamic
// demonstration" ablation. Asked for n > 1 it returns the fixed one, then
// the demonstrations after it in pool order (wrapping around); scores are 1
// for the fixed one and 0 for the rest.
#include <stdexcept>

#include "mic/mic.hpp"
#include "mic/reverie/demo_pool.hpp"

namespace {

class FixedSelector : public mic::DemoSelector {
 public:
  FixedSelector(const mic::Params& p, mic::PluginContext& ctx) : pool_(mic_support::load_pool(p, ctx)) {
    const auto index = p.get_int("index");
    if (index < 0 || static_cast<std::size_t>(index) >= pool_.demos.size())
      throw std::runtime_error("parameter 'index': " + std::to_string(index) + " is outside the pool " +
                               pool_.origin() + " (0.." + std::to_string(pool_.demos.size() - 1) + ")");
    index_ = static_cast<std::size_t>(index);
  }

  std::vector<mic::DemoMatch> select(const mic::EpisodeView&, std::size_t n) const override {
    std::vector<mic::DemoMatch> out;
    for (std::size_t k = 0; k < n && k < pool_.demos.size(); ++k)
      out.push_back({pool_.demos[(index_ + k) % pool_.demos.size()], k == 0 ? 1.0 : 0.0});
    return out;
  }

 private:
  mic_support::DemoPool pool_;
  std::size_t index_ = 0;
};

}  // namespace

MIC_PLUGIN(FixedSelector, "fixed", "1.0.0", "one demonstration for every task (w/o dynamic demonstration)",
           mic_support::pool_param(), mic_support::pool_file_param(),
           mic::param("index", 0, "the demonstration's index in the pool (distinct entries, file order)"));
