// Lens distortion: the camera model against OpenCV (projection, undistortion), its Jacobian,
// the fold, the zero-distortion path, the renderer through a lens, the trackers in ideal pixels,
// and the image loops (I4R, planning Test 2) with k1 = -0.25.
#include <cmath>
#include <numbers>
#include <random>

#include <opencv2/calib3d.hpp>

#include "test_helpers.hpp"
#include "vservo/experiments/i4r.hpp"
#include "vservo/experiments/scenario.hpp"
#include "vservo/features/cylinder_edge.hpp"
#include "vservo/vision/pnp.hpp"
#include "vservo/io/scenario_file.hpp"
#include "vservo/simulation/rod_cameras.hpp"
#include "vservo/vision/corner_tracker.hpp"
#include "vservo/vision/edge_tracker.hpp"
#include "vservo/vision/image_lens.hpp"
#include "vservo/vision/render.hpp"
#include "vservo/vision/rod_edge_extractor.hpp"
#include "vservo/core/units.hpp"

using namespace vservo;

namespace {

CameraIntrinsics camera640(const LensDistortion& d) {
  CameraIntrinsics c{520.0, 515.0, 322.5, 241.0, 640, 480};
  c.distortion = d;
  return c;
}

/// A few lenses: strong barrel, pincushion, with tangential terms and k3 (a calibrated webcam).
std::vector<LensDistortion> lenses() {
  return {{-0.25, 0.0, 0.0, 0.0, 0.0},
          {0.12, -0.05, 0.0, 0.0, 0.0},
          {-0.28, 0.09, 1.2e-3, -8e-4, -0.01},
          {-0.41, 0.22, -2e-3, 1.5e-3, -0.06}};
}

cv::Mat cvK(const CameraIntrinsics& c) { return (cv::Mat_<double>(3, 3) << c.fx, 0, c.u0, 0, c.fy, c.v0, 0, 0, 1); }
cv::Mat cvD(const LensDistortion& d) { return (cv::Mat_<double>(1, 5) << d.k1, d.k2, d.p1, d.p2, d.k3); }
}  // namespace

// ---------------------------------------------------------------------------------------------
// The model.

TEST(LensDistortion, ProjectionMatchesOpenCvProjectPoints) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-0.5, 0.5), z(0.8, 2.0);
  for (const LensDistortion& d : lenses()) {
    const CameraIntrinsics cam = camera640(d);
    std::vector<cv::Point3d> pts;
    for (int i = 0; i < 200; ++i) {
      const double Z = z(rng);
      pts.emplace_back(u(rng) * Z, u(rng) * Z, Z);
    }
    std::vector<cv::Point2d> cv_uv;
    cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), cvK(cam), cvD(d), cv_uv);
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const Projection p = project(cam, Vector3d(pts[i].x, pts[i].y, pts[i].z));
      EXPECT_NEAR(p.uv.x(), cv_uv[i].x, 1e-9);
      EXPECT_NEAR(p.uv.y(), cv_uv[i].y, 1e-9);
      EXPECT_NEAR(p.xy.x(), pts[i].x / pts[i].z, 1e-15);  // xy stays undistorted
    }
  }
}

TEST(LensDistortion, UndistortionMatchesOpenCvUndistortPointsIterated) {
  std::mt19937_64 rng(4);
  for (const LensDistortion& d : lenses()) {
    const CameraIntrinsics cam = camera640(d);
    std::uniform_real_distribution<double> uu(5.0, 635.0), vv(5.0, 475.0);
    std::vector<cv::Point2d> uv;
    for (int i = 0; i < 200; ++i) uv.emplace_back(uu(rng), vv(rng));
    std::vector<cv::Point2d> cv_xy;
    // OpenCV's default is 5 fixed-point iterations; iterated to convergence for the comparison.
    cv::undistortPoints(uv, cv_xy, cvK(cam), cvD(d), cv::noArray(), cv::noArray(),
                        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 500, 1e-15));
    for (std::size_t i = 0; i < uv.size(); ++i) {
      const Vector2d xy = cam.normalizedFromImage(Vector2d(uv[i].x, uv[i].y));
      ASSERT_TRUE(xy.allFinite()) << i;
      EXPECT_NEAR(xy.x(), cv_xy[i].x, 1e-9) << "k1 " << d.k1;
      EXPECT_NEAR(xy.y(), cv_xy[i].y, 1e-9) << "k1 " << d.k1;
    }
  }
}

TEST(LensDistortion, UndistortThenDistortIsTheIdentityToTwelveDigits) {
  for (const LensDistortion& d : lenses()) {
    const CameraIntrinsics cam = camera640(d);
    double worst_px = 0.0, worst_norm = 0.0;
    int beyond = 0;
    for (int v = 0; v < 480; v += 8)
      for (int u = 0; u < 640; u += 8) {
        const Vector2d uv(u + 0.25, v + 0.75);
        const Vector2d xy = cam.normalizedFromImage(uv);
        if (!xy.allFinite()) {
          // Only beyond the largest distorted radius of the model (the fold of k1 = -0.25).
          const double rm = d.maxRadius();
          ASSERT_TRUE(std::isfinite(rm)) << uv.transpose();
          const double rd_max = rm * (1.0 + rm * rm * (d.k1 + rm * rm * (d.k2 + rm * rm * d.k3)));
          EXPECT_GT(cam.toNormalized(uv).norm(), 0.99 * rd_max) << uv.transpose();
          ++beyond;
          continue;
        }
        worst_px = std::max(worst_px, (cam.imagePixel(xy) - uv).norm());
        // and the other way: distort, then undistort
        Vector2d back;
        ASSERT_TRUE(d.undistort(d.distort(xy), back));
        worst_norm = std::max(worst_norm, (back - xy).norm());
        // ideal <-> image
        EXPECT_LT((cam.imageFromIdeal(cam.idealFromImage(uv)) - uv).norm(), 1e-9);
      }
    EXPECT_LT(worst_px, 1e-9);
    EXPECT_LT(worst_norm, 1e-12);
    EXPECT_LT(beyond, 20) << "k1 " << d.k1;  // the image corners of the strong barrel lens only
  }
}

TEST(LensDistortion, JacobianMatchesFiniteDifferences) {
  for (const LensDistortion& d : lenses())
    for (const Vector2d& xy : {Vector2d(0.1, -0.2), Vector2d(-0.45, 0.3), Vector2d(0.6, 0.05)}) {
      const Eigen::MatrixXd num = vservo::testing::numericJacobian(
          [&](const Eigen::Vector2d& p) -> Eigen::VectorXd { return d.distort(p); }, Eigen::Vector2d(xy), 1e-6);
      EXPECT_LT(vservo::testing::relativeError(d.jacobian(xy), num), 1e-8);
    }
}

TEST(LensDistortion, ZeroDistortionTakesThePinholePathBitForBit) {
  const CameraIntrinsics cam{600, 600, 512, 384, 1024, 768};
  ASSERT_FALSE(cam.hasDistortion());
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-0.6, 0.6);
  for (int i = 0; i < 100; ++i) {
    const Vector3d P(u(rng), u(rng), 1.0 + std::abs(u(rng)));
    const Projection p = project(cam, P);
    const Vector2d xy = P.head<2>() / P.z();
    EXPECT_EQ(p.uv, cam.toPixel(xy));  // bitwise
    EXPECT_EQ(cam.imagePixel(xy), cam.toPixel(xy));
    EXPECT_EQ(cam.normalizedFromImage(p.uv), cam.toNormalized(p.uv));
    EXPECT_EQ(cam.idealFromImage(p.uv), p.uv);
  }
  // And a renderer given the camera renders the same image as one that is not.
  RenderSettings rs;
  rs.width = 1024;
  rs.height = 768;
  rs.noise_std = 1.0;
  SceneRenderer a(rs), b(rs, cam);
  EXPECT_FALSE(b.distorts());
  std::vector<FlatPolygon> scene = {{{{300, 200}, {700, 250}, {650, 600}, {280, 550}}, 200.0, 1.0}};
  EXPECT_EQ(cv::norm(a.renderPolygons(scene), b.renderPolygons(scene), cv::NORM_INF), 0.0);
}

TEST(LensDistortion, PointsBeyondTheFoldAreNeitherProjectedNorUndistorted) {
  LensDistortion d;
  d.k1 = -0.25;  // r (1 - r^2 / 4) peaks at r = 1 / sqrt(0.75)
  EXPECT_NEAR(d.maxRadius(), 1.0 / std::sqrt(0.75), 1e-9);
  CameraIntrinsics cam{600, 600, 512, 384, 1024, 768};
  cam.distortion = d;
  // The largest distorted radius is 0.77: a pixel 500 px from the centre has no preimage.
  EXPECT_FALSE(cam.normalizedFromImage(Vector2d(1012, 384)).allFinite());
  Vector2d xy;
  EXPECT_FALSE(d.undistort(Vector2d(0.8, 0.0), xy));
  EXPECT_TRUE(d.undistort(Vector2d(0.7, 0.0), xy));
  // A point beyond the fold maps back into the image by the formula, but is not in view.
  const Projection p = project(cam, Vector3d(1.3, 0.0, 1.0));
  EXPECT_TRUE(cam.contains(p.uv));
  EXPECT_EQ(p.visibility, Visibility::OutsideImage);
  EXPECT_EQ(project(cam, Vector3d(0.9, 0.0, 1.0)).visibility, Visibility::InView);
  // A camera whose distortion folds next to the axis, or a NaN coefficient, is refused by name.
  cam.distortion.k1 = -50.0;
  EXPECT_NE(cam.validate().find("distortion."), std::string::npos) << cam.validate();
  cam.distortion.k1 = kNaN;
  EXPECT_EQ(cam.validate(), "distortion.k1: must be finite");
  cam.distortion.k1 = 0.0;
  cam.distortion.p2 = 1e9;
  EXPECT_NE(cam.validate().find("distortion.p2"), std::string::npos);
}

TEST(LensDistortion, PnpWithDistortionRecoversThePoseFromDistortedPixels) {
  const CameraIntrinsics cam = camera640(lenses()[2]);
  Eigen::Matrix3Xd oP(3, 4);
  oP << -0.05, 0.05, 0.05, -0.05, -0.05, -0.05, 0.05, 0.05, 0, 0, 0, 0;
  const Pose cMo = poseFromTranslationRotationVector(Vector3d(0.08, -0.05, 0.4), Vector3d(0.3, -0.2, 0.1));
  Eigen::Matrix2Xd uv(2, 4);
  for (int i = 0; i < 4; ++i) uv.col(i) = project(cam, cMo * Vector3d(oP.col(i))).uv;
  const auto r = solvePnp(cam, oP, uv);
  ASSERT_TRUE(r);
  EXPECT_LT((r->cMo.translation() - cMo.translation()).norm(), 1e-7);
  EXPECT_LT(r->rms_reprojection_px, 1e-6);
  // The pinhole model on the same pixels is off.
  CameraIntrinsics pinhole = cam;
  pinhole.distortion = {};
  const auto wrong = solvePnp(pinhole, oP, uv);
  ASSERT_TRUE(wrong);
  EXPECT_GT((wrong->cMo.translation() - cMo.translation()).norm(), 1e-3);
}

// ---------------------------------------------------------------------------------------------
// Rendering through the lens and tracking in ideal pixels.

namespace {
/// A light rectangle (ideal pixels) with one long edge along `line` through the image.
std::vector<FlatPolygon> halfPlaneScene(const Vector2d& a, const Vector2d& b) {
  const Vector2d d = (b - a).normalized(), n(-d.y(), d.x());
  FlatPolygon p;
  p.vertices = {a, b, b + 300.0 * n, a + 300.0 * n};
  p.level = 190.0;
  return {p};
}
}  // namespace

TEST(LensDistortion, AStraightEdgeRenderedThroughTheLensIsTrackedStraightInIdealPixels) {
  // A strong barrel lens; the edge runs across the image 150 px from its centre, where the
  // distortion bends it by several pixels.
  const CameraIntrinsics cam = camera640({-0.25, 0.0, 0.0, 0.0, 0.0});
  RenderSettings rs;
  rs.width = 640;
  rs.height = 480;
  SceneRenderer renderer(rs, cam);
  ASSERT_TRUE(renderer.distorts());
  const Vector2d a(40, 90), b(600, 110);  // ideal pixels
  const cv::Mat img = renderer.renderPolygons(halfPlaneScene(a, b));
  const Vector2d d = (b - a).normalized(), n(-d.y(), d.x());
  TrackedEdge predicted;
  predicted.line = Vector3d(-n.x(), -n.y(), n.dot(a)) ;  // object (the rectangle) on the negative side
  predicted.line.z() += 1.0;                              // 1 px off
  predicted.p0 = a + 40.0 * d;
  predicted.p1 = b - 40.0 * d;
  predicted.polarity = 0.0;
  const ImageLens lens(cam);
  TrackedEdge out;
  ASSERT_EQ(trackEdge(EdgeImage(img, &lens), predicted, {}, out), EdgeStatus::Ok);
  const Vector3d truth(-n.x(), -n.y(), n.dot(a));
  // The scatter of the edge points (resampling: OpenCV's remap interpolates at 1/32 px; 8 bits)
  // is 0.055 px; the line itself is within a thousandth of a pixel and degree.
  EXPECT_LT(out.rms_px, 0.08);
  EXPECT_LT(std::abs(out.line.head<2>().dot(0.5 * (a + b)) + out.line.z()), 0.05);
  EXPECT_LT(std::acos(std::min(1.0, std::abs(out.line.head<2>().dot(truth.head<2>())))) * kDegPerRad, 0.01);
  // Without the lens the image edge is a curve: the straight fit misses it by pixels (its
  // distance to the ideal line at the centre is the distortion there).
  TrackedEdge curved;
  MovingEdgeSettings wide;
  wide.search_range_px = 12.0;
  if (trackEdge(EdgeImage(img), predicted, wide, curved) == EdgeStatus::Ok) {
    EXPECT_GT(curved.rms_px, 0.5);
  }
}

TEST(LensDistortion, CornersOfADistortedTargetWithinATenthOfAPixel) {
  // The planning target at the second paper's camera with k1 = -0.25, three poses.
  CameraIntrinsics cam{440, 440, 120, 187, 320, 240};
  cam.distortion.k1 = -0.25;
  RenderSettings rs;
  rs.width = 320;
  rs.height = 240;
  rs.noise_std = 0.0;
  SceneRenderer renderer(rs, cam);
  const double side = 0.0373;
  for (const Vector3d& t : {Vector3d(0.0, -0.02, 0.35), Vector3d(0.08, -0.1, 0.4), Vector3d(-0.02, 0.0, 0.3)}) {
    const Pose cMo = poseFromTranslationRotationVector(t, Vector3d(0.25, -0.15, 0.4));
    const cv::Mat img = renderer.renderPolygons(cornerTargetPolygons(cam, cMo, side));
    std::array<Vector2d, 4> truth, guess;
    const double h = side / 2;
    const Vector2d c[4] = {{-h, -h}, {h, -h}, {h, h}, {-h, h}};
    for (int i = 0; i < 4; ++i) {
      truth[i] = project(cam, cMo * Vector3d(c[i].x(), c[i].y(), 0.0)).uv;
      guess[i] = truth[i] + Vector2d(1.5, -1.0);
    }
    CornerTracker with_lens({}), without({});
    with_lens.setLens(cam);
    const CornerMeasurement& m = with_lens.initialise(img, guess);
    ASSERT_TRUE(m.allOk());
    ASSERT_TRUE(with_lens.refinedByEdges());
    double worst = 0.0, worst_pinhole = 0.0;
    for (int i = 0; i < 4; ++i) worst = std::max(worst, (m.uv[i] - truth[i]).norm());
    const CornerMeasurement& w = without.initialise(img, guess);
    for (int i = 0; i < 4; ++i)
      if (w.status[i] == CornerStatus::Ok) worst_pinhole = std::max(worst_pinhole, (w.uv[i] - truth[i]).norm());
    EXPECT_LT(worst, 0.1) << t.transpose() << " (pinhole refinement: " << worst_pinhole << " px)";
  }
}

TEST(LensDistortion, RodEdgesThroughAStrongLensWithinATenthOfADegree) {
  // The I4R at its start and goal poses through k1 = -0.25 (scenarios/i4r_paper_images_distorted):
  // every edge found, camera-frame normals within 0.1 deg of the truth.
  const Scenario sc = loadScenario(std::string(VSERVO_SOURCE_DIR) + "/scenarios/i4r_paper_images_distorted.yaml");
  I4rTask t = std::get<I4rTask>(sc.task);
  ASSERT_TRUE(t.camera.hasDistortion());
  t.render.noise_std = 0.0;
  const LegEdgeModel model = t.calibration_error.apply(t.robot, t.camera, t.cMb);
  KinematicI4r robot(t.robot, t.start, t.joint_rate_hz);
  RodCameraSettings cs;
  cs.camera = t.camera;
  cs.cMb = t.cMb;
  RenderedRodCamera camera(cs, t.render.atResolutionOf(cs.camera), robot);
  for (const I4rPose& pose : {t.start, t.goal}) {
    JointVector4 q;
    inverseKinematics(t.robot, pose, q);
    Frame f;
    camera.renderAt(q, pose, 0.0, f);
    RodEdgeExtractor ex(model, t.extraction, 2);
    ex.initialiseAt(pose);
    Measurements m(0, 16);
    ex.extract(f, m);
    double worst = 0.0;
    for (int i = 0; i < 16; ++i) {
      ASSERT_EQ(m.line_status[i], FeatureStatus::Ok) << "edge " << i;
      const Vector3d a = camera.rodImages()[i / 2].n[i % 2], b = cameraNormal(t.camera.K(), m.lines.col(i));
      worst = std::max(worst, std::atan2(a.cross(b).norm(), a.dot(b)) * kDegPerRad);
    }
    EXPECT_LT(worst, 0.1);
    // A pinhole model of the same camera (the lens ignored) fits straight lines to curved edges.
    LegEdgeModel pinhole = model;
    pinhole.camera.distortion = {};
    RodEdgeExtractor naive(pinhole, t.extraction, 2);
    naive.initialiseAt(pose);
    naive.extract(f, m);
    double worst_naive = 0.0;
    int lost = 0;
    for (int i = 0; i < 16; ++i) {
      if (m.line_status[i] != FeatureStatus::Ok) {
        ++lost;
        continue;
      }
      const Vector3d a = camera.rodImages()[i / 2].n[i % 2], b = cameraNormal(t.camera.K(), m.lines.col(i));
      worst_naive = std::max(worst_naive, std::atan2(a.cross(b).norm(), a.dot(b)) * kDegPerRad);
    }
    EXPECT_TRUE(lost > 0 || worst_naive > 1.0) << "lost " << lost << ", worst " << worst_naive << " deg";
  }
}

