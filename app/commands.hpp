// The vservo command-line program: one function per subcommand.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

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
  long frames_every = 1;     ///< keep one frame in this many
};

int runCommand(const RunArgs& args);

struct CheckArgs {
  std::filesystem::path scenario;
  /// Hexapod scenarios: also search the workspace for the hidden robot's singularities for every
  /// choice of observed legs (experiments/hexapod.hpp searchHiddenRobotSingularities).
  bool hidden_robot = false;
  /// Hexapod scenarios: also rank candidate camera placements by the workspace's smallest sigma_min
  /// (experiments/hexapod.hpp searchCameraPlacement).
  bool camera_placement = false;
  long samples = 3000;
  unsigned long seed = 1;
};

/// vservo check FILE: loads the scenario and prints, for its start and goal, reachability, the
/// IK branch, joint and workspace margins, the wrist's distance from its singularity and every
/// point in view, each with the nearest bound (app/check_command.cpp). Exit 0 when it loads, 2
/// when it does not (the load error is printed).
int checkCommand(const CheckArgs& args);

struct ReportArgs {
  std::filesystem::path dir;  ///< a results folder (e.g. results/) or one run folder
  std::filesystem::path out;  ///< default: dir/report.html
  bool quiet = false;
};

/// vservo report DIR: writes the self-contained report.html (app/report_command.cpp).
int reportCommand(const ReportArgs& args);

struct RebuildArgs {
  std::filesystem::path out;            ///< folder of the scenario files
  std::vector<double> principal_point;  ///< optional (u0, v0), pixels
  std::string suffix;                   ///< appended to the file names
  bool check = false;                   ///< compare with the files in out instead of writing
  bool quiet = false;
};

/// vservo rebuild-planning-tests --out DIR: the four Table II tests as scenario files
/// (app/rebuild_command.cpp, src/io/planning_tests.cpp).
int rebuildPlanningTestsCommand(const RebuildArgs& args);

}  // namespace vservo::app
