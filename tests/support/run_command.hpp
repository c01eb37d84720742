// Runs a shell command and keeps its exit code, stdout and stderr, for tests
// that check executables as users run them (`mic plugins`, cmake).
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace mic::testing {

struct CommandResult {
  int status = -1;  // the exit code; -1 when it did not exit normally
  std::string out, err;
};

inline std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

inline CommandResult run_command(const std::string& command) {
  static int counter = 0;
  const auto err_file = std::filesystem::temp_directory_path() /
                        ("mic_test_cmd_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + ".err");
  CommandResult result;
  FILE* pipe = ::popen((command + " 2>" + shell_quote(err_file.string())).c_str(), "r");
  if (!pipe) return result;
  char buffer[4096];
  for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0;) result.out.append(buffer, n);
  const int status = ::pclose(pipe);
  result.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::stringstream err;
  err << std::ifstream(err_file).rdbuf();
  result.err = err.str();
  std::filesystem::remove(err_file);
  return result;
}

}  // namespace mic::testing
