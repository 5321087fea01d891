#include "vservo/simulation/mujoco_arm.hpp"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <vector>

#include "vservo/core/error.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

namespace {
std::string mjcfNumber(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}
Pose aboutZ(double a) {
  Pose T = Pose::Identity();
  T.rotate(Eigen::AngleAxisd(a, Vector3d::UnitZ()));
  return T;
}
}  // namespace

struct MujocoArm::Mj {
  mjModel* m = nullptr;
  mjData* d = nullptr;
  int camera_site = -1, flange_site = -1;
  ~Mj() {
    if (d) mj_deleteData(d);
    if (m) mj_deleteModel(m);
  }
};

MujocoArm::MujocoArm(SerialArm arm, const Pose& eMc, const JointVector& q0, const ArmSimSettings& sim,
                     const MujocoArmSettings& settings)
    : mj_(std::make_unique<Mj>()),
      arm_(std::move(arm)),
      eMc_(eMc),
      eVc_(twistTransform(eMc)),
      cVe_(twistTransform(eMc.inverse())),
      sim_(sim),
      s_(settings),
      dt_(1.0 / sim.joint_rate_hz),
      A_(6, 6),
      rhs_(6),
      solver_(6, sim.inverse) {
  if (const std::string why = sim.validate(); !why.empty()) throw InvalidArgument("arm simulation settings: " + why);
  if (const std::string why = settings.validate(); !why.empty()) throw InvalidArgument("simulation.mujoco." + why);
  if (arm_.dof() != 6) throw InvalidArgument("MujocoArm: 6 joints are needed");
  if (!eMc.matrix().allFinite()) throw InvalidArgument("MujocoArm: eMc: must be finite");
  if (q0.size() != 6 || !q0.allFinite() || !arm_.withinLimits(q0))
    throw InvalidArgument("MujocoArm: q0: expected 6 finite joint angles inside the limits");
  const double ratio = dt_ / s_.timestep_s;
  substeps_ = static_cast<int>(std::lround(ratio));
  if (substeps_ < 1 || std::abs(ratio - substeps_) > 1e-9 * ratio)
    throw InvalidArgument("simulation.mujoco.timestep_s: must divide the joint period " + mjcfNumber(dt_) + " s");

  mjcf_ = mjcfFromDh(arm_, eMc_, s_.inertia, s_.timestep_s);
  // MuJoCo 2.2's mjVFS holds 2000 file names of 1000 characters: 2 MB, too much for a stack
  // (a worker thread's, or valgrind's 2 MB frame limit), so it lives on the heap.
  const auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* name = "arm.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), name, static_cast<int>(mjcf_.size())) != 0)
    throw InvalidArgument("MujocoArm: cannot hold the model in MuJoCo's virtual file system");
  const int f = mj_findFileVFS(vfs.get(), name);
  std::memcpy(vfs->filedata[f], mjcf_.data(), mjcf_.size());
  char error[1000] = {0};
  mj_->m = mj_loadXML(name, vfs.get(), error, sizeof error);
  mj_deleteVFS(vfs.get());
  if (!mj_->m) throw InvalidArgument(std::string("MujocoArm: MuJoCo refused the generated model: ") + error);
  mj_->d = mj_makeData(mj_->m);
  mj_->camera_site = mj_name2id(mj_->m, mjOBJ_SITE, "camera");
  mj_->flange_site = mj_name2id(mj_->m, mjOBJ_SITE, "flange");
  for (int i = 0; i < 6; ++i) mj_->d->qpos[i] = q0(i);
  mj_forward(mj_->m, mj_->d);
  std::vector<mjtNum> M(36);
  mj_fullM(mj_->m, M.data(), mj_->d->qM);
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c) M0_(r, c) = M[static_cast<std::size_t>(r * 6 + c)];
  for (int i = 0; i < 6; ++i) kv_(i) = kTwoPi * s_.servo_bandwidth_hz * M0_(i, i);
  J_.resize(6, 6);
  J_dot_.resize(6, 6);
  readState();
}

MujocoArm::~MujocoArm() = default;

void MujocoArm::readState() {
  q_.resize(6);
  q_dot_.resize(6);
  for (int i = 0; i < 6; ++i) {
    q_(i) = mj_->d->qpos[i];
    q_dot_(i) = mj_->d->qvel[i];
  }
  const mjtNum* p = mj_->d->site_xpos + 3 * mj_->camera_site;
  const mjtNum* R = mj_->d->site_xmat + 9 * mj_->camera_site;
  bMc_.setIdentity();
  bMc_.translation() << p[0], p[1], p[2];
  Matrix3d Rm;
  Rm << R[0], R[1], R[2], R[3], R[4], R[5], R[6], R[7], R[8];
  bMc_.linear() = Rm;
}

Pose MujocoArm::linkPose(int k) const {
  Pose T = Pose::Identity();
  if (k < 1 || k > 6) return T;
  if (k == 6) {
    const mjtNum* p = mj_->d->site_xpos + 3 * mj_->flange_site;
    const mjtNum* R = mj_->d->site_xmat + 9 * mj_->flange_site;
    T.translation() << p[0], p[1], p[2];
    T.linear() << R[0], R[1], R[2], R[3], R[4], R[5], R[6], R[7], R[8];
    return T;
  }
  // DH frame k is body k+1's frame turned back by q_{k+1} + theta_offset_{k+1}.
  const mjtNum* p = mj_->d->xpos + 3 * (k + 1);
  const mjtNum* R = mj_->d->xmat + 9 * (k + 1);
  T.translation() << p[0], p[1], p[2];
  T.linear() << R[0], R[1], R[2], R[3], R[4], R[5], R[6], R[7], R[8];
  return T * aboutZ(-(q_(k) + arm_.joint(k).theta_offset));
}

void MujocoArm::setWorkspace(const WorkspaceBounds& bounds) {
  if (const std::string why = bounds.validate(); !why.empty()) throw InvalidArgument("MujocoArm: workspace." + why);
  workspace_ = bounds;
  has_workspace_ = true;
}

void MujocoArm::setHandEyeModel(const Pose& eMc_model) {
  if (!eMc_model.matrix().allFinite()) throw InvalidArgument("MujocoArm: hand-eye model: must be finite");
  has_model_ = true;
  eMc_model_ = eMc_model;
  eVc_ = twistTransform(eMc_model);
  cVe_model_ = twistTransform(eMc_model.inverse());
}

void MujocoArm::stepServo(const Vector6d& ref) {
  q_dot_ref_ = ref;
  mjModel* m = mj_->m;
  mjData* d = mj_->d;
  for (int s = 0; s < substeps_; ++s) {
    mj_step1(m, d);
    for (int i = 0; i < 6; ++i) {
      double tau = kv_(i) * (q_dot_ref_(i) - d->qvel[i]);
      if (s_.gravity_compensation) tau += d->qfrc_bias[i];
      tau = std::clamp(tau, -s_.torque_limit_nm(i), s_.torque_limit_nm(i));
      tau_(i) = tau;
      d->qfrc_applied[i] = tau;
    }
    mj_step2(m, d);
  }
  mj_kinematics(m, d);
  time_ += dt_;
  ++steps_;
  readState();
}

StepStatus MujocoArm::refuse(StepStatus st) {
  q_dot_ref_.setZero();
  return st;
}

StepStatus MujocoArm::send(const Command& command) {
  speed_scale_ = 1.0;
  if (!command.allFinite()) return refuse(StepStatus::NotFinite);
  Vector6d ref;
  if (command.kind == CommandKind::JointVelocity) {
    if (command.value.size() != 6) return refuse(StepStatus::InvalidInput);
    ref = command.value.head<6>();
  } else if (command.kind == CommandKind::CameraTwist || command.kind == CommandKind::CameraAcceleration) {
    if (command.value.size() != 6) return refuse(StepStatus::InvalidInput);
    arm_.jacobianFlange(q_, J_);
    A_ = J_;
    Vector6d x;
    if (command.kind == CommandKind::CameraTwist) {
      rhs_ = eVc_ * command.twist();
    } else {
      arm_.jacobianFlangeDerivative(q_, q_dot_, J_dot_);
      rhs_ = eVc_ * command.twist() - J_dot_ * q_dot_;
    }
    const InverseReport& rep = solver_.solve(A_, rhs_, x);
    if (sim_.inverse.method != InverseMethod::DampedLeastSquares &&
        (rep.rank < 6 || !(rep.condition <= sim_.inverse.max_condition)))
      return refuse(StepStatus::Singular);
    if (!x.allFinite()) return refuse(StepStatus::NotFinite);
    // An acceleration integrates the velocity reference (the servo follows it with its lag);
    // starting from the measured velocity would lose what the servo has not yet reached.
    ref = command.kind == CommandKind::CameraTwist ? x : Vector6d(q_dot_ref_ + x * dt_);
  } else {
    return refuse(StepStatus::InvalidInput);
  }
  for (int i = 0; i < 6; ++i) {
    const double mx = arm_.speedLimits()(i);
    if (std::abs(ref(i)) * speed_scale_ > mx) speed_scale_ = mx / std::abs(ref(i));
  }
  if (speed_scale_ < 1.0 && sim_.speed_limit == SpeedLimitAction::Stop) return refuse(StepStatus::JointSpeedLimit);
  ref *= speed_scale_;
  const JointVector q_next = q_ + JointVector(ref) * dt_;
  if (!arm_.withinLimits(q_next)) return refuse(StepStatus::JointLimit);
  stepServo(ref);
  if (!q_.allFinite() || !q_dot_.allFinite()) return refuse(StepStatus::NotFinite);
  if (has_workspace_ && workspaceMargin(workspace_, bMc_.translation()) < 0.0) return refuse(StepStatus::WorkspaceLimit);
  return StepStatus::Ok;
}

StepStatus MujocoArm::state(RobotState& s) {
  s.time_s = time_;
  s.q = q_;
  s.q_dot = q_dot_;
  s.has_camera_pose = true;
  s.has_camera_twist = true;
  if (has_model_) {
    // What the controller's model believes: its hand-eye transform on the measured joints.
    s.bMc = arm_.fk(q_) * eMc_model_;
    ArmJacobian J;
    arm_.jacobianFlange(q_, J);
    s.cV = cVe_model_ * (J * q_dot_);
    return StepStatus::Ok;
  }
  s.bMc = bMc_;
  s.cV = cameraTwist();
  return StepStatus::Ok;
}

Twist MujocoArm::cameraTwist() const {
  ArmJacobian J;
  arm_.jacobianFlange(q_, J);
  return cVe_ * (J * q_dot_);
}

RobotLimits MujocoArm::limits() const { return {arm_.lowerLimits(), arm_.upperLimits(), arm_.speedLimits()}; }

void MujocoArm::stop() { q_dot_ref_.setZero(); }

}  // namespace vservo
