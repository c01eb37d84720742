// mic-learned-export MODEL_FOLDER OUTPUT.pt: writes the finished model of a
// `mic train` checkpoint folder as a TorchScript module (export.hpp), which
// policy/torchscript runs with the learned policy's inputs and stop rule.
#include <exception>
#include <iostream>

#include "export.hpp"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: mic-learned-export MODEL_FOLDER OUTPUT.pt\n"
                 "  MODEL_FOLDER: a finished `mic train` folder of the learned policy (it prints it:\n"
                 "  \"training cell ... into <cache>/models/learned-<hash>\")\n";
    return 2;
  }
  try {
    const std::string folder = argv[1], out = argv[2];
    if (!mic_learned::finished_model(folder))
      throw std::runtime_error(folder + ": no finished.json (not a finished training of the learned policy)");
    const mic_learned::Agent agent = mic_learned::load_agent(folder, torch::kCPU);
    const mic_learned::ExportSettings settings = mic_learned::export_settings(folder);
    torch::jit::Module module = mic_learned::to_torchscript(agent, settings);
    module.save(out);
    std::cout << "wrote " << out << " (" << mic_learned::kExportContract << "; object_names " << settings.object_names
              << ", stop threshold " << agent.stop.threshold << ")\n"
              << "run it with: policy: {name: torchscript, params: {model: " << out
              << ", object_names: " << settings.object_names << "}}\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "mic-learned-export: " << e.what() << "\n";
    return 1;
  }
}
