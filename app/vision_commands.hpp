// vservo calibrate / vservo track: real cameras and real images (app/vision_commands.cpp; the
// algorithms are in vision/, the file formats in io/; docs/cli.md, docs/real-images.md).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace vservo::app {

struct CalibrateArgs {
  std::vector<std::string> images;  ///< files, one folder, or a printf pattern
  std::string pattern = "chessboard";
  std::string size;                 ///< "COLSxROWS"
  double spacing_mm = 0.0;
  int radial = 3;
  bool no_tangential = false;
  bool fix_aspect = false;
  bool skip_unusable = false;
  std::filesystem::path out;
  bool overwrite = false;
  bool quiet = false;
};

struct TrackArgs {
  std::filesystem::path config;
  std::filesystem::path out;
  bool overwrite = false;
  bool quiet = false;
  bool no_progress = false;
};

CLI::App* addCalibrateCommand(CLI::App& app, CalibrateArgs& args);
CLI::App* addTrackCommand(CLI::App& app, TrackArgs& args);
int calibrateCommand(const CalibrateArgs& args);
int trackCommand(const TrackArgs& args);

}  // namespace vservo::app
