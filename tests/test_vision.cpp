// Rendering, edge and corner extraction, and the I4R servoed from rendered images.
#include <cmath>
#include <numbers>
#include <numeric>

#include "test_helpers.hpp"
#include "vservo/core/error.hpp"
#include "vservo/core/units.hpp"
#include "vservo/experiments/i4r.hpp"
#include "vservo/experiments/vision_mode.hpp"
#include "vservo/features/cylinder_edge.hpp"
#include "vservo/io/scenario_file.hpp"
#include "vservo/simulation/rod_cameras.hpp"
#include "vservo/vision/corner_tracker.hpp"
#include "vservo/vision/edge_set_tracker.hpp"
#include "vservo/vision/edge_tracker.hpp"
#include "vservo/vision/render.hpp"
#include "vservo/vision/trackers.hpp"

#include <opencv2/imgproc.hpp>

using namespace vservo;

namespace {

double angleBetween(const Vector3d& a, const Vector3d& b) { return std::atan2(a.cross(b).norm(), a.dot(b)); }

struct I4rView {
  I4rModel m = I4rModel::defaultGeometry();
  CameraIntrinsics cam{600, 600, 512, 384, 1024, 768};
  Pose cMb = [] {
    Pose p = Pose::Identity();
    p.linear() = Vector3d(1, -1, -1).asDiagonal();
    return p;
  }();
};

/// A rod-like band between two parallel image lines through the point c with direction angle a.
RodSilhouette syntheticRod(const Vector2d& c, double angle, double half_width, double half_length) {
  const Vector2d d(std::cos(angle), std::sin(angle)), n(-d.y(), d.x());
  RodSilhouette r;
  // Band: |n.(p - c)| <= half_width, both lines negative inside.
  r.line[0] = Vector3d(n.x(), n.y(), -n.dot(c) - half_width);
  r.line[1] = Vector3d(-n.x(), -n.y(), n.dot(c) - half_width);
  r.a_px = c - half_length * d;
  r.b_px = c + half_length * d;
  return r;
}
}  // namespace

// ---------------------------------------------------------------------------------------------
// Area-exact rendering.

TEST(Render, PixelCoverageIsTheExactAreaOfTheClippedPixel) {
  // Half-plane x <= u0 + t through a pixel centred at (u0, v0): area 0.5 + t.
  const std::vector<Vector2d> big_left = {{-100, -100}, {10.3, -100}, {10.3, 100}, {-100, 100}};
  EXPECT_NEAR(pixelCoverage(big_left, 10.0, 5.0), 0.8, 1e-12);
  EXPECT_NEAR(pixelCoverage(big_left, 11.0, 5.0), 0.0, 1e-12);
  EXPECT_NEAR(pixelCoverage(big_left, 9.0, 5.0), 1.0, 1e-12);
  // A 45-degree line through the pixel centre: half the pixel.
  const std::vector<Vector2d> tri = {{-100, 100}, {100, -100}, {-100, -100}};
  EXPECT_NEAR(pixelCoverage(tri, 0.0, 0.0), 0.5, 1e-12);
  // Orientation of the polygon does not matter.
  std::vector<Vector2d> rev(tri.rbegin(), tri.rend());
  EXPECT_NEAR(pixelCoverage(rev, 0.0, 0.0), 0.5, 1e-12);
}

TEST(Render, CoverageOverAllPixelsSumsToThePolygonArea) {
  const std::vector<Vector2d> quad = {{3.3, 4.1}, {17.8, 2.6}, {19.2, 13.4}, {5.1, 11.9}};
  double area = 0.0;
  for (std::size_t i = 0; i < quad.size(); ++i) {
    const Vector2d& a = quad[i];
    const Vector2d& b = quad[(i + 1) % quad.size()];
    area += 0.5 * (a.x() * b.y() - b.x() * a.y());
  }
  double sum = 0.0;
  for (int v = 0; v < 20; ++v)
    for (int u = 0; u < 25; ++u) sum += pixelCoverage(quad, u, v);
  EXPECT_NEAR(sum, std::abs(area), 1e-10);
}

TEST(Render, APolygonOfTwoHundredVerticesIsDrawnWholeAndOneOfTooManyIsRefused) {
  // A regular 200-gon (a disc of radius 9 px): every vertex counts (the clipping once kept the
  // first 24 and drew a sliver).
  RenderSettings s;
  s.width = 60;
  s.height = 50;
  s.noise_std = 0.0;
  s.blur_sigma_px = 0.0;
  s.background_texture = 0.0;
  s.background_level = 200.0;
  SceneRenderer renderer(s);
  FlatPolygon disc;
  disc.level = 0.0;
  const int n = 200;
  const double r = 9.0;
  for (int k = 0; k < n; ++k)
    disc.vertices.emplace_back(30.3 + r * std::cos(kTwoPi * k / n), 24.6 + r * std::sin(kTwoPi * k / n));
  const cv::Mat img = renderer.renderPolygons({disc});
  const double area = 0.5 * n * r * r * std::sin(kTwoPi / n);
  const double darkness = (200.0 * img.rows * img.cols - cv::sum(img)[0]) / 200.0;  // covered pixels
  EXPECT_NEAR(darkness, area, 0.01 * area);  // 8-bit rounding of the edge pixels
  disc.vertices.resize(kMaxPolygonVertices + 1, Vector2d(30, 24));
  try {
    renderer.renderPolygons({disc});
    ADD_FAILURE() << "drew a polygon of " << disc.vertices.size() << " vertices";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("polygon 0 has 257 vertices"), std::string::npos) << e.what();
  }
}

TEST(Render, SameSeedSameImageOtherSeedOtherImage) {
  RenderSettings s;
  s.width = 160;
  s.height = 120;
  s.noise_std = 3.0;
  s.seed = 7;
  const std::vector<RodSilhouette> rods = {syntheticRod({80, 60}, 0.4, 5.0, 50.0)};
  SceneRenderer a(s), b(s);
  const cv::Mat ia1 = a.renderRods(rods), ia2 = a.renderRods(rods), ib1 = b.renderRods(rods);
  EXPECT_EQ(cv::norm(ia1, ib1, cv::NORM_INF), 0.0);  // same sequence from the same seed
  EXPECT_GT(cv::norm(ia1, ia2, cv::NORM_INF), 0.0);  // fresh sensor noise at every frame
  s.seed = 8;
  SceneRenderer c(s);
  EXPECT_GT(cv::norm(ia1, c.renderRods(rods), cv::NORM_INF), 0.0);
}

TEST(Render, BadSettingsNameTheField) {
  RenderSettings s;
  s.blur_sigma_px = -1;
  EXPECT_NE(s.validate().find("blur_sigma_px"), std::string::npos);
  EXPECT_THROW(SceneRenderer{s}, std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// Edge extraction.

namespace {
/// Largest angle (deg) between the extracted and the true camera-frame edge normals of every
/// rod edge of the I4R at `pose`, rendered with `rs`.
double worstEdgeNormalErrorDeg(const I4rView& v, const I4rPose& pose, const RenderSettings& rs, double* mean = nullptr) {
  JointVector4 q;
  inverseKinematics(v.m, pose, q);
  SceneRenderer renderer(rs);
  const cv::Mat img = renderer.renderRods(rodSilhouettes(v.m, v.cam, v.cMb, q, pose));
  const EdgeImage ei(img);
  const auto segs = detectSegments(img);
  double worst = 0.0, sum = 0.0;
  int n = 0;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 2; ++j) {
      const RodImage truth = imageRod(v.m, v.cam, v.cMb, i, j, q(i), pose);
      for (int e = 0; e < 2; ++e) {
        TrackedEdge coarse, out;
        coarse.line = truth.p[e] / truth.p[e].head<2>().norm();
        coarse.line.z() += 1.5;  // a coarse prediction 1.5 px off
        coarse.p0 = truth.a_px;
        coarse.p1 = truth.b_px;
        EXPECT_EQ(initialiseEdge(ei, segs, coarse, {}, out), EdgeStatus::Ok) << i << j << e;
        const double err = angleBetween(truth.n[e], cameraNormal(v.cam.K(), out.line.normalized())) * kDegPerRad;
        worst = std::max(worst, err);
        sum += err;
        ++n;
      }
    }
  if (mean) *mean = sum / n;
  return worst;
}
}  // namespace

TEST(EdgeExtraction, NoiseFreeEdgeNormalsWithinFiveHundredthsOfADegreeAt1024x768) {
  const I4rView v;
  RenderSettings rs;  // 1024 x 768, blur 0.8 px, textured background, no sensor noise
  for (const I4rPose& p : {I4rPose{Vector3d(0, 0, -0.95), 0.0}, I4rPose{Vector3d(0.15, 0.05, -1.0), 0.35},
                           I4rPose{Vector3d(-0.1, 0.08, -1.05), -0.3}}) {
    double mean;
    const double worst = worstEdgeNormalErrorDeg(v, p, rs, &mean);
    EXPECT_LT(worst, 0.05) << "mean " << mean;
  }
}

TEST(EdgeExtraction, RobustFitIgnoresOutliers) {
  std::vector<Vector2d> pts;
  for (int k = 0; k < 60; ++k) pts.emplace_back(k, 0.5 * k + 3.0);
  for (int k = 0; k < 12; ++k) pts.emplace_back(5 * k, 40.0 + k);  // gross outliers
  Vector3d line;
  std::vector<double> w;
  double rms, astd, ostd;
  ASSERT_TRUE(fitLineRobust(pts, {}, line, w, rms, astd, ostd));
  const Vector3d truth = Vector3d(0.5, -1.0, 3.0) / std::hypot(0.5, 1.0);
  EXPECT_LT(std::min((line - truth).norm(), (line + truth).norm()), 1e-9);
  EXPECT_LT(rms, 1e-9);
}

TEST(EdgeTracker, FollowsARodMovingSeveralPixelsPerFrameAndReportsItsLoss) {
  RenderSettings rs;
  rs.width = 640;
  rs.height = 480;
  rs.noise_std = 1.0;
  SceneRenderer renderer(rs);
  const double angle = 0.3;
  Vector2d centre(200, 240);
  RodSilhouette rod = syntheticRod(centre, angle, 6.0, 150.0);
  std::array<TrackedEdge, 2> edges;
  {
    const cv::Mat img = renderer.renderRods({rod});
    const EdgeImage ei(img);
    const auto segs = detectSegments(img);
    for (int e = 0; e < 2; ++e) {
      TrackedEdge coarse;
      coarse.line = rod.line[e];
      coarse.p0 = rod.a_px;
      coarse.p1 = rod.b_px;
      ASSERT_EQ(initialiseEdge(ei, segs, coarse, {}, edges[e]), EdgeStatus::Ok);
    }
  }
  // Move across the image at 3 px per frame (perpendicular to the rod) for 60 frames.
  const Vector2d nrm(-std::sin(angle), std::cos(angle));
  int frames_ok = 0;
  for (int k = 1; k <= 60; ++k) {
    centre += Vector2d(3.0, 0.0);
    rod = syntheticRod(centre, angle, 6.0, 150.0);
    const cv::Mat img = renderer.renderRods({rod});
    const EdgeImage ei(img);
    for (int e = 0; e < 2; ++e) {
      TrackedEdge out;
      ASSERT_EQ(trackEdge(ei, edges[e], {}, out), EdgeStatus::Ok) << "frame " << k << " edge " << e;
      edges[e] = out;
      const Vector3d truth = rod.line[e] / rod.line[e].head<2>().norm();
      const Vector2d mid = 0.5 * (out.p0 + out.p1);
      EXPECT_LT(std::abs(truth.head<2>().dot(mid) + truth.z()), 0.15) << "frame " << k;
      EXPECT_LT(angleBetween(Vector3d(truth.x(), truth.y(), 0), Vector3d(out.line.x(), out.line.y(), 0)), 1e-3);
    }
    ++frames_ok;
  }
  EXPECT_EQ(frames_ok, 60);
  (void)nrm;
  // Now jump the rod out of the image: the tracker must say it lost it.
  rod = syntheticRod(Vector2d(2000, 240), angle, 6.0, 150.0);
  const cv::Mat img = renderer.renderRods({rod});
  const EdgeImage ei(img);
  for (int e = 0; e < 2; ++e) {
    TrackedEdge out;
    EXPECT_EQ(trackEdge(ei, edges[e], {}, out), EdgeStatus::Lost);
  }
}

namespace {
/// A rendered rod (640x480, 1 grey level of noise) moving across the image perpendicular to itself
/// at `speeds[k]` px in frame k, tracked by the rod trackers' loop (vision/edge_set_tracker.hpp).
/// Returns the frames where an edge was lost or re-detected, and the largest offset error of the
/// edges' midpoints.
struct FastRodRun {
  int missed = 0;
  long wide = 0;
  double worst_px = 0.0, worst_after_start_px = 0.0;  ///< all frames; from frame 4 on
};
FastRodRun trackFastRod(const std::vector<double>& speeds, const FastMotionSettings& fast) {
  RenderSettings rs;
  rs.width = 640;
  rs.height = 480;
  rs.noise_std = 1.0;
  SceneRenderer renderer(rs);
  const double angle = 1.3;
  const Vector2d nrm(-std::sin(angle), std::cos(angle));
  Vector2d centre(320, 240);
  centre -= 0.5 * std::accumulate(speeds.begin(), speeds.end(), 0.0) * nrm;
  EdgeSetTracker t(2, {}, fast);
  const ImageLens identity;
  FastRodRun out;
  for (std::size_t k = 0; k <= speeds.size(); ++k) {
    if (k > 0) centre += speeds[k - 1] * nrm;
    const RodSilhouette rod = syntheticRod(centre, angle, 6.0, 150.0);
    const cv::Mat img = renderer.renderRods({rod});
    t.beginFrame(img, identity);
    const long reinit_before = t.reinitialisations();
    for (int e = 0; e < 2; ++e) {
      if (k > 0) {
        t.track(e);
        continue;
      }
      TrackedEdge coarse;
      coarse.line = rod.line[e] / rod.line[e].head<2>().norm();
      coarse.p0 = rod.a_px;
      coarse.p1 = rod.b_px;
      EXPECT_EQ(t.initialise(e, coarse), EdgeStatus::Ok);
    }
    t.separatePair(0);
    for (int e = 0; e < 2; ++e) {
      if (!t.tracking(e)) {
        ++out.missed;
        continue;
      }
      const Vector3d truth = rod.line[e] / rod.line[e].head<2>().norm();
      const Vector2d mid = 0.5 * (t.edge(e).p0 + t.edge(e).p1);
      out.worst_px = std::max(out.worst_px, std::abs(truth.head<2>().dot(mid) + truth.z()));
      if (k >= 4) out.worst_after_start_px = std::max(out.worst_after_start_px, std::abs(truth.head<2>().dot(mid) + truth.z()));
    }
    out.missed += static_cast<int>(t.reinitialisations() - reinit_before);
  }
  out.wide = t.wideSearches();
  return out;
}
}  // namespace

TEST(EdgeSetTracker, ARenderedRodMovingNineToFifteenPixelsAFrameIsKeptWhereTheLastPositionSearchLosesIt) {
  // 9 px a frame from rest, then 12, then 15, then stopping: the prediction follows the steady
  // motion, the wide search (16 px) the jumps of speed.
  std::vector<double> speeds;
  for (double v : {9.0, 12.0, 15.0}) speeds.insert(speeds.end(), 6, v);
  speeds.insert(speeds.end(), 3, 0.0);
  const FastRodRun run = trackFastRod(speeds, {});
  EXPECT_EQ(run.missed, 0);
  EXPECT_GT(run.wide, 0) << "the wide search must have been needed";
  // A known weakness: the first jump, 9 px from rest, is found by the wide search on the shaded
  // rod's inner intensity slope, 5-6 px inside the true edge (a real edge, 100 inliers); the
  // normal search then walks back to the edge in three frames. From frame 4 on the edges are the
  // true ones.
  EXPECT_LT(run.worst_px, 7.0);
  EXPECT_LT(run.worst_after_start_px, 0.15);
  // The previous loop (the last position, the normal 4 px search) cannot follow 9 px a frame.
  FastMotionSettings previous_loop;
  previous_loop.predict = false;
  previous_loop.wide_search_factor = 1.0;
  EXPECT_GT(trackFastRod(speeds, previous_loop).missed, 10);
}

// ---------------------------------------------------------------------------------------------
// Corners.

namespace {
CameraIntrinsics planningCamera() { return CameraIntrinsics::fromMetric(0.004, 110000, 110000, 160, 120, 320, 240); }

std::array<Vector2d, 4> trueCorners(const CameraIntrinsics& cam, const Pose& cMo, double side) {
  std::array<Vector2d, 4> uv;
  const double h = side / 2, sx[4] = {-1, 1, 1, -1}, sy[4] = {-1, -1, 1, 1};
  for (int i = 0; i < 4; ++i) uv[i] = project(cam, cMo * Vector3d(sx[i] * h, sy[i] * h, 0)).uv;
  return uv;
}
}  // namespace

TEST(CornerExtraction, NoiseFreeCornersWithinATenthOfAPixel) {
  const CameraIntrinsics cam = planningCamera();
  RenderSettings rs;
  rs.width = cam.width;
  rs.height = cam.height;
  rs.background_level = 90;
  const double side = 0.04;
  for (const Pose& cMo : {poseFromTranslationRotationVector({0.01, -0.005, 0.4}, {0.2, -0.15, 0.6}),
                          poseFromTranslationRotationVector({-0.02, 0.01, 0.3}, {-0.1, 0.3, 2.8}),
                          poseFromTranslationRotationVector({0.0, 0.0, 0.5}, {0.0, 0.0, 0.0})}) {
    SceneRenderer renderer(rs);
    const cv::Mat img = renderer.renderPolygons(cornerTargetPolygons(cam, cMo, side));
    CornerTracker tracker({});
    std::array<Vector2d, 4> guess = trueCorners(cam, cMo, side);
    for (auto& g : guess) g += Vector2d(3.0, -2.0);  // coarse initial guess
    const CornerMeasurement& m = tracker.initialise(img, guess);
    const auto truth = trueCorners(cam, cMo, side);
    for (int i = 0; i < 4; ++i) {
      ASSERT_EQ(m.status[i], CornerStatus::Ok) << "corner " << i;
      EXPECT_LT((m.uv[i] - truth[i]).norm(), 0.1) << "corner " << i;
    }
  }
}

TEST(CornerTracker, TracksAMovingTargetAndReportsCornersLeavingTheImage) {
  const CameraIntrinsics cam = planningCamera();
  RenderSettings rs;
  rs.width = cam.width;
  rs.height = cam.height;
  rs.background_level = 90;
  rs.noise_std = 1.0;
  SceneRenderer renderer(rs);
  const double side = 0.04;
  Pose cMo = poseFromTranslationRotationVector({0.0, 0.0, 0.4}, {0.1, 0.1, 0.3});
  CornerTracker tracker({});
  tracker.initialise(renderer.renderPolygons(cornerTargetPolygons(cam, cMo, side)), trueCorners(cam, cMo, side));
  int lost_frame = -1;
  for (int k = 1; k <= 80; ++k) {
    // The target slides right by 4 px per frame and turns a little.
    cMo = poseFromTranslationRotationVector(cMo.translation() + Vector3d(4.0 * 0.4 / cam.fx, 0, 0),
                                            logSO3(cMo.linear()) + Vector3d(0, 0, 0.01));
    const CornerMeasurement& m = tracker.track(renderer.renderPolygons(cornerTargetPolygons(cam, cMo, side)));
    const auto truth = trueCorners(cam, cMo, side);
    for (int i = 0; i < 4; ++i) {
      if (m.status[i] == CornerStatus::Ok) {
        EXPECT_LT((m.uv[i] - truth[i]).norm(), 0.3) << "frame " << k << " corner " << i;
      } else if (lost_frame < 0) {
        lost_frame = k;
        EXPECT_EQ(m.status[i], CornerStatus::OutOfView);
        EXPECT_GT(truth[i].x(), cam.width - 15.0);  // lost because it reached the border
      }
    }
  }
  EXPECT_GT(lost_frame, 20);  // tracked for a while, then lost at the border
}

// ---------------------------------------------------------------------------------------------
// The I4R in the loop through images.

TEST(I4rImageLoop, PaperScenarioInImageModeConverges) {
  const Scenario sc = loadScenario(std::string(VSERVO_SOURCE_DIR) + "/scenarios/i4r_paper_images.yaml");
  I4rTask t = std::get<I4rTask>(sc.task);
  ASSERT_EQ(t.vision, VisionMode::Images);
  t.controller.lambda = 2.0;  // same task, fewer frames for the test
  t.stop.max_time_s = 5.0;
  t.stop.run_full_time = true;
  const RunResult r = runI4r(t);
  EXPECT_EQ(r.summary.last_step, StepStatus::Ok);
  EXPECT_LT(r.summary.final_position_error_m, 1e-3);
  EXPECT_LT(r.summary.final_rotation_error_deg, 0.5);
}

// ---------------------------------------------------------------------------------------------
// The four planning tests through images (vision: images in the rebuilt scenarios).

TEST(PlanningImageLoop, FourPlanningTestsInImageModeConvergeWithTheTrueErrorNearOnePixel) {
  for (int n = 1; n <= 4; ++n) {
    const std::string file = std::string(VSERVO_SOURCE_DIR) + "/scenarios/planning_test" + std::to_string(n) + "_images.yaml";
    const Scenario sc = loadScenario(file);
    const RunResult r = runScenario(sc);
    EXPECT_EQ(r.summary.status, RunStatus::Converged) << file << ": " << r.summary.message;
    EXPECT_TRUE(r.summary.arm->images);
    // Convergence is decided on the extracted corners (< 1 px); the true error adds the
    // extraction error (docs/vision.md).
    for (double e : r.summary.arm->final_pixel_error_px) EXPECT_LT(e, 1.5) << file;
    EXPECT_LT(r.summary.arm->max_corner_extraction_error_px, 1.5) << file;
  }
}

// ---------------------------------------------------------------------------------------------
// Trackers misused as a new user tried them (issue 25).

namespace {
/// A 384 x 288 grey image with a dark dot of radius 8 px at (190, 140).
cv::Mat dotImage() {
  cv::Mat grey(288, 384, CV_8UC1, cv::Scalar(200));
  cv::circle(grey, cv::Point(190, 140), 8, cv::Scalar(30), cv::FILLED);
  return grey;
}
const CameraIntrinsics kSmallCam{400, 400, 192, 144, 384, 288};
}  // namespace

TEST(TrackerMisuse, ADotTrackerGivenAColourImageThrowsInvalidArgumentNamingTheTracker) {
  DotTracker dot(DotTrackerSettings{}, kSmallCam);
  const cv::Mat grey = dotImage();
  ASSERT_TRUE(dot.initialise(grey, {190, 140}));
  cv::Mat colour;
  cv::cvtColor(grey, colour, cv::COLOR_GRAY2BGR);
  try {
    dot.track(colour);
    ADD_FAILURE() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("DotTracker"), std::string::npos) << e.what();
  }
  EXPECT_THROW(DotTracker(DotTrackerSettings{}, kSmallCam).initialise(colour, {190, 140}), InvalidArgument);
  CornerPointTracker corner(CornerPointTrackerSettings{}, kSmallCam);
  EXPECT_THROW(corner.initialise(colour, {190, 140}), InvalidArgument);
  LineTracker line(LineTrackerSettings{}, kSmallCam);
  EXPECT_THROW(line.initialise(colour, {100, 100}, {200, 100}), InvalidArgument);
}

TEST(TrackerMisuse, ADotTrackerSeededAtNaNFindsNoDot) {
  DotTracker dot(DotTrackerSettings{}, kSmallCam);
  EXPECT_FALSE(dot.initialise(dotImage(), {kNaN, 100}));
  // The case (a dot found at (9.6, 91.6) px): a NaN x lands on column 0, here dark, and a
  // dot near the left edge at the seed's height is taken, the distance check being NaN.
  cv::Mat edge_dot = dotImage();
  cv::rectangle(edge_dot, cv::Rect(0, 97, 3, 7), cv::Scalar(30), cv::FILLED);
  cv::circle(edge_dot, cv::Point(12, 92), 5, cv::Scalar(30), cv::FILLED);
  EXPECT_FALSE(dot.initialise(edge_dot, {kNaN, 100})) << dot.centroid().transpose();
  EXPECT_EQ(dot.status(), FeatureStatus::NotFound);
  EXPECT_TRUE(dot.initialise(edge_dot, {12, 92}));  // the same dot from a finite seed
  EXPECT_FALSE(dot.initialise(dotImage(), {190, kInf}));
  EXPECT_EQ(dot.status(), FeatureStatus::NotFound);
  EXPECT_TRUE(dot.initialise(dotImage(), {190, 140}));
}

TEST(TrackerMisuse, ALostDotOrCornerHasNaNCoordinatesNotTheLastOnes) {
  // Issue 25 P6: a lost feature is NaN and its status, everywhere; the tracker keeps where it
  // was last seen (lastCentroid(), lastPosition()) to find it again.
  const cv::Mat blank(288, 384, CV_8UC1, cv::Scalar(200));
  DotTracker dot(DotTrackerSettings{}, kSmallCam);
  EXPECT_FALSE(dot.centroid().allFinite()) << "nothing tracked yet";
  ASSERT_TRUE(dot.initialise(dotImage(), {190, 140}));
  EXPECT_NEAR((dot.centroid() - Vector2d(190, 140)).norm(), 0.0, 0.2);
  EXPECT_FALSE(dot.track(blank));
  EXPECT_EQ(dot.status(), FeatureStatus::NotFound);
  EXPECT_TRUE(dot.centroid().array().isNaN().all()) << dot.centroid().transpose();
  EXPECT_TRUE(dot.normalized().array().isNaN().all());
  EXPECT_NEAR((dot.lastCentroid() - Vector2d(190, 140)).norm(), 0.0, 0.2);
  EXPECT_TRUE(dot.track(dotImage()));
  EXPECT_NEAR((dot.centroid() - Vector2d(190, 140)).norm(), 0.0, 0.2);

  cv::Mat square(288, 384, CV_8UC1, cv::Scalar(200));
  cv::rectangle(square, cv::Rect(150, 100, 80, 70), cv::Scalar(40), cv::FILLED);
  CornerPointTracker corner(CornerPointTrackerSettings{}, kSmallCam);
  ASSERT_TRUE(corner.initialise(square, {151, 101}));
  EXPECT_FALSE(corner.track(blank));
  EXPECT_TRUE(corner.position().array().isNaN().all()) << corner.position().transpose();
  EXPECT_TRUE(corner.lastPosition().allFinite());
}

TEST(TrackerMisuse, ATrackerWhoseCameraModelHasAnotherSizeThanTheImageThrows) {
  const CameraIntrinsics big{800, 800, 512, 384, 1024, 768};
  DotTracker dot(DotTrackerSettings{}, big);
  try {
    dot.initialise(dotImage(), {190, 140});
    ADD_FAILURE() << "no exception";
  } catch (const InvalidArgument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("384 x 288"), std::string::npos) << what;
    EXPECT_NE(what.find("1024 x 768"), std::string::npos) << what;
  }
  DotTracker ok(DotTrackerSettings{}, kSmallCam);
  ASSERT_TRUE(ok.initialise(dotImage(), {190, 140}));
  cv::Mat bigger(768, 1024, CV_8UC1, cv::Scalar(200));
  EXPECT_THROW(ok.track(bigger), InvalidArgument);
  CornerPointTracker corner(CornerPointTrackerSettings{}, big);
  EXPECT_THROW(corner.initialise(dotImage(), {190, 140}), InvalidArgument);
}

TEST(RenderedRodCameraSize, RenderSettingsOfAnotherSizeThanTheCameraAreRefusedNotIgnored) {
  const I4rView v;
  const KinematicI4r robot(v.m, {Vector3d(0, 0, -0.95), 0.0}, 1000.0);
  RodCameraSettings cs;
  cs.camera = v.cam;  // 1024 x 768
  cs.cMb = v.cMb;
  RenderSettings r;
  r.width = 640;
  r.height = 480;
  try {
    RenderedRodCamera camera(cs, r, robot);
    ADD_FAILURE() << "no exception";
  } catch (const InvalidArgument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("640 x 480"), std::string::npos) << what;
    EXPECT_NE(what.find("1024 x 768"), std::string::npos) << what;
  }
  r.width = 1024;
  r.height = 768;
  EXPECT_NO_THROW(RenderedRodCamera(cs, r, robot));
}
