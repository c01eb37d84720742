// mic-manifest LIBRARY.so...: checks each plugin library as mic does and
// writes its manifest (LIBRARY.mic.json) beside it. mic_plugin() runs it
// after every link and on install; run it by hand for a library built
// without mic_plugin().
#include <iostream>
#include <string>

#include "plugins/manifest.hpp"

int main(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "-h" || std::string(argv[1]) == "--help") {
    std::cerr << "usage: mic-manifest LIBRARY.so...\n"
                 "Writes LIBRARY.mic.json (the plugin's descriptor as data, with the library's size, time and\n"
                 "hash) beside each library, so that mic reads the descriptor without loading the library.\n";
    return argc < 2 ? 2 : 0;
  }
  int status = 0;
  for (int i = 1; i < argc; ++i) {
    if (std::string reason = mic::core::write_manifest(argv[i]); !reason.empty()) {
      std::cerr << "mic-manifest: " << reason << "\n";
      status = 1;
    }
  }
  return status;
}
