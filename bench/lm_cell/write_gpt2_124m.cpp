// Writes the random GPT-2 124M checkpoint bench/gpt2 times (config.json +
// model.safetensors) into DIR, for bench/lm_cell/cell_throughput.py.
//   bench_write_gpt2_124m DIR
#include <iostream>

#include "random_gpt2.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: bench_write_gpt2_124m DIR\n";
    return 2;
  }
  mic_test_gpt2::write_random_gpt2(argv[1], mic_test_gpt2::random_gpt2_124m());
  return 0;
}
