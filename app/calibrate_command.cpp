// vservo calibrate IMAGES... --pattern P --size CxR --spacing-mm S --out DIR
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "commands.hpp"
#include "output_folder.hpp"
#include "vision_commands.hpp"
#include "vservo/core/error.hpp"
#include "vservo/core/format.hpp"
#include "vservo/io/atomic_file.hpp"
#include "vservo/io/camera_files.hpp"
#include "vservo/vision/calibration.hpp"
#include "vservo/vision/image_sources.hpp"
#include "vservo/vision/image_files.hpp"

namespace fs = std::filesystem;

namespace vservo::app {

CLI::App* addCalibrateCommand(CLI::App& app, CalibrateArgs& a) {
  CLI::App* c = app.add_subcommand(
      "calibrate", "Camera intrinsics and lens distortion from images of a chessboard or a circle grid");
  c->add_option("images", a.images, "Image files, one folder (natural order) or a printf pattern (image.%04d.pgm)")
      ->required();
  c->add_option("--pattern", a.pattern, "chessboard (default), circles (symmetric grid) or asymmetric_circles")
      ->check(CLI::IsMember({"chessboard", "circles", "asymmetric_circles"}));
  c->add_option("--size", a.size, "COLSxROWS: inner corners of the chessboard, or circles of the grid (e.g. 9x6)")
      ->required();
  c->add_option("--spacing-mm", a.spacing_mm, "Square side, or circle spacing centre to centre, in millimetres")
      ->required()
      ->check(CLI::Range(1e-3, 1e4));
  c->add_option("--radial", a.radial, "Radial terms estimated: 1 (k1: the model of ViSP's calibration), 2 (k1, k2) or 3 (k1, k2, k3; default)")
      ->check(CLI::IsMember({1, 2, 3}));
  c->add_flag("--no-tangential", a.no_tangential, "Keep p1 = p2 = 0");
  c->add_flag("--fix-aspect", a.fix_aspect, "Estimate one focal length (fx = fy)");
  c->add_flag("--skip-unusable", a.skip_unusable, "Leave out images without the pattern (listed in calibration.json) instead of refusing them");
  c->add_option("--out,-o", a.out, "Output folder: camera.yaml (the camera: block) and calibration.json")->required();
  c->add_flag("--overwrite", a.overwrite, "Replace results already in the output folder");
  c->add_flag("--quiet,-q", a.quiet, "Print nothing but errors");
  c->footer("Exit status: 0 calibrated, 2 bad input (unreadable or mixed-size images, pattern not found, fewer than 3 "
            "usable views, degenerate views), 3 internal error. docs/cli.md, docs/real-images.md.");
  return c;
}

int calibrateCommand(const CalibrateArgs& a) {
  CalibrationSettings s;
  s.pattern = a.pattern == "circles"              ? CalibrationPattern::SymmetricCircles
              : a.pattern == "asymmetric_circles" ? CalibrationPattern::AsymmetricCircles
                                                  : CalibrationPattern::Chessboard;
  int cols = 0, rows = 0;
  char x = 0, extra = 0;
  if (std::sscanf(a.size.c_str(), "%d%c%d%c", &cols, &x, &rows, &extra) != 3 || (x != 'x' && x != 'X')) {
    std::cerr << "vservo calibrate: --size: '" << a.size << "' is not COLSxROWS (e.g. 9x6)\n";
    return kBadInput;
  }
  s.columns = cols;
  s.rows = rows;
  s.spacing_m = a.spacing_mm * 1e-3;
  s.radial_terms = a.radial;
  s.tangential = !a.no_tangential;
  s.fix_aspect_ratio = a.fix_aspect;
  s.skip_unusable = a.skip_unusable;
  if (const std::string why = s.validate(); !why.empty()) {
    std::cerr << "vservo calibrate: " << why << "\n";
    return kBadInput;
  }
  if (const std::string why = checkOutputFolder(a.out, a.overwrite, {"camera.yaml", "calibration.json"}); !why.empty()) {
    std::cerr << "vservo calibrate: --out: " << why << "\n";
    return kBadInput;
  }
  std::vector<std::string> files;
  try {
    if (a.images.size() == 1 && (a.images[0].find('%') != std::string::npos || fs::is_directory(a.images[0]))) {
      ImageSourceSettings ss;
      const bool pattern = a.images[0].find('%') != std::string::npos;
      if (pattern && !fs::exists(formatFramePattern(a.images[0], 0))) ss.first = 1;
      ImageFileSource src(a.images[0], ss);
      files = src.files();
    } else {
      files = a.images;
    }
  } catch (const InvalidArgument& e) {
    std::cerr << "vservo calibrate: " << e.what() << "\n";
    return kBadInput;
  }
  CalibrationResult r;
  try {
    r = calibrateFromImages(files, s);
  } catch (const InvalidArgument& e) {
    std::cerr << "vservo calibrate: " << e.what() << "\n";
    return kBadInput;
  } catch (const ImageCodecsUnavailable& e) {
    std::cerr << "vservo calibrate: " << e.what() << "\n";
    return kInternalError;
  }
  bool created = false;
  if (const std::string why = prepareOutputFolder(a.out, created); !why.empty()) {
    std::cerr << "vservo calibrate: --out: " << why << "\n";
    return kBadInput;
  }
  const std::string comment = "Written by `vservo calibrate` (" + std::string(toString(s.pattern)) + " " + a.size + ", " +
                              std::to_string(r.used_views) + " views, RMS " + std::to_string(r.rms_px) +
                              " px; calibration.json has the per-view errors and each parameter's 1-sigma).";
  try {
    writeFileAtomically(a.out / "camera.yaml", cameraBlockYaml(r.camera, comment));
    writeFileAtomically(a.out / "calibration.json", calibrationReportJson(r, s).dump(1) + "\n");
  } catch (const std::exception& e) {
    std::cerr << "vservo calibrate: " << e.what() << "\n";
    return kBadInput;
  }
  if (!a.quiet) {
    std::printf("calibrated from %d views: RMS %s\n", r.used_views, formatNumber(r.rms_px, "px", 4).c_str());
    const double v[9] = {r.camera.fx, r.camera.fy, r.camera.u0, r.camera.v0, r.camera.distortion.k1,
                         r.camera.distortion.k2, r.camera.distortion.p1, r.camera.distortion.p2, r.camera.distortion.k3};
    for (int k = 0; k < 9; ++k)
      std::printf("  %-6s %12.6g +- %.3g\n", CalibrationResult::kParameterNames[static_cast<std::size_t>(k)], v[k],
                  r.std_dev[static_cast<std::size_t>(k)]);
    for (const CalibrationView& view : r.views)
      if (view.used)
        std::printf("  %s: RMS %s, max %s\n", view.file.c_str(), formatNumber(view.rms_px, "px", 4).c_str(),
                    formatNumber(view.max_px, "px", 4).c_str());
      else std::printf("  %s: not used (%s)\n", view.file.c_str(), view.reason.c_str());
    std::printf("-> %s\n", (a.out / "camera.yaml").string().c_str());
  }
  return kConverged;
}

}  // namespace vservo::app
