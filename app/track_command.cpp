// vservo track CONFIG.yaml --out DIR
#include <signal.h>

#include <atomic>
#include <cstdio>
#include <iostream>

#include "commands.hpp"
#include "output_folder.hpp"
#include "vision_commands.hpp"
#include "vservo/core/error.hpp"
#include "vservo/core/format.hpp"
#include "vservo/io/tracking_file.hpp"
#include "vservo/vision/image_files.hpp"

namespace vservo::app {

namespace {
std::atomic<bool> g_track_interrupt{false};
extern "C" void onTrackSignal(int) { g_track_interrupt.store(true); }
}  // namespace

CLI::App* addTrackCommand(CLI::App& app, TrackArgs& a) {
  CLI::App* c = app.add_subcommand("track", "Track features (lines, rods, dots, corners, AprilTags) through images, a video or a camera");
  c->add_option("config", a.config, "Tracking file (YAML), see docs/real-images.md")->required();
  c->add_option("--out,-o", a.out, "Output folder: features.csv, summary.json, overlay/ or overlay.avi")->required();
  c->add_flag("--overwrite", a.overwrite, "Replace results already in the output folder");
  c->add_flag("--quiet,-q", a.quiet, "Print nothing but errors");
  c->add_flag("--no-progress", a.no_progress, "No progress bar");
  c->footer("Exit status: 0 every feature measured in every frame, 1 a feature was lost in some frame or the run was "
            "interrupted (SIGINT / SIGTERM: the frames so far are written), 2 bad input (the tracking file, the "
            "source, a feature not in the first frame; nothing is written), 3 internal error.");
  return c;
}

int trackCommand(const TrackArgs& a) {
  TrackingConfig cfg;
  try {
    cfg = loadTrackingFile(a.config);
  } catch (const ScenarioError& e) {
    std::cerr << "vservo: " << e.what() << "\n";
    return kBadInput;
  } catch (const InvalidArgument& e) {
    std::cerr << "vservo: " << a.config.string() << ": " << e.what() << "\n";
    return kBadInput;
  }
  if (const std::string why = checkOutputFolder(a.out, a.overwrite, {"features.csv", "summary.json"}); !why.empty()) {
    std::cerr << "vservo track: --out: " << why << "\n";
    return kBadInput;
  }
  bool created = false;
  if (const std::string why = prepareOutputFolder(a.out, created); !why.empty()) {
    std::cerr << "vservo track: --out: " << why << "\n";
    return kBadInput;
  }
  struct sigaction sa {};
  sa.sa_handler = onTrackSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  const bool bar = !a.quiet && !a.no_progress && isatty(2);
  TrackingResult r;
  try {
    r = runTracking(cfg, a.out, &g_track_interrupt, [&](const TrackingProgress& p) {
      if (!bar || (p.frame % 10 != 0 && p.frame != p.total)) return;
      if (p.total > 0) {
        const int w = 40, k = static_cast<int>(w * p.frame / p.total);
        std::fprintf(stderr, "\r[%s%s] %ld/%ld", std::string(static_cast<std::size_t>(k), '#').c_str(),
                     std::string(static_cast<std::size_t>(w - k), '.').c_str(), p.frame, p.total);
      } else {
        std::fprintf(stderr, "\rframe %ld", p.frame);
      }
    });
  } catch (const InvalidArgument& e) {
    if (bar) std::fprintf(stderr, "\n");
    std::cerr << "vservo track: " << e.what() << "\n";
    std::error_code ec;
    if (created) std::filesystem::remove_all(a.out, ec);
    return kBadInput;
  } catch (const ImageCodecsUnavailable& e) {
    if (bar) std::fprintf(stderr, "\n");
    std::cerr << "vservo track: " << e.what() << "\n";
    std::error_code ec;
    if (created) std::filesystem::remove_all(a.out, ec);
    return kInternalError;
  }
  if (bar) std::fprintf(stderr, "\n");
  const long losses = r.summary.value("losses", 0L);
  if (!a.quiet)
    std::printf("%ld frames (%ld failed), %ld losses, %ld re-initialisations, %s ms per frame (p50)%s -> %s\n", r.frames,
                r.failed_frames, losses, r.summary.value("reinitialisations", 0L),
                formatNumber(r.summary["time_per_frame_ms"].value("p50", 0.0), 3).c_str(), r.interrupted ? ", interrupted" : "",
                (a.out / "features.csv").string().c_str());
  return (losses == 0 && r.failed_frames == 0 && !r.interrupted) ? kConverged : kNotConverged;
}

}  // namespace vservo::app
