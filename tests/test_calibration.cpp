// Camera calibration (vision/calibration.hpp, `vservo calibrate`) on real pattern images (ViSP's
// circle grid, OpenCV's chessboard views) against the published references, on rendered views
// through a known lens, its refusals; hand-eye calibration (vision/hand_eye.hpp) on synthetic
// stations with a known eMc.
#include <cmath>
#include <filesystem>
#include <fstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "../tools/hand_eye/hand_eye_synthetic.hpp"
#include "real_data.hpp"
#include "vservo/core/error.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/io/camera_files.hpp"
#include "vservo/vision/calibration.hpp"
#include "vservo/vision/hand_eye.hpp"
#include "vservo/vision/render.hpp"
#include "vservo/core/units.hpp"

namespace fs = std::filesystem;
using namespace vservo;
using vservo::testing::opencvSamples;
using vservo::testing::vispImages;

namespace {
std::vector<std::string> chessboardViews() {
  std::vector<std::string> f;
  for (int k : {1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 12, 13, 14}) f.push_back(cv::format("%s/left%02d.jpg", opencvSamples().c_str(), k));
  return f;
}

std::string expectRefusal(const std::vector<std::string>& files, const CalibrationSettings& s) {
  try {
    calibrateFromImages(files, s);
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  ADD_FAILURE() << "calibrated, should have refused";
  return {};
}

CalibrationSettings grid36() {
  CalibrationSettings s;
  s.pattern = CalibrationPattern::SymmetricCircles;
  s.columns = s.rows = 6;
  s.spacing_m = 0.03;
  s.radial_terms = 2;  // four views: k3 and the tangential terms are not determined
  s.tangential = false;
  return s;
}

CalibrationSettings chessboard() {
  CalibrationSettings s;
  s.columns = 9;
  s.rows = 6;
  s.spacing_m = 0.025;
  return s;
}
}  // namespace

TEST(Calibration, VispsCircleGridGivesViSPsPublishedIntrinsics) {
  VSERVO_REQUIRE_REAL_DATA(vispImages());
  std::vector<std::string> files;
  for (int k = 1; k <= 4; ++k) files.push_back(cv::format("%s/calibration/grid36-%02d.pgm", vispImages().c_str(), k));
  const CalibrationResult r = calibrateFromImages(files, grid36());
  EXPECT_EQ(r.used_views, 4);
  EXPECT_LT(r.rms_px, 0.35);
  // ViSP's calibration of these four images (visp_camera_calibration's documentation): fx 548.84,
  // fy 541.05, u0 309.68, v0 246.39 px (with its own one-term distortion model).
  EXPECT_NEAR(r.camera.fx, 548.84, 0.01 * 548.84);
  EXPECT_NEAR(r.camera.fy, 541.05, 0.01 * 541.05);
  EXPECT_NEAR(r.camera.u0, 309.68, 4.0);
  EXPECT_NEAR(r.camera.v0, 246.39, 4.0);
  for (std::size_t k = 0; k < 4; ++k) EXPECT_GT(r.std_dev[k], 0.0);  // each parameter's 1-sigma
  EXPECT_EQ(r.std_dev[8], 0.0);                                       // k3 fixed
  for (const auto& v : r.views) EXPECT_LT(v.rms_px, 0.5) << v.file;
}

TEST(Calibration, OpenCvsChessboardViewsGiveTheShippedIntrinsics) {
  VSERVO_REQUIRE_REAL_DATA(opencvSamples());
  CalibrationSettings s = chessboard();
  s.fix_aspect_ratio = true;  // as the shipped left_intrinsics.yml (flags: 2)
  const CalibrationResult r = calibrateFromImages(chessboardViews(), s);
  EXPECT_EQ(r.used_views, 13);
  // left_intrinsics.yml: f 535.92 px, (342.28, 235.57), k1 -0.266, RMS 0.39 px.
  EXPECT_NEAR(r.camera.fx, 535.92, 0.01 * 535.92);
  EXPECT_NEAR(r.camera.u0, 342.28, 3.0);
  EXPECT_NEAR(r.camera.v0, 235.57, 3.0);
  EXPECT_NEAR(r.camera.distortion.k1, -0.266, 0.05);
  EXPECT_LT(r.rms_px, 0.39);  // sub-pixel corners by findChessboardCornersSB
  // The camera block round-trips through the file the scenarios read.
  const fs::path f = fs::temp_directory_path() / ("vservo_cam_" + std::to_string(::getpid()) + ".yaml");
  std::ofstream(f) << cameraBlockYaml(r.camera, "a test");
  const CameraIntrinsics back = loadCameraFile(f);
  EXPECT_NEAR(back.fx, r.camera.fx, 1e-8);
  EXPECT_NEAR(back.distortion.k1, r.camera.distortion.k1, 1e-10);
  fs::remove(f);
}

TEST(Calibration, RecoversAKnownLensFromRenderedChessboardViews) {
  // A chessboard rendered area-exact through k1 = -0.2 (vision/render.hpp), eight tilted views.
  CameraIntrinsics cam{520.0, 515.0, 322.5, 241.0, 640, 480};
  cam.distortion = {-0.2, 0.05, 1e-3, -5e-4, 0.0};
  RenderSettings rs;
  rs.width = 640;
  rs.height = 480;
  rs.background_texture = 0.0;
  rs.noise_std = 1.0;
  SceneRenderer renderer(rs, cam);
  CalibrationSettings s = chessboard();
  s.radial_terms = 2;  // the true k3 is 0; a free k3 overfits views that leave the corners empty
  const double sq = s.spacing_m;
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<CalibrationView> views;
  for (int i = 0; i < 8; ++i) {
    const Vector3d tilt(u(rng) * 0.5, u(rng) * 0.5, u(rng) * 0.3);
    // The board's centre 0.35-0.45 m ahead.
    const Pose cMo = poseFromTranslationRotationVector(Vector3d(u(rng) * 0.06, u(rng) * 0.05, 0.32 + u(rng) * 0.04), tilt) *
                     poseFromTranslationRotationVector(Vector3d(-5 * sq, -3.5 * sq, 0.0), Vector3d::Zero());
    auto px = [&](double x, double y) {
      const Vector3d c = cMo * Vector3d(x, y, 0.0);
      return cam.toPixel(c.head<2>() / c.z());  // ideal pixels: the renderer distorts
    };
    std::vector<FlatPolygon> scene;
    scene.push_back({{px(-sq, -sq), px(11 * sq, -sq), px(11 * sq, 8 * sq), px(-sq, 8 * sq)}, 230.0, 2.0});
    for (int r = 0; r < 7; ++r)
      for (int c = 0; c < 10; ++c)
        if ((r + c) % 2 == 0)
          scene.push_back({{px(c * sq, r * sq), px((c + 1) * sq, r * sq), px((c + 1) * sq, (r + 1) * sq), px(c * sq, (r + 1) * sq)},
                           25.0, 1.0});
    const cv::Mat img = renderer.renderPolygons(scene);
    CalibrationView v;
    v.file = "view" + std::to_string(i);
    ASSERT_TRUE(detectPattern(img, s, v.uv)) << v.file;
    views.push_back(v);
  }
  const CalibrationResult r = calibrateFromPoints(views, 640, 480, s);
  EXPECT_LT(r.rms_px, 0.15);
  EXPECT_NEAR(r.camera.fx, cam.fx, 0.005 * cam.fx);
  EXPECT_NEAR(r.camera.fy, cam.fy, 0.005 * cam.fy);
  EXPECT_NEAR(r.camera.u0, cam.u0, 1.5);
  EXPECT_NEAR(r.camera.v0, cam.v0, 1.5);
  EXPECT_NEAR(r.camera.distortion.k1, cam.distortion.k1, 0.02);
  // The lens, compared where it matters: where the calibrated model puts the true camera's
  // image points, over the part of the image the views covered (a fit says nothing beyond).
  double covered = 0.0;
  for (const auto& v : views)
    for (const auto& p : v.uv) covered = std::max(covered, cam.normalizedFromImage(p).norm());
  double worst = 0.0;
  for (int v = 0; v < 480; v += 20)
    for (int c = 0; c < 640; c += 20) {
      const Vector2d xy = cam.normalizedFromImage(Vector2d(c, v));
      if (xy.norm() > covered) continue;
      worst = std::max(worst, (r.camera.imagePixel(xy) - Vector2d(c, v)).norm());
    }
  EXPECT_GT(covered, 0.5);
  EXPECT_LT(worst, 0.5);
}

TEST(Calibration, RefusesBadImagesByName) {
  VSERVO_REQUIRE_REAL_DATA(opencvSamples());
  VSERVO_REQUIRE_REAL_DATA(vispImages());
  const fs::path dir = fs::temp_directory_path() / ("vservo_calib_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const auto views = chessboardViews();
  // Unreadable.
  std::ofstream(dir / "broken.jpg") << "not a jpeg at all";
  EXPECT_NE(expectRefusal({views[0], (dir / "broken.jpg").string(), views[1]}, chessboard()).find("broken.jpg: cannot be read"),
            std::string::npos);
  // Mixed sizes.
  cv::Mat big;
  cv::resize(cv::imread(views[2]), big, cv::Size(800, 600));
  cv::imwrite((dir / "big.png").string(), big);
  EXPECT_NE(expectRefusal({views[0], views[1], (dir / "big.png").string()}, chessboard()).find("big.png: is 800 x 600 px"),
            std::string::npos);
  // No pattern (an AprilTag image of the same size).
  const std::string tag = vispImages() + "/AprilTag/AprilTag.pgm";
  const std::string why = expectRefusal({views[0], views[1], tag, views[3]}, chessboard());
  EXPECT_NE(why.find("AprilTag.pgm: pattern not found"), std::string::npos) << why;
  // ... unless asked to skip it; then three views remain.
  CalibrationSettings skip = chessboard();
  skip.skip_unusable = true;
  const CalibrationResult r = calibrateFromImages({views[0], views[1], tag, views[3]}, skip);
  EXPECT_EQ(r.used_views, 3);
  EXPECT_EQ(r.views[2].reason, "pattern not found");
  // Fewer than three usable views.
  EXPECT_NE(expectRefusal({views[0], tag, views[1]}, skip).find("2 usable view(s), at least 3 needed"), std::string::npos);
  // The same view twice.
  fs::copy_file(views[4], dir / "again.jpg", fs::copy_options::overwrite_existing);
  EXPECT_NE(expectRefusal({views[4], views[5], (dir / "again.jpg").string()}, chessboard()).find("again.jpg: degenerate view"),
            std::string::npos);
  fs::remove_all(dir);
}

TEST(Calibration, ViewsThatCannotFixTheFocalLengthAreRefused) {
  // Three fronto-parallel views of a chessboard at one distance: only f / Z is observable.
  const CameraIntrinsics cam{520.0, 520.0, 320.0, 240.0, 640, 480};
  const CalibrationSettings s = chessboard();
  std::vector<CalibrationView> views;
  const std::vector<Vector3d> model = patternPoints(s);
  for (int i = 0; i < 3; ++i) {
    const Pose cMo = poseFromTranslationRotationVector(Vector3d(-0.1 + 0.02 * i, -0.06 + 0.01 * i, 0.5), Vector3d::Zero());
    CalibrationView v;
    v.file = "flat" + std::to_string(i) + ".png";
    for (const auto& p : model) v.uv.push_back(project(cam, cMo * p).uv + Vector2d(0.05 * (i - 1), 0.0));
    views.push_back(v);
  }
  try {
    const CalibrationResult r = calibrateFromPoints(views, 640, 480, s);
    FAIL() << "calibrated from fronto-parallel views: fx " << r.camera.fx << " +- " << r.std_dev[0];
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("degenerate views"), std::string::npos) << e.what();
  }
}

// ---------------------------------------------------------------------------------------------
// Hand-eye.

TEST(HandEye, EveryMethodRecoversTheKnownCameraMountFromExactPoses) {
  const Pose truth = synthetic::trueEmc();
  const auto s = synthetic::makeStations(10, 0.0, 0.0, 1);
  for (HandEyeMethod m : {HandEyeMethod::Tsai, HandEyeMethod::Park, HandEyeMethod::Horaud, HandEyeMethod::Andreff,
                          HandEyeMethod::Daniilidis}) {
    const HandEyeResult r = calibrateHandEye(s.bMe, s.cMo, m);
    EXPECT_LT((r.eMc.translation() - truth.translation()).norm(), 1e-9) << toString(m);
    EXPECT_LT(logSO3(truth.linear().transpose() * r.eMc.linear()).norm(), 1e-9) << toString(m);
    EXPECT_LT(r.translation_max_m, 1e-9);
    EXPECT_LT((r.bMo.translation() - synthetic::trueBmo().translation()).norm(), 1e-9);
  }
}

TEST(HandEye, ErrorsScaleWithThePoseNoiseAndTheResidualsShowIt) {
  const Pose truth = synthetic::trueEmc();
  // 0.2 deg and 0.2 mm of target-pose noise, 15 stations: docs/real-images.md's curves give a
  // median eMc error of 0.2 deg and 0.45 mm (Tsai); over 10 sets the worst stays within 3 times.
  double worst_r = 0.0, worst_t = 0.0, residual = 0.0;
  for (unsigned long seed = 1; seed <= 10; ++seed) {
    const auto s = synthetic::makeStations(15, 0.2, 0.2e-3, seed);
    const HandEyeResult r = calibrateHandEye(s.bMe, s.cMo, HandEyeMethod::Tsai);
    worst_r = std::max(worst_r, logSO3(truth.linear().transpose() * r.eMc.linear()).norm() * kDegPerRad);
    worst_t = std::max(worst_t, (r.eMc.translation() - truth.translation()).norm());
    residual = std::max(residual, r.translation_rms_m);
    // The true eMc on the same stations has residuals of the noise's size, and a wrong one larger.
    const HandEyeResult at_truth = handEyeResiduals(s.bMe, s.cMo, truth);
    const HandEyeResult wrong =
        handEyeResiduals(s.bMe, s.cMo, truth * poseFromTranslationRotationVector(Vector3d(0.02, 0, 0), Vector3d::Zero()));
    EXPECT_GT(wrong.translation_rms_m, 2.0 * at_truth.translation_rms_m);
  }
  EXPECT_LT(worst_r, 0.6);
  EXPECT_LT(worst_t, 1.5e-3);
  EXPECT_GT(residual, 1e-5);  // noise shows in the residuals
}

TEST(HandEye, RefusesTooFewStationsMismatchedListsAndOneAxisRotations) {
  const auto s = synthetic::makeStations(5, 0.0, 0.0, 2);
  EXPECT_THROW(calibrateHandEye({s.bMe[0], s.bMe[1]}, {s.cMo[0], s.cMo[1]}, HandEyeMethod::Tsai), InvalidArgument);
  EXPECT_THROW(calibrateHandEye(s.bMe, {s.cMo[0], s.cMo[1], s.cMo[2]}, HandEyeMethod::Park), InvalidArgument);
  std::vector<Pose> bad = s.bMe;
  bad[3].matrix()(0, 0) = kNaN;
  try {
    calibrateHandEye(bad, s.cMo, HandEyeMethod::Tsai);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("bMe[3]"), std::string::npos) << e.what();
  }
  // Rotations about z only: eMc's z translation is not determined.
  std::vector<Pose> bMe, cMo;
  const Pose eMc = synthetic::trueEmc(), bMo = synthetic::trueBmo();
  for (int i = 0; i < 5; ++i) {
    bMe.push_back(poseFromTranslationRotationVector(Vector3d(0.3 + 0.02 * i, 0.01 * i, 0.4), Vector3d(0, 0, 0.2 * i)));
    cMo.push_back((bMe.back() * eMc).inverse() * bMo);
  }
  try {
    calibrateHandEye(bMe, cMo, HandEyeMethod::Tsai);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("about one axis"), std::string::npos) << e.what();
  }
}
