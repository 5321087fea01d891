// vservo/control/leg_edge_ibvs.hpp - IBVS of the I4R from its leg edges, without joint sensors
// (Dallej, Andreff, Martinet 2007, eqs 19-39, the garbled ones re-derived: docs/i4r.md).
//
// Inputs: the image edges of the forearm rods (pixel-frame lines, LegEdgeMeasurement) and the
// controller's model (kinematic parameters, camera intrinsics, camera pose cMb). No joint value
// enters this interface: the leg directions u_i, the attachment points B_i1, the arm directions
// x_pi and y_pi are rebuilt from the edges of each image.
// Output: the reduced end-effector twist V = (v_E, w_z) expressed in the camera frame (m/s, rad/s)
// and the joint velocities q_dot = D_inv V (rad/s).
//
// Frames: camera frame c (all vectors below), base frame b (only through cMb), pixel frame p.
// Indexing: legs i = 0..3, rods j = 0..1 of a forearm (rod 0 = [A_i1 B_i1], the paper's rod),
// edges k = 0..1 of a rod. Edge normals follow the orientation/labelling convention of
// features/cylinder_edge.hpp.
//
// Control (eq 34-39): e_ijk = n_ijk x n*_ijk, N_ijk = -[n*_ijk]x L_ijk with L_ijk the edge
// interaction (camera frame: c_L = Q G + R M; pixel frame: p_L = p_J_c c_L), V = -lambda N^+ e,
// q_dot = -lambda D_inv N^+ e. The error is taken either on pixel-frame lines (the paper) or on
// camera-frame normals (normalised image), with one rod per leg (the paper) or both.
#pragma once

#include <array>
#include <string>
#include <string_view>

#include "vservo/control/least_squares.hpp"
#include "vservo/core/error.hpp"
#include "vservo/core/status.hpp"
#include "vservo/geometry/camera.hpp"
#include "vservo/robots/i4r.hpp"

namespace vservo {

enum class EdgeErrorFrame { Pixel, Camera };
enum class RodsUsed { One, Both };

constexpr std::string_view toString(EdgeErrorFrame v) {
  switch (v) {
    case EdgeErrorFrame::Pixel: return "pixel";
    case EdgeErrorFrame::Camera: return "camera";
  }
  return "camera";
}

constexpr std::string_view toString(RodsUsed v) {
  switch (v) {
    case RodsUsed::One: return "one";
    case RodsUsed::Both: return "both";
  }
  return "both";
}

/// What the camera gives: the pixel-frame line of every rod edge (unit 3-vectors, oriented and
/// labelled by the convention), and whether it was measured.
struct LegEdgeMeasurement {
  static constexpr int kEdges = 16;
  /// The line of edge `edge` (0..1) of rod `rod` (0..1) of leg `leg` (0..3): 0..15. Throws
  /// IndexError (core/error.hpp) when an index is outside its range.
  static constexpr int index(int leg, int rod, int edge) {
    if (leg < 0 || leg > 3) throwIndexError("LegEdgeMeasurement::index", "leg", leg, 4);
    if (rod < 0 || rod > 1) throwIndexError("LegEdgeMeasurement::index", "rod", rod, 2);
    if (edge < 0 || edge > 1) throwIndexError("LegEdgeMeasurement::index", "edge", edge, 2);
    return (leg * 2 + rod) * 2 + edge;
  }
  std::array<Vector3d, kEdges> pixel_lines;
  std::array<bool, kEdges> valid{};
};

/// The controller's (possibly miscalibrated) knowledge of the robot and camera.
struct LegEdgeModel {
  I4rModel kinematics;
  CameraIntrinsics camera;
  Pose cMb = Pose::Identity();  ///< base frame expressed in the camera frame
  std::string validate() const;
};

struct LegEdgeSettings {
  double lambda = 1.0;  ///< gain, 1/s
  EdgeErrorFrame error_frame = EdgeErrorFrame::Camera;
  RodsUsed rods = RodsUsed::Both;
  InverseSettings inverse;
  /// A reconstruction least-squares system whose condition number exceeds this is degenerate.
  double max_reconstruction_condition = 1e6;
  /// sin of the angle between a rod's two interpretation planes below which u cannot be rebuilt.
  double min_edge_separation = 1e-6;
  std::string validate() const;
  int edgesUsed() const { return rods == RodsUsed::Both ? 16 : 8; }
};

/// The variables rebuilt from one image (camera frame).
struct LegReconstruction {
  std::array<Vector3d, 4> u;    ///< leg (forearm) directions, A -> B
  std::array<Vector3d, 4> B1;   ///< attachment points B_i1 of rod 0 (m)
  std::array<Vector3d, 4> x_p;  ///< arm directions
  std::array<Vector3d, 4> y_p;  ///< z_pi x x_pi
  std::array<double, 2> condition{};  ///< of the two attachment-point systems (legs 1-2, 3-4)
};

class LegEdgeIbvs {
 public:
  using MatrixN = Eigen::Matrix<double, Eigen::Dynamic, 4>;

  /// Validates the model and settings (throws InvalidArgument) and preallocates.
  LegEdgeIbvs(const LegEdgeModel& model, const LegEdgeSettings& settings);

  /// Desired edges (pixel lines), e.g. from an image taken at the goal. Throws InvalidArgument
  /// if an edge the controller uses is missing or not finite.
  void setDesired(const LegEdgeMeasurement& desired);

  /// Rebuilds u_i, B_i1, x_pi, y_pi from the measured edges alone. Returns
  ///   Ok
  ///   FeatureLost  a used edge is not valid in `m`, or is a zero line
  ///   NotFinite    a NaN or Inf in a used edge or in the rebuilt u_i, B_i1
  ///   Singular     degenerate edges: the planes of a rod coincide, an attachment-point system is
  ///                ill-conditioned, or an arm direction cannot be rebuilt
  StepStatus reconstruct(const LegEdgeMeasurement& m);

  /// One control step: reconstruction, interaction matrices, V = -lambda N^+ e and
  /// q_dot = D_inv V. Returns
  ///   Ok
  ///   FeatureLost   an edge the controller uses is not valid in `m`, or is a zero line
  ///   NotFinite     a NaN or Inf in a used edge, in N or e, or in the result
  ///   Singular      degenerate edges (reconstruct()), a leg at a serial singularity
  ///                 (y_p . u = 0), or N of rank < 4 / condition above inverse.max_condition
  ///   InvalidInput  setDesired() was never called (a programming error)
  /// and zero V and q_dot whenever it is not Ok.
  StepStatus step(const LegEdgeMeasurement& m, Vector4d& V, JointVector4& q_dot);

  const LegEdgeSettings& settings() const { return settings_; }
  const LegReconstruction& reconstruction() const { return rec_; }
  const Eigen::VectorXd& error() const { return e_; }   ///< stacked e_ijk (3 per used edge)
  const MatrixN& interactionMatrix() const { return N_; }  ///< stacked N_ijk
  StepStatus lastStatus() const { return status_; }        ///< of the last step()
  const Eigen::Matrix4d& inverseDifferential() const { return Dinv_; }
  const InverseReport& inverseReport() const { return solver_.report(); }
  /// e^T e of used edge number k (0 .. settings().edgesUsed() - 1), in the order of usedEdge(k).
  /// Throws IndexError (core/error.hpp) for another k.
  double edgeError(int k) const {
    return e_.segment<3>(3 * checkedIndex("LegEdgeIbvs::edgeError", "k", k, n_edges_)).squaredNorm();
  }
  /// Measurement index (LegEdgeMeasurement::index) of used edge number k (0 ..
  /// settings().edgesUsed() - 1). Throws IndexError (core/error.hpp) for another k.
  int usedEdge(int k) const {
    return used_[static_cast<std::size_t>(checkedIndex("LegEdgeIbvs::usedEdge", "k", k, n_edges_))];
  }

  /// The camera-frame model quantities (from cMb and the kinematic parameters), of leg i = 0..3
  /// (IndexError, core/error.hpp, for another i).
  const Vector3d& xbCamera() const { return x_b_; }
  const Vector3d& motorPointCamera(int i) const {
    return P_[static_cast<std::size_t>(checkedIndex("LegEdgeIbvs::motorPointCamera", "i", i, 4))];
  }
  const Vector3d& motorAxisCamera(int i) const {
    return z_p_[static_cast<std::size_t>(checkedIndex("LegEdgeIbvs::motorAxisCamera", "i", i, 4))];
  }

 private:
  StepStatus readNormals(const LegEdgeMeasurement& m, std::array<Vector3d, 16>& c_n,
                         std::array<Vector3d, 16>& p_n) const;
  StepStatus solveAttachment(int leg_a, int leg_b);  // B of leg_b from legs (leg_a, leg_b)

  StepStatus stepImpl(const LegEdgeMeasurement& m, Vector4d& V, JointVector4& q_dot);
  LegEdgeModel model_;
  LegEdgeSettings settings_;
  StepStatus status_ = StepStatus::Ok;
  Matrix3d K_;
  std::array<Vector3d, 4> P_, z_p_;
  Vector3d x_b_;
  std::array<int, 16> used_{};
  int n_edges_;
  std::array<Vector3d, 16> c_star_, p_star_, c_n_, p_n_;
  bool has_desired_ = false;
  LegReconstruction rec_;
  MatrixN N_;
  Eigen::VectorXd e_;
  Eigen::Matrix4d Dinv_;
  LeastSquares<4> solver_;
  Vector4d x_;
};

}  // namespace vservo
