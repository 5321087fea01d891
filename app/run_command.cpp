#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstring>
#include <iostream>
#include <memory>


#include "commands.hpp"
#include "output_folder.hpp"
#include "vservo/core/error.hpp"
#include "vservo/core/text.hpp"
#include "vservo/io/atomic_file.hpp"
#include "vservo/io/results.hpp"
#include "vservo/io/scenario_file.hpp"
#include "vservo/vision/image_files.hpp"
#include "vservo/vision/opencv_image.hpp"

namespace vservo::app {

namespace {
/// Writes the frames of a run as PNG files (atomically, like every result file).
class PngFrameSink : public FrameSink {
 public:
  PngFrameSink(std::filesystem::path dir, long every) : dir_(std::move(dir)), every_(every) {}
  void frame(long index, double, const Image& image_in, const Image& overlay_in) override {
    const cv::Mat image = toMat(image_in), overlay = toMat(overlay_in);
    if (!ok_ || (index >= 0 && index % every_ != 0)) return;
    try {
      std::filesystem::create_directories(dir_);
      char name[64];
      const std::string stem = index < 0 ? std::string("desired") : (std::snprintf(name, sizeof name, "frame_%06ld", index), std::string(name));
      std::vector<unsigned char> buf = encodePng(image);
      writeFileAtomically(dir_ / (stem + ".png"), std::string_view(reinterpret_cast<const char*>(buf.data()), buf.size()));
      buf = encodePng(overlay);
      writeFileAtomically(dir_ / (stem + "_overlay.png"), std::string_view(reinterpret_cast<const char*>(buf.data()), buf.size()));
      ++written_;
    } catch (const std::exception& e) {
      error_ = e.what();
      ok_ = false;
    }
  }
  bool ok() const { return ok_; }
  const std::string& error() const { return error_; }
  long written() const { return written_; }

 private:
  std::filesystem::path dir_;
  long every_ = 1;
  bool ok_ = true;
  std::string error_;
  long written_ = 0;
};

std::atomic<bool> g_interrupt{false};
extern "C" void onSignal(int) { g_interrupt.store(true); }

/// SIGINT and SIGTERM set the interrupt flag the loops poll; the run ends at its next control
/// step with status `interrupted` and its results are written. Every further signal does the same
/// (tools such as timeout(1) send one to the process and one to its group): SIGKILL or SIGQUIT
/// end the program at once, and then nothing is written.
void catchSignals() {
  struct sigaction sa {};
  sa.sa_handler = onSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

/// Removes a folder this run created when it is still empty (nothing to show for the run).
void removeIfCreatedAndEmpty(const std::filesystem::path& out, bool created) {
  std::error_code ec;
  if (created && std::filesystem::is_empty(out, ec)) std::filesystem::remove(out, ec);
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
  if (const std::string why = checkOutputFolder(args.out, args.overwrite, {"summary.json", "trajectory.csv"}); !why.empty()) {
    std::cerr << "vservo: --out: " << why << "\n";
    return kBadInput;
  }
  bool created = false;
  if (const std::string why = prepareOutputFolder(args.out, created); !why.empty()) {
    std::cerr << "vservo: --out: " << why << "\n";
    return kBadInput;
  }

  catchSignals();
  RunControl control;
  control.interrupt = &g_interrupt;
  std::unique_ptr<PngFrameSink> frames;
  if (args.save_frames) {
    frames = std::make_unique<PngFrameSink>(args.out / "frames", args.frames_every);
    control.frames = frames.get();
  }
  RunResult res;
  try {
    res = runScenario(sc, control);
  } catch (const InvalidArgument& e) {
    std::cerr << "vservo: " << printableText(sc.file) << ": " << printableText(e.what()) << "\n";
    removeIfCreatedAndEmpty(args.out, created);
    return kBadInput;
  } catch (...) {
    removeIfCreatedAndEmpty(args.out, created);
    throw;  // internal error (main: exit status 3)
  }
  nlohmann::json summary = summaryJson(sc, res);
  summary["scenario_file"] = sc.file;
  if (frames) {
    if (!frames->ok()) {
      std::cerr << "vservo: --save-frames: " << frames->error() << "\n";
      return kBadInput;
    }
    summary["frames_written"] = frames->written();
  }

  std::error_code ec;
  std::filesystem::create_directories(args.out, ec);
  if (ec) {
    std::cerr << "vservo: --out: cannot create '" << args.out.string() << "': " << ec.message() << "\n";
    return kBadInput;
  }
  try {
    // Both files are made in memory before either is written (a summary that cannot be
    // serialised must not leave a trajectory.csv behind); then the trajectory first, the summary
    // last: a summary on disk means the run's files are complete.
    const std::string summary_text = summary.dump(2) + "\n";
    const std::string trajectory_text = trajectoryCsv(res.trajectory);
    writeFileAtomically(args.out / "trajectory.csv", trajectory_text);
    writeFileAtomically(args.out / "summary.json", summary_text);
  } catch (const nlohmann::json::exception& e) {
    // Not the output folder's fault: a value the loader should have refused (a bug).
    std::cerr << "vservo: internal error: the results cannot be serialised (nothing was written): " << e.what() << "\n";
    removeIfCreatedAndEmpty(args.out, created);
    return kInternalError;
  } catch (const std::exception& e) {
    std::cerr << "vservo: --out: " << e.what() << "\n";
    return kBadInput;
  }
  const RunSummary& rs = res.summary;
  if (!args.quiet) {
    std::cout << printableText(sc.name) << ": " << describeRun(rs) << " -> " << (args.out / "summary.json").string() << "\n";
  }
  return rs.converged() ? kConverged : kNotConverged;
}

}  // namespace vservo::app
