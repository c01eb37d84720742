// mic-duet-forward --config CONFIG.json --weights W.safetensors --inputs IN.safetensors --out OUT.safetensors
//                  [--threads N] [--repeat N [--episode-steps T]]
// Runs DUET's model (model.hpp) in eval mode on named input tensors and
// writes every output (forward_io.hpp gives the names). --repeat N runs the
// forward N more times after a first one and prints the mean time per run;
// with --episode-steps T a run is an episode as DUET's agent makes it: the
// text once, then T steps of panorama + navigation on the inputs' step
// (bench/bench_duet.py). --threads sets torch's intra-op threads.
#include <chrono>
#include <exception>
#include <iostream>
#include <map>
#include <string>

#include "checkpoint.hpp"
#include "forward_io.hpp"

namespace {

std::map<std::string, std::string> parse_args(int argc, char** argv) {
  std::map<std::string, std::string> args;
  for (int i = 1; i < argc; ++i) {
    const std::string key = argv[i];
    if (key.rfind("--", 0) != 0 || i + 1 >= argc) throw std::invalid_argument("unexpected argument " + key);
    args[key.substr(2)] = argv[++i];
  }
  for (const char* required : {"config", "weights", "inputs", "out"})
    if (!args.count(required)) throw std::invalid_argument(std::string("--") + required + " is required");
  for (const auto& [key, value] : args)
    if (key != "config" && key != "weights" && key != "inputs" && key != "out" && key != "threads" && key != "repeat" &&
        key != "episode-steps")
      throw std::invalid_argument("unknown option --" + key);
  return args;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const auto args = parse_args(argc, argv);
    if (args.count("threads")) torch::set_num_threads(std::stoi(args.at("threads")));
    const auto config = mic_duet::DuetConfig::from_json_file(args.at("config"));
    mic_duet::GlocalTextPathNavCMT model(config);
    mic_duet::load_weights(model, args.at("weights"));
    model->eval();
    const auto inputs = mic_duet::read_tensors(args.at("inputs"));
    torch::InferenceMode inference;
    auto outputs = mic_duet::run_modes(model, inputs);
    const int repeat = args.count("repeat") ? std::stoi(args.at("repeat")) : 0;
    const int steps = args.count("episode-steps") ? std::stoi(args.at("episode-steps")) : 0;
    if (steps > 0) mic_duet::run_episode(model, inputs, steps);  // warm-up
    if (repeat > 0) {
      const auto start = std::chrono::steady_clock::now();
      for (int r = 0; r < repeat; ++r) {
        if (steps > 0) mic_duet::run_episode(model, inputs, steps);
        else outputs = mic_duet::run_modes(model, inputs);
      }
      const std::chrono::duration<double, std::milli> took = std::chrono::steady_clock::now() - start;
      std::cout << "mean_ms " << took.count() / repeat << " threads " << torch::get_num_threads() << "\n";
    }
    mic_duet::write_tensors(args.at("out"), outputs);
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "mic-duet-forward: " << e.what() << "\n"
              << "usage: mic-duet-forward --config CONFIG.json --weights W.safetensors --inputs IN.safetensors "
                 "--out OUT.safetensors [--threads N] [--repeat N]\n";
    return 1;
  }
}
