// The vservo command-line program: one function per subcommand.
#pragma once

#include <filesystem>
#include <string>

namespace vservo::app {

/// Exit statuses (documented in docs/cli.md).
enum Exit : int {
  kConverged = 0,      ///< the run converged
  kNotConverged = 1,   ///< the run finished without converging (a status in summary.json)
  kBadInput = 2,       ///< bad scenario, bad argument, unusable output folder
  kInternalError = 3,  ///< a bug: please report it
};

struct RunArgs {
  std::filesystem::path scenario;
  std::filesystem::path out;
  bool overwrite = false;
  bool quiet = false;
};

int runCommand(const RunArgs& args);

}  // namespace vservo::app
