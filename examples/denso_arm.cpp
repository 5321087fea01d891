// The DENSO VS-6556G: forward kinematics, Jacobians, inverse kinematics on every branch
// (docs/tutorial.md, step 4).
//
// Frames: b the base (mounting face, z up), e the flange. Joint angles in radians (SI inside;
// jointsFromDegrees converts), lengths in metres. bJ maps q_dot to the flange twist in b, eJe to
// the same twist in the flange frame (linear part first).
#include <cstdio>
#include <numbers>

#include <vservo/robots/denso_vs6556g.hpp>

using namespace vservo;

int main() {
  const SerialArm arm = densoVs6556g();
  const JointVector q = jointsFromDegrees({10, -20, 90, 30, 40, -15});
  const Pose bMe = arm.fk(q);
  std::printf("flange at (%.4f, %.4f, %.4f) m\n", bMe.translation().x(), bMe.translation().y(), bMe.translation().z());

  ArmJacobian eJe;
  arm.jacobianFlange(q, eJe);
  std::printf("eJe: %ld x %ld, smallest singular value %.4f\n", static_cast<long>(eJe.rows()),
              static_cast<long>(eJe.cols()), Eigen::JacobiSVD<Eigen::MatrixXd>(eJe).singularValues()(5));

  // Every closed-form solution of that flange pose; the one we started from is among them.
  const IkSolutions all = arm.ikAll(bMe, q, IkLimits::Enforce);
  double best = 1e9;
  for (int i = 0; i < all.count; ++i) {
    const IkSolution& s = all.solution[static_cast<std::size_t>(i)];
    const double err = (arm.fk(s.q).matrix() - bMe.matrix()).cwiseAbs().maxCoeff();
    std::printf("branch shoulder %+d elbow %+d wrist %+d: q5 = %7.2f deg, FK error %.1e%s\n", s.branch.shoulder,
                s.branch.elbow, s.branch.wrist, s.q(4) * 180.0 / std::numbers::pi, err,
                s.coincident ? " (coincident)" : "");
    if (err > 1e-9) return 1;
    best = std::min(best, (s.q - q).cwiseAbs().maxCoeff());
  }
  JointVector q_back;
  if (arm.ikNearest(bMe, q, q_back) != IkStatus::Ok) return 1;
  std::printf("%d solutions; the nearest to q is q itself to %.1e rad\n", all.count, (q_back - q).cwiseAbs().maxCoeff());
  return best < 1e-9 ? 0 : 1;
}
