// vservo/experiments/planning_tests.hpp - the four tests of Keshmiri & Xie's Table II rebuilt as 3D tasks
// for the simulated eye-in-hand DENSO VS-6556G, and written as scenario files
// (scenarios/planning_test{1..4}.yaml and scenarios/arm_ibvs_test{1..4}.yaml).
//
// The paper gives only pixels. The rebuild:
//   1 target   a square whose side makes the mean depth of Test 1's initial image equal to
//              reference_depth_m (the paper's depth estimate, 0.4 m), by a PnP solve of that
//              image (vision/pnp.hpp; depth scales linearly with the side), rounded to 0.1 mm.
//   2 poses    cMo_initial and cMo_desired of every test by PnP of its Table II pixels with that
//              square (the residuals are written into the files: the printed pixels are not
//              exactly images of a square).
//   3 base     the target pose in the base frame bMo = Trans(x, y, z) Rz(yaw) Rx(pi) (the
//              target lies flat, facing up, at height z above the mounting plane) is searched
//              (a grid over x, y, z, yaw, then a shrinking pattern search), maximising the
//              smallest margin - to the joint limits, to the workspace bounds, and of |theta_5|
//              beyond 15 deg from the wrist singularity (where J4 and J6 swing, and J6 can run
//              into its +-360 deg limit) - along a proxy of the decoupled plan: the camera turns
//              in place from its initial to its desired orientation (geodesic), then translates
//              in a straight line to its desired position (for a rotation above 150 deg, also
//              the long way round, and the worse of the two counts: the planner may take either);
//              12 + 12 samples, IK branch followed from the best start among every IK branch and
//              every 2 pi representative of J4 and J6 (workspace: defaultWorkspace). Placements are
//              rounded to 1 mm and 0.1 deg and re-scored.
//   4 t_f      each stage lasts the paper's t_f = 10 s, unless the rotation about the optical
//              axis that the image asks for (theta_z of the six features, Table II's pixels;
//              d theta_z / dt = w_z + small terms) cannot be covered at eq 23's |w_z| <= 0.3 rad/s
//              by a half-sine profile in 10 s (displacement = peak 2 t_f / pi, at most 109 deg):
//              then 1.25 times the shortest duration that can, rounded up to a second (Test 3).
//   5 stage 1  the lateral depth-estimate motion b: 0.10 m for Test 1 and 0.05 m for the others
//              (the paper's text), shrunk in 5 mm steps (sign chosen) until every point stays
//              inside the image after the motion, with the margin it had before (at most 8 px).
// Everything is deterministic: the same build writes byte-identical files.
//
// Frames and units as experiments/arm.hpp; scenario files use the units of docs/scenarios.md.
#pragma once

#include <array>
#include <string>
#include <utility>
#include <vector>

#include "vservo/experiments/arm.hpp"

namespace vservo {

/// One row of Table II: initial and desired pixels of points 1-4.
struct TableIITest {
  int number = 1;
  Points4 initial_px = Points4::Zero();
  Points4 desired_px = Points4::Zero();
};

/// The paper's Table II.
std::array<TableIITest, 4> tableII();

struct RebuildOptions {
  double u0_px = 120.0;  ///< principal point (Table I prints (120, 187))
  double v0_px = 187.0;
  double reference_depth_m = 0.4;  ///< Test 1's initial mean depth (the paper's estimate)
  Pose eMc = [] {
    Pose M = Pose::Identity();
    M.translation() << 0.0, 0.0, 0.06;  // camera 6 cm in front of the flange, on the tool axis
    return M;
  }();
  std::string name_suffix;  ///< appended to the file names (e.g. "_pp160")
};

struct RebuiltTest {
  int number = 1;
  double side_m = 0.0;
  Pose cMo_initial = Pose::Identity(), cMo_desired = Pose::Identity();
  double initial_rms_px = 0.0, desired_rms_px = 0.0;
  Pose bMo = Pose::Identity();
  Vector4d placement = Vector4d::Zero();  ///< x, y, z (m), yaw (deg) as written
  JointVector q_initial, q_desired;       ///< on the followed branch
  double min_margin_deg = 0.0;            ///< the search score (proxy path), degrees
  double baseline_m = 0.0;                ///< stage-1 lateral motion
  double t_f_s = 10.0;                    ///< duration of each planned stage
  double theta_z_change_deg = 0.0;        ///< |theta_z* - theta_z| of Table II's pixels
  std::string planning_file, planning_yaml;
  std::string ibvs_file, ibvs_yaml;
  /// The same two tasks with `vision: images` (rendered target, extracted corners,
  /// docs/vision.md): planning_testN_images.yaml, arm_ibvs_testN_images.yaml.
  std::string planning_images_file, planning_images_yaml;
  std::string ibvs_images_file, ibvs_images_yaml;
  /// The same two tasks on the MuJoCo plant (`simulation.plant: mujoco`, docs/mujoco.md):
  /// planning_testN_mujoco.yaml, arm_ibvs_testN_mujoco.yaml.
  std::string planning_mujoco_file, planning_mujoco_yaml;
  std::string ibvs_mujoco_file, ibvs_mujoco_yaml;
  /// Test 2 only (empty otherwise): the images twin through a strongly distorting lens
  /// (camera.distortion.k1 = -0.25, docs/real-images.md): planning_test2_images_distorted.yaml.
  std::string planning_distorted_file, planning_distorted_yaml;
  /// Every (file name, content) pair of this test.
  std::vector<std::pair<std::string, std::string>> files() const {
    std::vector<std::pair<std::string, std::string>> f = {{planning_file, planning_yaml},
                                                          {ibvs_file, ibvs_yaml},
                                                          {planning_images_file, planning_images_yaml},
                                                          {ibvs_images_file, ibvs_images_yaml},
                                                          {planning_mujoco_file, planning_mujoco_yaml},
                                                          {ibvs_mujoco_file, ibvs_mujoco_yaml}};
    if (!planning_distorted_file.empty()) f.emplace_back(planning_distorted_file, planning_distorted_yaml);
    return f;
  }
};

/// Rebuilds the four tests (about a second each). Throws InvalidArgument if a test admits no
/// placement at all (never for the shipped options).
std::vector<RebuiltTest> rebuildPlanningTests(const RebuildOptions& options = {});

}  // namespace vservo
