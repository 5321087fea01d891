#include <csignal>
#include <iostream>

#include "commands.hpp"
#include "vservo/core/error.hpp"
#include "vservo/io/atomic_file.hpp"
#include "vservo/io/scenario.hpp"

namespace vservo::app {

namespace {
std::atomic<bool> g_interrupt{false};
extern "C" void onSignal(int) { g_interrupt.store(true); }

/// Checks (without creating anything) that `out` can receive results. Empty string when fine.
std::string checkOutputFolder(const std::filesystem::path& out, bool overwrite) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(out, ec)) {
    if (!fs::is_directory(out, ec)) return "'" + out.string() + "' exists and is not a folder";
    if (!overwrite) {
      for (const char* f : {"summary.json", "trajectory.csv"})
        if (fs::exists(out / f, ec))
          return "'" + out.string() + "' already holds results (" + f +
                 "); pass --overwrite to replace them";
    }
    return {};
  }
  // The nearest existing ancestor must be a folder.
  fs::path p = out.has_parent_path() ? out.parent_path() : fs::path(".");
  while (!p.empty() && !fs::exists(p, ec)) p = p.parent_path();
  if (!p.empty() && !fs::is_directory(p, ec)) return "'" + p.string() + "' is not a folder";
  return {};
}
}  // namespace

int runCommand(const RunArgs& args) {
  Scenario sc;
  try {
    sc = loadScenario(args.scenario);
  } catch (const ScenarioError& e) {
    std::cerr << "vservo: " << e.what() << "\n";
    return kBadInput;
  }
  if (const std::string why = checkOutputFolder(args.out, args.overwrite); !why.empty()) {
    std::cerr << "vservo: --out: " << why << "\n";
    return kBadInput;
  }

  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  RunControl control{&g_interrupt};
  RunResult res;
  try {
    res = runScenario(sc, control);
  } catch (const InvalidArgument& e) {
    std::cerr << "vservo: " << sc.file << ": " << e.what() << "\n";
    return kBadInput;
  }
  res.summary["scenario_file"] = sc.file;

  std::error_code ec;
  std::filesystem::create_directories(args.out, ec);
  if (ec) {
    std::cerr << "vservo: --out: cannot create '" << args.out.string() << "': " << ec.message() << "\n";
    return kBadInput;
  }
  try {
    // trajectory first, summary last: a summary on disk means the run's files are complete.
    writeFileAtomically(args.out / "trajectory.csv", res.trajectory.toCsv());
    writeFileAtomically(args.out / "summary.json", res.summary.dump(2) + "\n");
  } catch (const std::exception& e) {
    std::cerr << "vservo: --out: " << e.what() << "\n";
    return kBadInput;
  }
  const std::string status = res.summary.value("status", "failed");
  if (!args.quiet) {
    std::cout << sc.name << ": " << status << " after " << res.summary.value("iterations", 0L)
              << " iterations (" << res.summary.value("sim_time_s", 0.0) << " s simulated), final "
              << "feature error " << res.summary.value("final_feature_error", 0.0) << " -> "
              << (args.out / "summary.json").string() << "\n";
  }
  return status == "converged" ? kConverged : kNotConverged;
}

}  // namespace vservo::app
