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
  bool save_frames = false;  ///< write the camera images (vision: images) under OUT/frames/
};

int runCommand(const RunArgs& args);

struct ReportArgs {
  std::filesystem::path dir;  ///< a results folder (e.g. results/) or one run folder
  std::filesystem::path out;  ///< default: dir/report.html
  bool quiet = false;
};

/// vservo report DIR: writes the self-contained report.html (app/report_command.cpp).
int reportCommand(const ReportArgs& args);

}  // namespace vservo::app
