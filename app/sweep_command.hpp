// vservo sweep / vservo merge: robustness sweeps on the command line (app/sweep_command.cpp; the
// engine is include/vservo/io/sweep.hpp; docs/robustness.md).
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace vservo::app {

struct SweepArgs {
  std::filesystem::path scenario;
  std::filesystem::path out;
  long runs = 20;
  unsigned long long seed = 1;
  std::vector<std::string> grid;            ///< KEY=V1,V2,... (one axis; several keys vary together)
  std::map<std::string, double> values;     ///< parameter values, by key
  std::map<std::string, CLI::Option*> given;  ///< to know which parameters were given
  int threads = 0;
  std::string shard;                        ///< "K/N"
  long replay = -1;                         ///< run index to write as one full run
  bool overwrite = false;
  bool quiet = false;
  bool no_progress = false;
};

struct MergeArgs {
  std::vector<std::filesystem::path> dirs;
  std::filesystem::path out;
  bool overwrite = false;
  bool quiet = false;
};

/// Adds the subcommands to the program (their options, help and footers).
CLI::App* addSweepCommand(CLI::App& app, SweepArgs& args);
CLI::App* addMergeCommand(CLI::App& app, MergeArgs& args);

int sweepCommand(const SweepArgs& args);
int mergeCommand(const MergeArgs& args);

}  // namespace vservo::app
