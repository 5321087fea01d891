// simulation/target_camera.hpp + vision/corner_extractor.hpp: the planning target rendered at a
// camera pose and its four corners extracted, the pair the arm's image mode uses. The corners are
// measured against their exact projections; the normalised coordinates go through the
// controller's intrinsics (not the renderer's); a target out of view is reported, never guessed.
#include <gtest/gtest.h>

#include <cmath>

#include "vservo/simulation/target_camera.hpp"
#include "vservo/vision/corner_extractor.hpp"

using namespace vservo;

namespace {

CameraIntrinsics camera640() {
  CameraIntrinsics c;
  c.fx = 800.0;
  c.fy = 800.0;
  c.u0 = 320.0;
  c.v0 = 240.0;
  c.width = 640;
  c.height = 480;
  return c;
}

/// The camera 0.5 m above the target's plane, looking down at it, shifted by (dx, dy) m.
Pose lookingDown(double dx, double dy) {
  Pose bMc = Pose::Identity();
  bMc.linear() = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  bMc.translation() = Vector3d(0.01 + dx, 0.02 + dy, 0.5);
  return bMc;
}

struct Scene {
  CameraIntrinsics camera = camera640();
  PlanarSquareTarget target;
  RenderSettings render;
  Scene() { target.side_m = 0.1; render = RenderSettings().atResolutionOf(camera); }
};

double maxPixelError(const Measurements& m, const PointObservation& truth) {
  double e = 0.0;
  for (int i = 0; i < 4; ++i) e = std::max(e, (m.uv.col(i) - truth.uv.col(i)).norm());
  return e;
}

double meanPixelError(const Measurements& m, const PointObservation& truth) {
  double e = 0.0;
  for (int i = 0; i < 4; ++i) e += (m.uv.col(i) - truth.uv.col(i)).norm();
  return e / 4.0;
}

}  // namespace

// Measured here with the default render settings (blur 0.8 px, background texture 12 grey levels,
// which docs/vision.md's 0.014 px mean row does not have): mean 0.056 px, max 0.115 px over the 6
// frames. Bounds: every corner within 0.15 px, the mean within 0.08 px.
TEST(CornerExtractor, RenderedCornersWithinTheDocumentedErrorThenTrackedAsTheCameraMoves) {
  Scene s;
  Pose bMc = lookingDown(0.0, 0.0);
  RenderedTargetCamera cam(s.camera, s.target, s.render, 30.0, 30.0, [&] { return bMc; });
  CornerExtractor corners(CornerTrackerSettings{}, s.camera);
  EXPECT_EQ(corners.pointCount(), 4);
  Frame f;
  Measurements m;
  PointObservation truth = observePoints(s.camera, bMc, s.target.pointsInBase());
  ASSERT_TRUE(truth.all_in_image);
  cam.renderAt(bMc, 0.0, f);
  ASSERT_TRUE(f.has_image);
  corners.reinitialise(truth.uv + Eigen::Matrix<double, 2, 4>::Constant(3.0));  // a 3 px-off prediction
  corners.extract(f, m);
  ASSERT_TRUE(m.allPointsOk());
  double sum = meanPixelError(m, truth);
  EXPECT_LT(maxPixelError(m, truth), 0.15);
  for (int i = 0; i < 4; ++i) EXPECT_DOUBLE_EQ(m.depth_m(i), truth.Z(i)) << "the frame's simulated depth";
  // The camera moves 3 mm a frame (about 5 px): tracked, not re-initialised.
  const long inits = corners.initialisations();
  for (int k = 1; k <= 5; ++k) {
    bMc = lookingDown(0.003 * k, -0.002 * k);
    truth = observePoints(s.camera, bMc, s.target.pointsInBase());
    cam.renderAt(bMc, k / 30.0, f);
    corners.extract(f, m);
    ASSERT_TRUE(m.allPointsOk()) << "frame " << k;
    EXPECT_LT(maxPixelError(m, truth), 0.15) << "frame " << k;
    sum += meanPixelError(m, truth);
  }
  EXPECT_LT(sum / 6.0, 0.08) << "mean corner error over 6 frames";
  EXPECT_EQ(corners.initialisations(), inits);
  EXPECT_EQ(corners.lostFrames(), 0);
}

TEST(CornerExtractor, NormalisedCoordinatesUseTheControllersIntrinsicsNotTheRenderers) {
  Scene s;
  const Pose bMc = lookingDown(0.0, 0.0);
  RenderedTargetCamera cam(s.camera, s.target, s.render, 30.0, 30.0, [&] { return bMc; });
  CameraIntrinsics model = s.camera;
  model.fx *= 1.03;
  model.u0 += 4.0;
  CornerExtractor corners(CornerTrackerSettings{}, model);
  const PointObservation truth = observePoints(s.camera, bMc, s.target.pointsInBase());
  Frame f;
  Measurements m;
  cam.renderAt(bMc, 0.0, f);
  corners.reinitialise(truth.uv);
  corners.extract(f, m);
  ASSERT_TRUE(m.allPointsOk());
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(m.xy(0, i), (m.uv(0, i) - model.u0) / model.fx, 1e-12);
    EXPECT_NEAR(m.xy(1, i), (m.uv(1, i) - model.v0) / model.fy, 1e-12);
  }
}

TEST(CornerExtractor, ATargetOutOfViewIsReportedWithNanPixelsNeverGuessed) {
  Scene s;
  Pose bMc = lookingDown(0.0, 0.0);
  RenderedTargetCamera cam(s.camera, s.target, s.render, 30.0, 30.0, [&] { return bMc; });
  CornerExtractor corners(CornerTrackerSettings{}, s.camera);
  Frame f;
  Measurements m;
  const PointObservation truth = observePoints(s.camera, bMc, s.target.pointsInBase());
  cam.renderAt(bMc, 0.0, f);
  corners.reinitialise(truth.uv);
  corners.extract(f, m);
  ASSERT_TRUE(m.allPointsOk());
  bMc = lookingDown(0.6, 0.0);  // the target is now far outside the image
  cam.renderAt(bMc, 1.0 / 30.0, f);
  corners.extract(f, m);
  EXPECT_FALSE(m.allPointsOk());
  for (int i = 0; i < 4; ++i) {
    EXPECT_NE(m.point_status[static_cast<std::size_t>(i)], FeatureStatus::Ok) << i;
    EXPECT_TRUE(m.uv.col(i).array().isNaN().all()) << i;
  }
  EXPECT_GE(corners.lostFrames(), 1);
}

TEST(RenderedTargetCamera, DeliversFramesAtItsRateAndRefusesAResolutionOtherThanTheCameras) {
  Scene s;
  const Pose bMc = lookingDown(0.0, 0.0);
  RenderedTargetCamera cam(s.camera, s.target, s.render, 30.0, 90.0, [&] { return bMc; });
  Frame f;
  int fresh = 0;
  for (long cycle = 0; cycle < 9; ++cycle) {
    FrameRequest r;
    r.cycle = cycle;
    r.time_s = static_cast<double>(cycle) / 90.0;
    const FrameStatus st = cam.grab(r, f);
    EXPECT_TRUE(st == FrameStatus::New || st == FrameStatus::None) << toString(st);
    if (st == FrameStatus::New) {
      ++fresh;
      EXPECT_TRUE(f.has_image);
      EXPECT_EQ(f.image.width, 640);
      EXPECT_EQ(f.image.height, 480);
    }
  }
  EXPECT_EQ(fresh, 3) << "a 30 fps camera beside a 90 Hz loop: one frame in three cycles";
  RenderSettings wrong = s.render;
  wrong.width = 1024;
  EXPECT_THROW(RenderedTargetCamera(s.camera, s.target, wrong, 30.0, 90.0, [&] { return bMc; }), InvalidArgument);
}

TEST(CornerExtractor, AMeasurementsOfOtherSizesIsResizedNeverWrittenPast) {
  Scene s;
  const Pose bMc = lookingDown(0.0, 0.0);
  RenderedTargetCamera cam(s.camera, s.target, s.render, 30.0, 30.0, [&] { return bMc; });
  CornerExtractor corners(CornerTrackerSettings{}, s.camera);
  const PointObservation truth = observePoints(s.camera, bMc, s.target.pointsInBase());
  Frame f;
  cam.renderAt(bMc, 0.0, f);
  corners.reinitialise(truth.uv);
  Measurements m(1, 3);  // a caller's buffer of the wrong sizes (this segfaulted before)
  corners.extract(f, m);
  EXPECT_TRUE(m.hasSize(4, 0));
  EXPECT_TRUE(m.allPointsOk());
  EXPECT_LT(maxPixelError(m, truth), 0.15);
}
