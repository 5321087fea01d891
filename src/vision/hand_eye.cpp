#include "vservo/vision/hand_eye.hpp"

#include <cmath>

#include <Eigen/SVD>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "vservo/core/error.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

namespace {
void checkPose(const Pose& p, const char* what, std::size_t i) {
  const Matrix3d R = p.linear();
  if (!p.matrix().allFinite() || (R.transpose() * R - Matrix3d::Identity()).norm() > 1e-6 || R.determinant() < 0.0)
    throw InvalidArgument(std::string("hand-eye: ") + what + "[" + std::to_string(i) + "]: not a finite rigid transformation");
}
}  // namespace

HandEyeResult handEyeResiduals(const std::vector<Pose>& bMe, const std::vector<Pose>& cMo, const Pose& eMc) {
  HandEyeResult r;
  r.eMc = eMc;
  const std::size_t n = bMe.size();
  std::vector<Pose> est(n);
  Matrix3d Rsum = Matrix3d::Zero();
  Vector3d tsum = Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    est[i] = bMe[i] * eMc * cMo[i];
    Rsum += est[i].linear();
    tsum += est[i].translation();
  }
  // Chordal mean of the rotations: the nearest rotation to their sum.
  Eigen::JacobiSVD<Matrix3d> svd(Rsum, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Matrix3d D = Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0 ? -1.0 : 1.0;
  r.bMo = Pose::Identity();
  r.bMo.linear() = svd.matrixU() * D * svd.matrixV().transpose();
  r.bMo.translation() = tsum / static_cast<double>(n);
  double sr = 0.0, st = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double a = logSO3(r.bMo.linear().transpose() * est[i].linear()).norm() * kDegPerRad;
    const double t = (est[i].translation() - r.bMo.translation()).norm();
    r.rotation_deg.push_back(a);
    r.translation_m.push_back(t);
    sr += a * a, st += t * t;
    r.rotation_max_deg = std::max(r.rotation_max_deg, a);
    r.translation_max_m = std::max(r.translation_max_m, t);
  }
  r.rotation_rms_deg = std::sqrt(sr / static_cast<double>(n));
  r.translation_rms_m = std::sqrt(st / static_cast<double>(n));
  return r;
}

HandEyeResult calibrateHandEye(const std::vector<Pose>& bMe, const std::vector<Pose>& cMo, HandEyeMethod method) {
  if (bMe.size() != cMo.size())
    throw InvalidArgument("hand-eye: " + std::to_string(bMe.size()) + " flange poses but " + std::to_string(cMo.size()) +
                          " target poses (one of each per station)");
  if (bMe.size() < 3) throw InvalidArgument("hand-eye: at least 3 stations (pose pairs), " + std::to_string(bMe.size()) + " given");
  for (std::size_t i = 0; i < bMe.size(); ++i) checkPose(bMe[i], "bMe", i), checkPose(cMo[i], "cMo", i);
  // The relative flange rotations must span at least two axes.
  {
    Matrix3d S = Matrix3d::Zero();
    for (std::size_t i = 1; i < bMe.size(); ++i) {
      const Vector3d w = logSO3((bMe[0].linear().transpose() * bMe[i].linear()));
      if (w.norm() > 1e-9) S += w.normalized() * w.normalized().transpose();
    }
    Eigen::JacobiSVD<Matrix3d> svd(S);
    if (!(svd.singularValues()(1) > 1e-3))
      throw InvalidArgument("hand-eye: the flange rotations between stations are all about one axis (or none): eMc is not "
                            "determined; rotate the flange about two different axes");
  }
  std::vector<cv::Mat> R_g2b, t_g2b, R_t2c, t_t2c;
  for (std::size_t i = 0; i < bMe.size(); ++i) {
    cv::Mat R, t, R2, t2;
    cv::eigen2cv(Matrix3d(bMe[i].linear()), R);
    cv::eigen2cv(Vector3d(bMe[i].translation()), t);
    cv::eigen2cv(Matrix3d(cMo[i].linear()), R2);
    cv::eigen2cv(Vector3d(cMo[i].translation()), t2);
    R_g2b.push_back(R), t_g2b.push_back(t), R_t2c.push_back(R2), t_t2c.push_back(t2);
  }
  const cv::HandEyeCalibrationMethod m = method == HandEyeMethod::Tsai       ? cv::CALIB_HAND_EYE_TSAI
                                         : method == HandEyeMethod::Park     ? cv::CALIB_HAND_EYE_PARK
                                         : method == HandEyeMethod::Horaud   ? cv::CALIB_HAND_EYE_HORAUD
                                         : method == HandEyeMethod::Andreff  ? cv::CALIB_HAND_EYE_ANDREFF
                                                                             : cv::CALIB_HAND_EYE_DANIILIDIS;
  cv::Mat R, t;
  try {
    cv::calibrateHandEye(R_g2b, t_g2b, R_t2c, t_t2c, R, t, m);
  } catch (const cv::Exception& e) {
    throw InvalidArgument(std::string("hand-eye: OpenCV's calibrateHandEye failed: ") + e.err);
  }
  Matrix3d Re;
  Vector3d te;
  cv::cv2eigen(R, Re);
  cv::cv2eigen(t, te);
  Pose eMc = Pose::Identity();
  // Re-orthonormalise (some methods return a slightly non-orthogonal matrix).
  Eigen::JacobiSVD<Matrix3d> svd(Re, Eigen::ComputeFullU | Eigen::ComputeFullV);
  eMc.linear() = svd.matrixU() * svd.matrixV().transpose();
  eMc.translation() = te;
  if (!eMc.matrix().allFinite()) throw InvalidArgument("hand-eye: no finite solution (degenerate stations)");
  return handEyeResiduals(bMe, cMo, eMc);
}

}  // namespace vservo
