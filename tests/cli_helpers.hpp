// Shared helpers for the tests that run the command-line program as a user would: run it with
// arguments, read files back, make scratch folders, find shipped scenarios.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace vservo::testing {

/// What the program printed (stdout and stderr together) and its exit status (-1: killed).
struct CliOutput {
  int status;
  std::string text;
};

/// Runs a shell command line (its last command's stderr joined to stdout) and waits for it.
inline CliOutput runShell(const std::string& command) {
  const std::string cmd = command + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return {-1, "popen failed"};
  std::string text;
  std::array<char, 4096> buf;
  while (std::size_t n = fread(buf.data(), 1, buf.size(), p)) text.append(buf.data(), n);
  const int rc = pclose(p);
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, text};
}

/// Runs `vservo ARGS` through the shell (ARGS is shell syntax) and waits for it.
inline CliOutput runCli(const std::string& args) { return runShell(std::string(VSERVO_CLI) + " " + args); }

/// A path in the temporary folder, unique to this process and test, removed if it exists.
inline std::filesystem::path scratchPath(const std::string& prefix, const std::string& name) {
  const std::filesystem::path p =
      std::filesystem::temp_directory_path() / (prefix + "_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(p);
  return p;
}

/// A shipped scenario file, scenarios/NAME.
inline std::string shippedScenario(const std::string& name) {
  return std::string(VSERVO_SOURCE_DIR) + "/scenarios/" + name;
}

/// The whole file, byte for byte ("" when it cannot be read).
inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace vservo::testing
