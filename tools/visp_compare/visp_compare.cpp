// vservo's trackers side by side with ViSP 3.5's on the real sequences of visp-images-data
// (docs/real-images.md): vpMeLine on line/, vpDot2 on mire-2/, vpDetectorAprilTag and the ground
// truth on AprilTag/, vpCalibration on calibration/grid36-0*.pgm. Prints the tables (markdown) and writes overlay pictures into the folder
// given as the first argument (default docs/figures/real). Every frame of each sequence; the same
// initial pixels for both libraries. Built only when ViSP is found.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "visp_trackers.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/vision/calibration.hpp"
#include "vservo/vision/trackers.hpp"
#include "vservo/core/units.hpp"

using namespace vservo;

namespace {
const std::string kData = "/usr/share/visp-images-data/ViSP-images";

struct Stats {
  double median = kNaN, p90 = kNaN, max = kNaN;
  std::size_t n = 0;
};
Stats stats(std::vector<double> v) {
  Stats s;
  s.n = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  auto at = [&](double p) { return v[std::min(v.size() - 1, static_cast<std::size_t>(std::ceil(p * v.size()) - 1))]; };
  s.median = at(0.5);
  s.p90 = at(0.9);
  s.max = v.back();
  return s;
}
double ms(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}
std::vector<std::string> sequence(const std::string& dir, int first, int last) {
  std::vector<std::string> f;
  for (int k = first; k <= last; ++k) f.push_back(cv::format("%s/%s/image.%04d.pgm", kData.c_str(), dir.c_str(), k));
  return f;
}
void row(const char* what, const Stats& s, const char* unit) {
  std::printf("| %s | %zu | %.3f | %.3f | %.3f | %s |\n", what, s.n, s.median, s.p90, s.max, unit);
}
}  // namespace

int main(int argc, char** argv) {
  const std::filesystem::path figs = argc > 1 ? argv[1] : "docs/figures/real";
  std::filesystem::create_directories(figs);

  // ------------------------------------------------------------ the line
  {
    const auto files = sequence("line", 1, 33);
    const vispcmp::Pt a{140, 30}, b{290, 220};
    const vispcmp::LineRun visp = vispcmp::meLine(files, a, b);
    cv::Mat g0 = cv::imread(files[0], cv::IMREAD_GRAYSCALE);
    const CameraIntrinsics cam{600, 600, g0.cols / 2.0, g0.rows / 2.0, g0.cols, g0.rows};
    LineTracker lt({}, cam);
    std::vector<double> dist;
    double total = 0.0;
    int lost_v = 0, lost_o = 0;
    for (std::size_t k = 0; k < files.size(); ++k) {
      const cv::Mat g = cv::imread(files[k], cv::IMREAD_GRAYSCALE);
      const auto t0 = std::chrono::steady_clock::now();
      const bool ok = k == 0 ? lt.initialise(g, {a.u, a.v}, {b.u, b.v}) : lt.track(g);
      if (k > 0) total += ms(t0);
      if (!ok) ++lost_o;
      if (!visp.ok[k]) ++lost_v;
      if (!ok || !visp.ok[k]) continue;
      const Vector3d l = lt.edge().line;
      const auto& e = visp.ends[k];
      dist.push_back(std::max(std::abs(l.x() * e[0] + l.y() * e[1] + l.z()), std::abs(l.x() * e[2] + l.y() * e[3] + l.z())));
      if (k == 16) {
        cv::Mat o;
        cv::cvtColor(g, o, cv::COLOR_GRAY2BGR);
        cv::resize(o, o, cv::Size(), 2, 2, cv::INTER_NEAREST);
        cv::line(o, cv::Point(cvRound(2 * e[0]), cvRound(2 * e[1])), cv::Point(cvRound(2 * e[2]), cvRound(2 * e[3])),
                 cv::Scalar(40, 40, 240), 3, cv::LINE_AA);
        const Vector2d p0 = 2.0 * lt.endImage(0), p1 = 2.0 * lt.endImage(1);
        // vservo's line offset by 6 px along its normal (green), so that both can be seen; the
        // distance between the two is the table's.
        const Vector2d off = 12.0 * l.head<2>();
        cv::line(o, cv::Point(cvRound(p0.x() + off.x()), cvRound(p0.y() + off.y())),
                 cv::Point(cvRound(p1.x() + off.x()), cvRound(p1.y() + off.y())), cv::Scalar(60, 220, 60), 2, cv::LINE_AA);
        cv::imwrite((figs / "line_frame16_visp_red_vservo_green_offset.png").string(), o);
      }
    }
    std::printf("\n### line/ (33 frames): vservo LineTracker vs ViSP vpMeLine\n\n");
    std::printf("| what | samples | median | p90 | max | unit |\n|---|---|---|---|---|---|\n");
    row("distance of vservo's line from ViSP's extremities", stats(dist), "px");
    std::printf("\nlosses: vservo %d, ViSP %d frames; re-initialisations: vservo %ld; time per frame: vservo %.3f ms, "
                "ViSP %.3f ms\n",
                lost_o, lost_v, lt.reinitialisations(), total / (files.size() - 1), visp.ms_per_frame);
  }

  // ------------------------------------------------------------ the dots
  {
    const auto files = sequence("mire-2", 1, 501);
    const std::vector<vispcmp::Pt> seeds = {{85, 179}, {215, 166}, {242, 247}, {93, 265}};
    const vispcmp::DotRun visp = vispcmp::dot2(files, seeds);
    cv::Mat g0 = cv::imread(files[0], cv::IMREAD_GRAYSCALE);
    const CameraIntrinsics cam{600, 600, g0.cols / 2.0, g0.rows / 2.0, g0.cols, g0.rows};
    std::vector<DotTracker> dots(seeds.size(), DotTracker({}, cam));
    std::vector<double> dist, area_ratio;
    double total = 0.0;
    std::vector<int> lost_o(4, 0), lost_v(4, 0);
    for (std::size_t k = 0; k < files.size(); ++k) {
      const cv::Mat g = cv::imread(files[k], cv::IMREAD_GRAYSCALE);
      const auto t0 = std::chrono::steady_clock::now();
      std::vector<bool> ok(4);
      for (std::size_t i = 0; i < 4; ++i) ok[i] = k == 0 ? dots[i].initialise(g, {seeds[i].u, seeds[i].v}) : dots[i].track(g);
      if (k > 0) total += ms(t0);
      for (std::size_t i = 0; i < 4; ++i) {
        if (!ok[i]) ++lost_o[i];
        if (!visp.ok[k][i]) ++lost_v[i];
        if (ok[i] && visp.ok[k][i])
          dist.push_back(std::hypot(dots[i].centroid().x() - visp.cog[k][i].u, dots[i].centroid().y() - visp.cog[k][i].v));
      }
      if (k == 250) {
        cv::Mat o;
        cv::cvtColor(g, o, cv::COLOR_GRAY2BGR);
        cv::resize(o, o, cv::Size(), 2, 2, cv::INTER_NEAREST);
        for (std::size_t i = 0; i < 4; ++i) {
          cv::drawMarker(o, cv::Point(cvRound(2 * visp.cog[k][i].u), cvRound(2 * visp.cog[k][i].v)), cv::Scalar(40, 40, 240),
                         cv::MARKER_TILTED_CROSS, 14, 1, cv::LINE_AA);
          cv::drawMarker(o, cv::Point(cvRound(2 * dots[i].centroid().x()), cvRound(2 * dots[i].centroid().y())),
                         cv::Scalar(60, 220, 60), cv::MARKER_CROSS, 14, 1, cv::LINE_AA);
          const cv::Rect b = dots[i].box();
          cv::rectangle(o, cv::Rect(2 * b.x, 2 * b.y, 2 * b.width, 2 * b.height), cv::Scalar(60, 220, 60), 1);
        }
        cv::imwrite((figs / "mire2_frame250_vservo_green_visp_red.png").string(), o);
      }
    }
    std::printf("\n### mire-2/ (501 frames, 4 dots): vservo DotTracker vs ViSP vpDot2\n\n");
    std::printf("| what | samples | median | p90 | max | unit |\n|---|---|---|---|---|---|\n");
    row("centroid distance", stats(dist), "px");
    long reinit = 0;
    for (auto& d : dots) reinit += d.reinitialisations();
    std::printf("\nlosses (frames, per dot): vservo %d %d %d %d, ViSP %d %d %d %d; vservo re-initialisations %ld; time per "
                "frame (4 dots): vservo %.3f ms, ViSP %.3f ms\n",
                lost_o[0], lost_o[1], lost_o[2], lost_o[3], lost_v[0], lost_v[1], lost_v[2], lost_v[3], reinit,
                total / (files.size() - 1), visp.ms_per_frame);
  }

  // ------------------------------------------------------------ AprilTags
  {
    const std::string file = kData + "/AprilTag/AprilTag.pgm";
    const cv::Mat g = cv::imread(file, cv::IMREAD_GRAYSCALE);
    const CameraIntrinsics cam{615.1674805, 615.1675415, 312.1889954, 243.4373779, g.cols, g.rows};
    double visp_ms = 0.0;
    const auto visp = vispcmp::aprilTags(file, "36h11", cam.fx, cam.fy, cam.u0, cam.v0, 0.053, &visp_ms);
    AprilTagDetector det({}, cam);
    const auto t0 = std::chrono::steady_clock::now();
    const auto ours = det.detect(g, 0.053);
    const double our_ms = ms(t0);
    // Ground truth: "36h11_id:_N" then 4 lines "v u".
    std::map<int, std::array<Vector2d, 4>> gt;
    std::map<int, Pose> gt_pose;
    {
      std::ifstream in(kData + "/AprilTag/ground_truth_detection.txt");
      std::string tag;
      while (in >> tag) {
        auto& c = gt[std::stoi(tag.substr(tag.rfind('_') + 1))];
        for (auto& p : c) in >> p.y() >> p.x();
      }
      std::ifstream pin(kData + "/AprilTag/ground_truth_pose.txt");
      while (pin >> tag) {
        Vector3d t, tu;
        pin >> t.x() >> t.y() >> t.z() >> tu.x() >> tu.y() >> tu.z();
        gt_pose[std::stoi(tag.substr(tag.rfind('_') + 1))] = poseFromTranslationRotationVector(t, tu);
      }
    }
    std::vector<double> ours_gt, visp_gt, ours_visp, t_ours, t_visp, r_ours, r_visp;
    for (const auto& t : ours) {
      if (!gt.count(t.id)) continue;
      for (int k = 0; k < 4; ++k) ours_gt.push_back((t.corners[k] - gt[t.id][k]).norm());
      t_ours.push_back((t.cMo.translation() - gt_pose[t.id].translation()).norm() * 1e3);
      r_ours.push_back(logSO3(t.cMo.linear().transpose() * gt_pose[t.id].linear()).norm() * kDegPerRad);
      for (const auto& v : visp)
        if (v.id == t.id)
          for (int k = 0; k < 4; ++k) ours_visp.push_back((t.corners[k] - Vector2d(v.corners[k].u, v.corners[k].v)).norm());
    }
    for (const auto& v : visp) {
      if (!gt.count(v.id)) continue;
      for (int k = 0; k < 4; ++k) visp_gt.push_back((Vector2d(v.corners[k].u, v.corners[k].v) - gt[v.id][k]).norm());
      const Pose p = poseFromTranslationRotationVector(Vector3d(v.pose[0], v.pose[1], v.pose[2]),
                                                       Vector3d(v.pose[3], v.pose[4], v.pose[5]));
      t_visp.push_back((p.translation() - gt_pose[v.id].translation()).norm() * 1e3);
      r_visp.push_back(logSO3(p.linear().transpose() * gt_pose[v.id].linear()).norm() * kDegPerRad);
    }
    std::printf("\n### AprilTag/AprilTag.pgm (12 tags 36h11, 53 mm): against the ground truth and each other\n\n");
    std::printf("| what | samples | median | p90 | max | unit |\n|---|---|---|---|---|---|\n");
    row("vservo corners vs ground truth", stats(ours_gt), "px");
    row("ViSP corners vs ground truth", stats(visp_gt), "px");
    row("vservo corners vs ViSP", stats(ours_visp), "px");
    row("vservo pose translation vs ground truth", stats(t_ours), "mm");
    row("ViSP pose translation vs ground truth", stats(t_visp), "mm");
    row("vservo pose rotation vs ground truth", stats(r_ours), "deg");
    row("ViSP pose rotation vs ground truth", stats(r_visp), "deg");
    std::printf("\ntags found: vservo %zu, ViSP %zu of %zu; detection time: vservo %.2f ms, ViSP %.2f ms\n", ours.size(),
                visp.size(), gt.size(), our_ms, visp_ms);
    cv::Mat o;
    cv::cvtColor(g, o, cv::COLOR_GRAY2BGR);
    for (const auto& t : ours) {
      for (int k = 0; k < 4; ++k) {
        const Vector2d p = t.corners[k], q = t.corners[(k + 1) % 4];
        cv::line(o, cv::Point(cvRound(p.x() * 16), cvRound(p.y() * 16)), cv::Point(cvRound(q.x() * 16), cvRound(q.y() * 16)),
                 k == 0 ? cv::Scalar(240, 120, 40) : cv::Scalar(60, 220, 60), 1, cv::LINE_AA, 4);
      }
      cv::putText(o, std::to_string(t.id), cv::Point(cvRound(t.centre.x()) - 6, cvRound(t.centre.y()) + 4),
                  cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(40, 40, 240), 1, cv::LINE_AA);
    }
    cv::imwrite((figs / "apriltag_vservo.png").string(), o);
  }
  // ------------------------------------------------------------ calibration (the 6 x 6 grid)
  {
    CalibrationSettings s;
    s.pattern = CalibrationPattern::SymmetricCircles;
    s.columns = s.rows = 6;
    s.spacing_m = 0.03;
    s.radial_terms = 1;  // ViSP's model: one radial term, no tangential
    s.tangential = false;
    std::vector<CalibrationView> views;
    std::vector<vispcmp::CalibView> vviews;
    const std::vector<Vector3d> model = patternPoints(s);
    int w = 0, h = 0;
    for (int k = 1; k <= 4; ++k) {
      CalibrationView v;
      v.file = cv::format("%s/calibration/grid36-%02d.pgm", kData.c_str(), k);
      const cv::Mat g = cv::imread(v.file, cv::IMREAD_GRAYSCALE);
      w = g.cols, h = g.rows;
      if (!detectPattern(g, s, v.uv)) {
        std::printf("grid not found in %s\n", v.file.c_str());
        return 1;
      }
      vispcmp::CalibView vv;
      for (std::size_t i = 0; i < model.size(); ++i) {
        vv.oP.push_back({model[i].x(), model[i].y(), model[i].z()});
        vv.uv.push_back({v.uv[i].x(), v.uv[i].y()});
      }
      views.push_back(v);
      vviews.push_back(vv);
    }
    const auto t0 = std::chrono::steady_clock::now();
    const CalibrationResult ours = calibrateFromPoints(views, w, h, s);
    const double our_ms = ms(t0);
    const vispcmp::CalibRun visp = vispcmp::vpCalibrate(vviews, w, h);
    CameraIntrinsics vcam{visp.px, visp.py, visp.u0, visp.v0, w, h};
    vcam.distortion.k1 = visp.kud;  // the same form as OpenCV's k1 (undistorted to distorted)
    // Agreement of the two calibrated cameras in pixels: the ray of each image pixel through
    // each model, the difference taken at vservo's focal length. Over the detected points (where
    // the data are) and over the whole image every 8 px (extrapolated).
    auto gap = [&](const Vector2d& uv) {
      const Vector2d a = ours.camera.normalizedFromImage(uv), b = vcam.normalizedFromImage(uv);
      return Vector2d(ours.camera.fx * (a.x() - b.x()), ours.camera.fy * (a.y() - b.y())).norm();
    };
    std::vector<double> on_points, on_image;
    for (const auto& v : views)
      for (const auto& p : v.uv) on_points.push_back(gap(p));
    for (int v = 0; v < h; v += 8)
      for (int u = 0; u < w; u += 8) on_image.push_back(gap(Vector2d(u, v)));
    std::printf("\n### calibration/grid36-01..04 (6 x 6 circles, 30 mm): vservo calibrateCamera vs ViSP vpCalibration, "
                "the same detected centres, one radial term\n\n");
    std::printf("| | fx | fy | u0 | v0 | k1 (ViSP kud) | RMS px | time ms |\n|---|---|---|---|---|---|---|---|\n");
    std::printf("| vservo | %.2f +- %.2f | %.2f +- %.2f | %.2f +- %.2f | %.2f +- %.2f | %.4f +- %.4f | %.3f | %.1f |\n",
                ours.camera.fx, ours.std_dev[0], ours.camera.fy, ours.std_dev[1], ours.camera.u0, ours.std_dev[2],
                ours.camera.v0, ours.std_dev[3], ours.camera.distortion.k1, ours.std_dev[4], ours.rms_px, our_ms);
    std::printf("| ViSP | %.2f | %.2f | %.2f | %.2f | %.4f (kdu %.4f) | %.3f | %.1f |\n", visp.px, visp.py, visp.u0,
                visp.v0, visp.kud, visp.kdu, visp.rms_px, visp.ms);
    std::printf("\n| what | samples | median | p90 | max | unit |\n|---|---|---|---|---|---|\n");
    row("the two cameras' rays at the detected centres", stats(on_points), "px");
    row("the two cameras' rays over the whole image (every 8 px)", stats(on_image), "px");
  }
  return 0;
}
