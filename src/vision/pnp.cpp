#include "vservo/vision/pnp.hpp"

#include <cmath>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "vservo/core/error.hpp"
#include "vservo/geometry/se3.hpp"

namespace vservo {

std::optional<PnpResult> solvePnp(const CameraIntrinsics& cam, const Eigen::Matrix3Xd& oP,
                                  const Eigen::Matrix2Xd& uv) {
  const Eigen::Index n = oP.cols();
  if (const std::string why = cam.validate(); !why.empty()) throw InvalidArgument("solvePnp: camera." + why);
  if (n < 4) throw InvalidArgument("solvePnp: oP: at least 4 points are needed (got " + std::to_string(n) + ")");
  if (uv.cols() != n)
    throw InvalidArgument("solvePnp: uv: " + std::to_string(uv.cols()) + " pixels for " + std::to_string(n) + " points");
  if (!oP.allFinite() || !uv.allFinite()) throw InvalidArgument("solvePnp: oP and uv must be finite");
  std::vector<cv::Point3d> obj(n);
  std::vector<cv::Point2d> img(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    obj[i] = {oP(0, i), oP(1, i), oP(2, i)};
    img[i] = {uv(0, i), uv(1, i)};
  }
  // Coplanar target? (smallest singular value of the centred points ~ 0)
  const Eigen::Vector3d c = oP.rowwise().mean();
  const Eigen::Matrix3Xd centred = oP.colwise() - c;
  Eigen::JacobiSVD<Eigen::Matrix3Xd> svd(centred);
  const auto s = svd.singularValues();
  const bool planar = s(2) <= 1e-9 * std::max(1.0, s(0));

  cv::Mat K = (cv::Mat_<double>(3, 3) << cam.fx, 0, cam.u0, 0, cam.fy, cam.v0, 0, 0, 1);
  cv::Mat dist;
  if (cam.hasDistortion()) {
    const LensDistortion& d = cam.distortion;
    dist = (cv::Mat_<double>(1, 5) << d.k1, d.k2, d.p1, d.p2, d.k3);
  }
  std::vector<cv::Mat> rvecs, tvecs;
  bool ok = false;
  cv::Mat rvec, tvec;
  try {
    if (planar) {
      cv::solvePnPGeneric(obj, img, K, dist, rvecs, tvecs, false, cv::SOLVEPNP_IPPE);
    } else {
      cv::solvePnPGeneric(obj, img, K, dist, rvecs, tvecs, false, cv::SOLVEPNP_SQPNP);
    }
    // Pick the solution with the lowest reprojection error and every point in front.
    double best = 1e300;
    for (std::size_t k = 0; k < rvecs.size(); ++k) {
      cv::Mat r = rvecs[k].clone(), t = tvecs[k].clone();
      cv::solvePnPRefineLM(obj, img, K, dist, r, t);
      Eigen::Vector3d rv, tv;
      for (int i = 0; i < 3; ++i) rv(i) = r.at<double>(i), tv(i) = t.at<double>(i);
      const Pose cMo = poseFromTranslationRotationVector(tv, rv);
      double err2 = 0.0;
      bool front = true;
      for (Eigen::Index i = 0; i < n; ++i) {
        const Eigen::Vector3d cp = cMo * oP.col(i);
        if (cp.z() <= 0.0) front = false;
        err2 += (cam.imagePixel(cp.head<2>() / cp.z()) - uv.col(i)).squaredNorm();
      }
      if (front && err2 < best) {
        best = err2;
        rvec = r;
        tvec = t;
        ok = true;
      }
    }
  } catch (const cv::Exception&) {
    return std::nullopt;
  }
  if (!ok) return std::nullopt;
  Eigen::Vector3d rv, tv;
  for (int i = 0; i < 3; ++i) rv(i) = rvec.at<double>(i), tv(i) = tvec.at<double>(i);
  PnpResult res;
  res.cMo = poseFromTranslationRotationVector(tv, rv);
  double err2 = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3d cp = res.cMo * oP.col(i);
    err2 += (cam.imagePixel(cp.head<2>() / cp.z()) - uv.col(i)).squaredNorm();
  }
  res.rms_reprojection_px = std::sqrt(err2 / static_cast<double>(n));
  return res;
}

}  // namespace vservo
