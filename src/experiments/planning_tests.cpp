#include "vservo/experiments/planning_tests.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "vservo/core/error.hpp"
#include "vservo/vision/pnp.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

namespace {
constexpr double kUnreachable = -10.0;  // score of a placement whose poses cannot be reached
constexpr int kRotSamples = 12, kTransSamples = 12;
constexpr double kWristClearance = 15.0 * kRadPerDeg;

CameraIntrinsics tableICamera(const RebuildOptions& o) {
  return CameraIntrinsics::fromMetric(0.004, 110000.0, 110000.0, o.u0_px, o.v0_px, 320, 240);
}

Pose placementPose(const Vector4d& p) {
  Pose M = Pose::Identity();
  M.translation() = p.head<3>();
  M.linear() = rotationFromRpy(kPi, 0.0, p(3) * kRadPerDeg);
  return M;
}

struct Scored {
  double score = -1e300;
  JointVector q_initial, q_desired;
  int tight_joint = 0;
};

/// The placement objective: the smallest margin along the proxy path of the decoupled plan.
class PlacementScorer {
 public:
  PlacementScorer(const SerialArm& arm, const Pose& eMc, const Pose& oMc_i, const Pose& oMc_d)
      : arm_(arm), cMe_(eMc.inverse()), ws_(defaultWorkspace(arm, eMc)), oMc_i_(oMc_i), oMc_d_(oMc_d) {
    rvec_ = logSO3(oMc_i.linear().transpose() * oMc_d.linear());
  }

  Scored score(const Vector4d& p) const {
    Scored best;
    best.score = kUnreachable;
    const Pose bMo = placementPose(p);
    const Pose bMc_i = bMo * oMc_i_, bMc_d = bMo * oMc_d_;
    const IkSolutions all = arm_.ikAll(bMc_i * cMe_, JointVector::Zero(6), IkLimits::Enforce);
    for (int s = 0; s < all.count; ++s) {
      // Every 2 pi representative of the wide joints J4 and J6 is a different start.
      const JointVector qs = all.solution[static_cast<std::size_t>(s)].q;
      for (double k4 : {0.0, -2.0 * kPi, 2.0 * kPi})
        for (double k6 : {0.0, -2.0 * kPi, 2.0 * kPi}) {
          JointVector q0 = qs;
          q0(3) += k4;
          q0(5) += k6;
          if (!arm_.withinLimits(q0)) continue;
          JointVector q_end;
          const double m = pathMargin(q0, bMc_i, bMc_d, q_end);
          if (m > best.score) {
            best.score = m;
            best.q_initial = q0;
            best.q_desired = q_end;
            arm_.limitMargins(q0).cwiseMin(arm_.limitMargins(q_end)).minCoeff(&best.tight_joint);
          }
        }
    }
    return best;
  }

 private:
  /// Smallest margin along the proxy path from q0 (the rotation the short way, and also the long
  /// way when the rotation is above 150 deg: the planner may take either).
  double pathMargin(const JointVector& q0, const Pose& bMc_i, const Pose& bMc_d, JointVector& q_end) const {
    double worst = margin(q0, bMc_i.translation());
    const double angle = rvec_.norm();
    const int directions = angle > 150.0 * kRadPerDeg ? 2 : 1;
    for (int dir = 0; dir < directions && worst > kUnreachable; ++dir) {
      const Vector3d rv = dir == 0 ? rvec_ : Vector3d(rvec_ * (1.0 - 2.0 * kPi / angle));
      JointVector q = q0;
      auto visit = [&](const Pose& bMc) {
        JointVector qn;
        if (arm_.ikNearest(bMc * cMe_, q, qn, IkLimits::Ignore) != IkStatus::Ok) {
          worst = kUnreachable;
          return false;
        }
        q = qn;
        worst = std::min(worst, margin(q, bMc.translation()));
        return true;
      };
      bool ok = true;
      for (int k = 1; k <= kRotSamples && ok; ++k) {
        Pose M = bMc_i;
        M.linear() = bMc_i.linear() * expSO3(rv * (static_cast<double>(k) / kRotSamples));
        ok = visit(M);
      }
      for (int k = 1; k <= kTransSamples && ok; ++k) {
        Pose M = bMc_d;
        const double a = static_cast<double>(k) / kTransSamples;
        M.translation() = (1.0 - a) * bMc_i.translation() + a * bMc_d.translation();
        ok = visit(M);
      }
      if (dir == 0) q_end = q;
    }
    return worst;
  }


  // Joint-limit margins, the workspace margin, and the distance of the wrist from its
  // singularity (theta_5 = 0, where J4 and J6 swing) beyond kWristClearance.
  double margin(const JointVector& q, const Vector3d& p) const {
    const double wrist = std::abs(std::remainder(q(4) + arm_.joint(4).theta_offset, kPi)) - kWristClearance;
    return std::min({arm_.limitMargins(q).minCoeff(), workspaceMargin(ws_, p), wrist});
  }
  const SerialArm& arm_;
  Pose cMe_;
  WorkspaceBounds ws_;
  Pose oMc_i_, oMc_d_;
  Vector3d rvec_;
};

Vector4d clampPlacement(Vector4d p) {
  p(0) = std::clamp(p(0), 0.2, 0.7);
  p(1) = std::clamp(p(1), -0.4, 0.4);
  p(2) = std::clamp(p(2), 0.0, 0.35);
  p(3) = std::remainder(p(3), 360.0);
  return p;
}

Vector4d roundPlacement(const Vector4d& p) {
  Vector4d r;
  for (int i = 0; i < 3; ++i) r(i) = std::round(p(i) * 1000.0) / 1000.0;
  r(3) = std::round(p(3) * 10.0) / 10.0;
  if (r(3) <= -180.0) r(3) += 360.0;
  return r;
}

/// Grid over (x, y, z, yaw), then a pattern search from the three best grid points.
Vector4d searchPlacement(const PlacementScorer& scorer) {
  struct Cand {
    double s;
    Vector4d p;
  };
  std::vector<Cand> grid;
  for (double x = 0.2; x <= 0.7 + 1e-9; x += 0.1)
    for (double y = -0.4; y <= 0.4 + 1e-9; y += 0.1)
      for (double z = 0.0; z <= 0.3 + 1e-9; z += 0.1)
        for (double yaw = -180.0; yaw < 180.0 - 1e-9; yaw += 30.0) {
          const Vector4d p(x, y, z, yaw);
          grid.push_back({scorer.score(p).score, p});
        }
  std::stable_sort(grid.begin(), grid.end(), [](const Cand& a, const Cand& b) { return a.s > b.s; });
  Cand best = grid.front();
  for (std::size_t g = 0; g < std::min<std::size_t>(3, grid.size()); ++g) {
    Cand c = grid[g];
    Vector4d step(0.05, 0.05, 0.05, 15.0);
    while (step(0) > 5e-4) {
      bool improved = false;
      for (int d = 0; d < 4; ++d)
        for (double sgn : {1.0, -1.0}) {
          Vector4d p = c.p;
          p(d) += sgn * step(d);
          p = clampPlacement(p);
          const double s = scorer.score(p).score;
          if (s > c.s + 1e-12) {
            c = {s, p};
            improved = true;
          }
        }
      if (!improved) step *= 0.5;
    }
    if (c.s > best.s) best = c;
  }
  return roundPlacement(best.p);
}

/// Stage-1 baseline: b0, then smaller in 5 mm steps, either sign, keeping every point inside
/// the image after the motion with the margin it has before it (at most 8 px).
double chooseBaseline(const CameraIntrinsics& cam, const Pose& cMo, const Points3x4& oP, double b0) {
  double margin_px = 8.0;
  for (int i = 0; i < 4; ++i) {
    const Vector3d cP = cMo * Vector3d(oP.col(i));
    const Vector2d uv = cam.toPixel(cP.head<2>() / cP.z());
    margin_px = std::min({margin_px, uv.x(), uv.y(), cam.width - uv.x(), cam.height - uv.y()});
  }
  margin_px = std::max(margin_px, 0.0);
  for (double mag = b0; mag > 1e-3; mag -= 0.005) {
    for (double sgn : {1.0, -1.0}) {
      const double b = sgn * mag;
      bool ok = true;
      for (int i = 0; i < 4 && ok; ++i) {
        const Vector3d cP = cMo * Vector3d(oP.col(i));
        const Vector3d aP = cP - Vector3d(b, 0.0, 0.0);
        const Vector2d uv = cam.toPixel(aP.head<2>() / aP.z());
        ok = cam.contains(uv, margin_px);
      }
      if (ok) return std::round(b * 1000.0) / 1000.0;
    }
  }
  return 0.0;
}

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  std::string s(buf);
  if (s == "-0" || s == "-0.0" || s == "-0.00" || s == "-0.000" || s == "-0.0000") s.erase(0, 1);
  return s;
}

std::string pixelsYaml(const Points4& uv) {
  std::string s = "[";
  for (int i = 0; i < 4; ++i) {
    if (i) s += ", ";
    s += '[';  // (appended piecewise: GCC 12 warns falsely on "literal" + std::string)
    s += fmt("%.0f", uv(0, i));
    s += ", ";
    s += fmt("%.0f", uv(1, i));
    s += ']';
  }
  return s + "]";
}

std::string jointsYaml(const JointVector& q) {
  std::string s = "[";
  for (int i = 0; i < q.size(); ++i) {
    if (i) s += ", ";
    s += fmt("%.1f", q(i) / kRadPerDeg);
  }
  return s + "]";
}

std::string poseComment(const Pose& M) {
  const Vector3d t = M.translation(), r = logSO3(M.linear()) / kRadPerDeg;
  return "t = (" + fmt("%.4f", t.x()) + ", " + fmt("%.4f", t.y()) + ", " + fmt("%.4f", t.z()) +
         ") m, theta u = (" + fmt("%.1f", r.x()) + ", " + fmt("%.1f", r.y()) + ", " + fmt("%.1f", r.z()) + ") deg";
}
}  // namespace

std::array<TableIITest, 4> tableII() {
  std::array<TableIITest, 4> t;
  const double data[4][2][8] = {
      {{248, 163, 283, 185, 262, 219, 227, 195}, {138, 99, 179, 99, 179, 136, 138, 137}},
      {{32, 106, 75, 12, 242, 83, 155, 181}, {139, 100, 179, 98, 180, 135, 139, 136}},
      {{137, 99, 178, 99, 179, 136, 138, 137}, {190, 154, 129, 154, 128, 98, 190, 98}},
      {{107, 210, 16, 206, 26, 133, 114, 137}, {291, 212, 203, 229, 187, 154, 276, 136}}};
  for (int k = 0; k < 4; ++k) {
    t[static_cast<std::size_t>(k)].number = k + 1;
    for (int i = 0; i < 4; ++i) {
      t[static_cast<std::size_t>(k)].initial_px.col(i) << data[k][0][2 * i], data[k][0][2 * i + 1];
      t[static_cast<std::size_t>(k)].desired_px.col(i) << data[k][1][2 * i], data[k][1][2 * i + 1];
    }
  }
  return t;
}

std::vector<RebuiltTest> rebuildPlanningTests(const RebuildOptions& o) {
  const CameraIntrinsics cam = tableICamera(o);
  const SerialArm arm = densoVs6556g();
  const auto tests = tableII();

  // 1. The square's side from Test 1's initial depth.
  PlanarSquareTarget unit;
  unit.side_m = 0.04;
  const auto p1 = solvePnp(cam, unit.pointsInObject(), Eigen::Matrix2Xd(tests[0].initial_px));
  if (!p1) throw InvalidArgument("rebuildPlanningTests: no PnP pose for Test 1's initial image");
  double meanZ = 0.0;
  for (int i = 0; i < 4; ++i) meanZ += (p1->cMo * Vector3d(unit.pointsInObject().col(i))).z() / 4.0;
  const double side = std::round(unit.side_m * o.reference_depth_m / meanZ * 1e4) / 1e4;
  PlanarSquareTarget target;
  target.side_m = side;
  const Points3x4 oP = target.pointsInObject();
  const WorkspaceBounds ws = defaultWorkspace(arm, o.eMc);

  std::vector<RebuiltTest> out;
  for (const TableIITest& t : tests) {
    RebuiltTest r;
    r.number = t.number;
    r.side_m = side;
    const auto pi = solvePnp(cam, oP, Eigen::Matrix2Xd(t.initial_px));
    const auto pd = solvePnp(cam, oP, Eigen::Matrix2Xd(t.desired_px));
    if (!pi || !pd)
      throw InvalidArgument("rebuildPlanningTests: Test " + std::to_string(t.number) + ": PnP failed");
    r.cMo_initial = pi->cMo;
    r.cMo_desired = pd->cMo;
    r.initial_rms_px = pi->rms_reprojection_px;
    r.desired_rms_px = pd->rms_reprojection_px;

    // 3. Base placement.
    const PlacementScorer scorer(arm, o.eMc, r.cMo_initial.inverse(), r.cMo_desired.inverse());
    r.placement = searchPlacement(scorer);
    const Scored sc = scorer.score(r.placement);
    if (!(sc.score > 0.0))
      throw InvalidArgument("rebuildPlanningTests: Test " + std::to_string(t.number) +
                            ": no base placement keeps the proxy path inside the joint limits");
    r.bMo = placementPose(r.placement);
    r.q_initial = sc.q_initial;
    r.q_desired = sc.q_desired;
    r.min_margin_deg = sc.score / kRadPerDeg;

    // 4. Stage-1 baseline.
    r.baseline_m = chooseBaseline(cam, r.cMo_initial, oP, t.number == 1 ? 0.10 : 0.05);
    if (r.baseline_m == 0.0)
      throw InvalidArgument("rebuildPlanningTests: Test " + std::to_string(t.number) +
                            ": no lateral motion keeps the points in the image");

    // 5. The stage duration: the paper's 10 s, unless the rotation about the optical axis the
    //    image asks for (the theta_z feature error of Table II's pixels; d theta_z / dt = w_z
    //    plus small terms) cannot be covered at eq 23's |w_z| <= 0.3 rad/s by a half-sine profile
    //    (displacement = peak 2 t_f / pi): then 1.25 times the shortest such duration, rounded up.
    {
      Points4 si, sd;
      for (int i = 0; i < 4; ++i) {
        si.col(i) = cam.toNormalized(t.initial_px.col(i));
        sd.col(i) = cam.toNormalized(t.desired_px.col(i));
      }
      const double dtz = std::abs(sixFeatureError(sixFeatures(sd), sixFeatures(si))(kThetaZ));
      r.theta_z_change_deg = dtz / kRadPerDeg;
      r.t_f_s = std::max(10.0, std::ceil(1.25 * dtz * kPi / (2.0 * 0.3)));
    }

    // 6. The files.
    const std::string num = std::to_string(t.number);
    const std::string stem_p = "planning_test" + num + o.name_suffix;
    const std::string stem_i = "arm_ibvs_test" + num + o.name_suffix;
    r.planning_file = stem_p + ".yaml";
    r.ibvs_file = stem_i + ".yaml";
    const double rms_limit_i = std::ceil(r.initial_rms_px + 0.5), rms_limit_d = std::ceil(r.desired_rms_px + 0.5);
    std::string common;
    common += "camera:  # Table I: f = 0.004 m x 110000 px/m = 440 px\n";
    common += "  focal_length_m: 0.004\n  pixels_per_m: [110000, 110000]\n";
    common += "  u0_px: " + fmt("%.1f", o.u0_px) + "\n  v0_px: " + fmt("%.1f", o.v0_px) + "\n";
    common += "  width_px: 320\n  height_px: 240\n";
    common += "arm:\n  model: denso_vs6556g\n";
    common += "hand_eye:  # eMc: camera on the tool axis, in front of the flange (a choice; the paper gives none)\n";
    common += "  translation_m: [" + fmt("%.3f", o.eMc.translation().x()) + ", " + fmt("%.3f", o.eMc.translation().y()) +
              ", " + fmt("%.3f", o.eMc.translation().z()) + "]\n";
    common += "target:\n  side_m: " + fmt("%.4f", side) + "\n";
    common += "  pose_in_base:  # bMo = Trans(x, y, z) Rz(yaw) Rx(180 deg), found by the placement search\n";
    common += "    translation_m: [" + fmt("%.3f", r.placement(0)) + ", " + fmt("%.3f", r.placement(1)) + ", " +
              fmt("%.3f", r.placement(2)) + "]\n";
    common += "    rpy_deg: [180, 0, " + fmt("%.1f", r.placement(3)) + "]\n";
    common += "initial:  # Table II; solved by PnP, then the IK branch nearest to ik_reference_deg\n";
    common += "  pixels: " + pixelsYaml(t.initial_px) + "\n";
    common += "  max_pnp_rms_px: " + fmt("%.0f", rms_limit_i) + "\n";
    common += "  ik_reference_deg: " + jointsYaml(r.q_initial) + "\n";
    common += "desired:  # Table II; solved by PnP\n";
    common += "  pixels: " + pixelsYaml(t.desired_px) + "\n";
    common += "  max_pnp_rms_px: " + fmt("%.0f", rms_limit_d) + "\n";
    common += "workspace:  # eq 18 around the base origin; radius from the arm's reach\n";
    common += "  centre_m: [0, 0, 0]\n  radius_max_m: " + fmt("%.3f", std::floor(ws.radius_max * 1000.0) / 1000.0) + "\n";
    common += "  elevation_deg: [0, 90]\n  azimuth_deg: [-180, 180]\n";
    common += "simulation:\n  joint_rate_hz: 1000\n  camera_fps: 30\n";

    std::string head;
    head += "# Generated by `vservo rebuild-planning-tests` (src/experiments/planning_tests.cpp); do not edit by hand.\n";
    head += "# Keshmiri & Xie, Table II, Test " + num + ", rebuilt as a 3D task (docs/planning.md).\n";
    head += "# Square target of side " + fmt("%.4f", side) + " m (Test 1's initial mean depth " +
            fmt("%.2f", o.reference_depth_m) + " m).\n";
    head += "# PnP residuals of the printed pixels: initial " + fmt("%.2f", r.initial_rms_px) + " px RMS, desired " +
            fmt("%.2f", r.desired_rms_px) + " px RMS.\n";
    head += "# Initial camera in the target frame: " + poseComment(r.cMo_initial.inverse()) + "\n";
    head += "# Desired camera in the target frame: " + poseComment(r.cMo_desired.inverse()) + "\n";
    head += "# Placement score (smallest joint / workspace margin along the proxy path): " +
            fmt("%.1f", r.min_margin_deg) + " deg; desired joints about " + jointsYaml(r.q_desired) + " deg.\n";

    r.planning_yaml = head + "kind: planning\nname: " + stem_p + "\n";
    r.planning_yaml += "description: \"Table II Test " + num +
                       ": depth estimate, decoupled IPOPT plan (rotation, translation), execution, AIBVS\"\n";
    r.planning_yaml += common;
    r.planning_yaml += "depth_estimate:  # stage 1: lateral motion along x_c\n";
    r.planning_yaml += "  baseline_m: " + fmt("%.3f", r.baseline_m) + "\n  duration_s: 1.0\n";
    r.planning_yaml += "planner:  # stage 2 (eqs 13, 21-25)\n";
    r.planning_yaml += "  mode: decoupled\n  model: exact\n";
    r.planning_yaml += "  profile:\n    shape: half_sine\n    t_f_s: " + fmt("%.0f", r.t_f_s) +
                       (r.t_f_s > 10.0 ? "  # 10 s cannot turn theta_z by " + fmt("%.0f", r.theta_z_change_deg) + " deg at 0.3 rad/s\n" : "\n");
    r.planning_yaml += "  max_twist: [0.1, 0.1, 0.1, 0.1, 0.1, 0.3]  # eq 23, m/s and rad/s\n";
    r.planning_yaml += "  samples_per_stage: 40\n";
    r.planning_yaml += "  joint_margin_deg: 2  # room for the open-loop execution's drift\n";
    r.planning_yaml += "  constraints:\n    joint_limits: true\n    workspace: true\n";
    r.planning_yaml += "aibvs:  # stage 4\n  kp: 1.0\n  depth: estimated\n  max_time_s: 30\n";
    r.planning_yaml += "stop:\n  pixel_error_px: 1.0\n  max_time_s: 120\n";

    r.ibvs_yaml = head + "kind: arm_ibvs\nname: " + stem_i + "\n";
    r.ibvs_yaml += "description: \"Table II Test " + num + ": classic point IBVS on the arm (the baseline)\"\n";
    r.ibvs_yaml += common;
    r.ibvs_yaml += "controller:\n  type: ibvs\n  lambda: 0.5\n  interaction: current\n  depth: true\n";
    r.ibvs_yaml += "  saturation:  # the planner's bounds (eq 23), the whole twist scaled\n";
    r.ibvs_yaml += "    linear_m_s: 0.1\n    angular_rad_s: 0.3\n";
    r.ibvs_yaml += "stop:\n  pixel_error_px: 1.0\n  max_time_s: 60\n";

    // Image-mode twins: the same task seen through rendered images (1 grey level of noise).
    auto imagesVariant = [&](const std::string& yaml, const std::string& stem, std::string& file) {
      const std::string stem_img = stem + "_images";
      file = stem_img + ".yaml";
      std::string text = yaml;
      const std::string from = "name: " + stem + "\n";
      const std::size_t at = text.find(from);
      text.replace(at, from.size(),
                   "name: " + stem_img + "\n" +
                       "vision: images  # rendered 320x240 images, corners extracted (docs/vision.md)\n"
                       "seed: 1\n"
                       "rendering:\n  blur_sigma_px: 0.8\n  noise_std_grey: 1.0\n");
      return text;
    };
    r.planning_images_yaml = imagesVariant(r.planning_yaml, stem_p, r.planning_images_file);
    r.ibvs_images_yaml = imagesVariant(r.ibvs_yaml, stem_i, r.ibvs_images_file);
    // Physics twins: the same task on the MuJoCo plant (masses, gravity, velocity servos;
    // docs/mujoco.md).
    auto mujocoVariant = [&](const std::string& yaml, const std::string& stem, std::string& file) {
      const std::string stem_mj = stem + "_mujoco";
      file = stem_mj + ".yaml";
      std::string text = yaml;
      const std::string from = "name: " + stem + "\n";
      text.replace(text.find(from), from.size(), "name: " + stem_mj + "\n");
      const std::string sim = "simulation:\n";
      text.replace(text.find(sim), sim.size(),
                   "simulation:\n  plant: mujoco  # the DENSO's dynamics, velocity servos, gravity (docs/mujoco.md)\n");
      return text;
    };
    // Test 2 through a strongly distorting lens (barrel, k1 = -0.25; the controller knows it: a
    // calibrated camera). The printed pixels are then image (distorted) pixels, so the poses
    // solved by PnP differ slightly from the pinhole task's (docs/real-images.md).
    if (r.number == 2) {
      const std::string stem_d = stem_p + "_images_distorted";
      r.planning_distorted_file = stem_d + ".yaml";
      std::string text = r.planning_images_yaml;
      const std::string from = "name: " + stem_p + "_images\n";
      text.replace(text.find(from), from.size(), "name: " + stem_d + "\n");
      const std::string cam_end = "  height_px: 240\n";
      text.replace(text.find(cam_end), cam_end.size(),
                   cam_end + "  distortion:  # OpenCV's model, strong barrel: a point seen at the far image corner is 40 px farther out in the pinhole image\n"
                             "    k1: -0.25\n");
      r.planning_distorted_yaml = text;
    }
    r.planning_mujoco_yaml = mujocoVariant(r.planning_yaml, stem_p, r.planning_mujoco_file);
    r.ibvs_mujoco_yaml = mujocoVariant(r.ibvs_yaml, stem_i, r.ibvs_mujoco_file);
    out.push_back(std::move(r));
  }
  return out;
}

}  // namespace vservo
