// The hexapod in rendered images: the scene (legs and plate), and its 12 leg edges found and tracked
// by HexapodEdgeExtractor against the closed-form edges (simulation/hexapod_images.hpp,
// vision/hexapod_edge_extractor.hpp).
#include <gtest/gtest.h>

#include <cmath>

#include "vservo/core/error.hpp"
#include "vservo/core/units.hpp"
#include "vservo/experiments/hexapod.hpp"
#include "vservo/features/cylinder_edge.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/io/scenario_file.hpp"
#include "vservo/simulation/hexapod_images.hpp"
#include "vservo/vision/hexapod_edge_extractor.hpp"

namespace vservo {
namespace {

HexapodTask imagesTask() {
  const Scenario sc = loadScenario(std::filesystem::path(VSERVO_SOURCE_DIR) / "scenarios" / "hexapod_rotation30_images.yaml");
  return std::get<HexapodTask>(sc.task);
}

double worstEdgeErrorDeg(const Measurements& m, const std::array<RodImage, 6>& truth, const CameraIntrinsics& camera) {
  double worst = 0.0;
  for (int k = 0; k < kHexapodEdges; ++k) {
    EXPECT_EQ(m.line_status[static_cast<std::size_t>(k)], FeatureStatus::Ok) << "edge " << k;
    const Vector3d a = truth[static_cast<std::size_t>(k / 2)].n[k % 2], b = cameraNormal(camera.K(), m.lines.col(k));
    worst = std::max(worst, std::atan2(a.cross(b).norm(), a.dot(b)) * kDegPerRad);
  }
  return worst;
}

TEST(HexapodImages, TheTwelveEdgesAreFoundAndTrackedWithinAFewHundredthsOfADegree) {
  const HexapodTask t = imagesTask();
  KinematicHexapod robot(t.robot, t.start, 1000.0);
  HexapodCameraSettings cs;
  cs.camera = t.camera;
  cs.cMb = t.cMb;
  RenderedHexapodCamera camera(cs, t.render.atResolutionOf(t.camera), robot);
  HexapodEdgeExtractor tracker(t.robot, t.camera, t.cMb, t.extraction);
  Measurements m(0, kHexapodEdges);
  Frame f;
  // Found from the prediction at the pose the model's forward kinematics gives for the reported
  // leg lengths (the model is exact here; the LSD association accepts 5 px and 4 deg).
  const Pose coarse = hexapodForwardKinematics(t.robot, robot.q(), t.robot.home).bMp;
  camera.renderAt(t.start, 0.0, f);
  tracker.initialiseAt(coarse);
  tracker.extract(f, m);
  EXPECT_LT(worstEdgeErrorDeg(m, camera.legImages(), t.camera), 0.06);
  // Tracked as the platform moves by 1 mm and 0.2 deg per frame.
  Pose bMp = t.start;
  for (int k = 0; k < 20; ++k) {
    bMp.translation() += Vector3d(-0.001, -0.001, 0.0005);
    bMp.linear() = expSO3(Vector3d(0.0, 0.0, -0.2 * kRadPerDeg)) * bMp.linear();
    camera.renderAt(bMp, 0.01 * k, f);
    tracker.extract(f, m);
  }
  EXPECT_LT(worstEdgeErrorDeg(m, camera.legImages(), t.camera), 0.06);
  EXPECT_EQ(tracker.lostEdges(), 0);
  // A frame of another size is refused, naming the part.
  Frame small;
  small.has_image = true;
  small.image.width = 320;
  small.image.height = 240;
  small.image.channels = 1;
  small.image.pixels.assign(320 * 240, 0);
  EXPECT_THROW(tracker.extract(small, m), InvalidArgument);
}

TEST(HexapodImages, ThePlateIsDrawnBehindTheLegsAndARenderOfAnotherSizeIsRefused) {
  const HexapodTask t = imagesTask();
  const HexapodScene scene = hexapodScene(t.robot, t.camera, t.cMb, t.goal);
  EXPECT_EQ(scene.legs.size(), 6u);
  ASSERT_EQ(scene.plate.size(), 1u);
  EXPECT_EQ(scene.plate[0].vertices.size(), 6u);
  for (const RodSilhouette& leg : scene.legs) EXPECT_LT(leg.depth, scene.plate[0].depth);
  KinematicHexapod robot(t.robot, t.goal, 1000.0);
  HexapodCameraSettings cs;
  cs.camera = t.camera;
  cs.cMb = t.cMb;
  RenderSettings wrong = t.render;
  wrong.width = 640;
  wrong.height = 480;
  EXPECT_THROW(RenderedHexapodCamera(cs, wrong, robot), InvalidArgument);
}

}  // namespace
}  // namespace vservo
