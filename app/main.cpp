// vservo - command-line front end: run scenario files and write their results.
#include <CLI/CLI.hpp>

#include <iostream>

#include "commands.hpp"
#include "sweep_command.hpp"
#include "vision_commands.hpp"
#include "vservo/version.hpp"

int main(int argc, char** argv) {
  using namespace vservo::app;
  CLI::App app{"vservo: vision-based robot control (image-based visual servoing)\n"
               "Runs the scenario files in scenarios/ and writes trajectory.csv and summary.json."};
  app.set_version_flag("--version", std::string("vservo ") + std::string(vservo::kVersion));
  app.require_subcommand(1);

  RunArgs run;
  CLI::App* run_cmd = app.add_subcommand("run", "Run one scenario file and write its results");
  run_cmd->add_option("scenario", run.scenario, "Scenario file (YAML), see docs/scenarios.md")
      ->required();
  run_cmd->add_option("--out,-o", run.out, "Output folder (created; must be empty unless --overwrite)")
      ->required();
  run_cmd->add_flag("--overwrite", run.overwrite, "Replace results already in the output folder");
  run_cmd->add_flag("--quiet,-q", run.quiet, "Print nothing but errors");
  CLI::Option* save_frames = run_cmd->add_flag("--save-frames", run.save_frames,
                    "With vision: images, write every camera image and an overlay of the extracted "
                    "features as PNG under OUT/frames/");
  run_cmd->add_option("--frames-every", run.frames_every, "With --save-frames, keep one frame in N (default 1)")
      ->check(CLI::Range(1L, 1000000L))
      ->needs(save_frames);

  ReportArgs report;
  CLI::App* report_cmd = app.add_subcommand(
      "report", "Write DIR/report.html: every run in DIR, interactive plots and 3D view (docs/report.md)");
  report_cmd->add_option("dir", report.dir, "Results folder (e.g. results/) or one run folder")->required();
  report_cmd->add_option("--out,-o", report.out, "Output file (default DIR/report.html)");
  report_cmd->add_flag("--quiet,-q", report.quiet, "Print nothing but errors");

  CheckArgs check;
  CLI::App* check_cmd = app.add_subcommand(
      "check", "Load a scenario and print its start and goal with their margins to every bound (docs/cli.md)");
  check_cmd->add_option("scenario", check.scenario, "Scenario file (YAML)")->required();
  check_cmd->add_flag("--hidden-robot", check.hidden_robot,
                      "Hexapod: search the workspace for the hidden robot's singularities of every choice of observed legs");
  check_cmd->add_flag("--camera-placement", check.camera_placement,
                      "Hexapod: rank camera placements by the workspace's smallest singular value of the law (uses --samples / 10)");
  check_cmd->add_option("--samples", check.samples, "--hidden-robot: random poses sampled (default 3000)")
      ->check(CLI::Range(1L, 10000000L));
  check_cmd->add_option("--seed", check.seed, "--hidden-robot: seed of the sampling (default 1)");

  RebuildArgs rebuild;
  CLI::App* rebuild_cmd = app.add_subcommand(
      "rebuild-planning-tests",
      "Write the four Table II tests of Keshmiri & Xie as scenario files (docs/planning.md)");
  rebuild_cmd->add_option("--out,-o", rebuild.out, "Folder of the scenario files (e.g. scenarios/)")->required();
  rebuild_cmd->add_option("--principal-point", rebuild.principal_point, "U V: principal point in pixels (default 120 187)")
      ->expected(2);
  rebuild_cmd->add_option("--suffix", rebuild.suffix, "Appended to every file name (e.g. _pp160)");
  rebuild_cmd->add_flag("--check", rebuild.check, "Compare with the files in --out instead of writing (exit 1 if any differs)");
  rebuild_cmd->add_flag("--quiet,-q", rebuild.quiet, "Print nothing but errors");

  SweepArgs sweep;
  CLI::App* sweep_cmd = addSweepCommand(app, sweep);
  MergeArgs merge;
  CLI::App* merge_cmd = addMergeCommand(app, merge);
  // Real cameras and real images (app/vision_commands.hpp).
  CalibrateArgs calibrate;
  CLI::App* calibrate_cmd = addCalibrateCommand(app, calibrate);
  TrackArgs track;
  CLI::App* track_cmd = addTrackCommand(app, track);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : kBadInput;
  }
  try {
    if (*run_cmd) return runCommand(run);
    if (*report_cmd) return reportCommand(report);
    if (*check_cmd) return checkCommand(check);
    if (*rebuild_cmd) return rebuildPlanningTestsCommand(rebuild);
    if (*sweep_cmd) return sweepCommand(sweep);
    if (*merge_cmd) return mergeCommand(merge);
    if (*calibrate_cmd) return calibrateCommand(calibrate);
    if (*track_cmd) return trackCommand(track);
  } catch (const std::exception& e) {
    std::cerr << "vservo: internal error: " << e.what() << "\n";
    return kInternalError;
  }
  return kBadInput;
}
