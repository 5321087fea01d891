#include "vservo/simulation/i4r_vision.hpp"

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "vservo/features/cylinder_edge.hpp"
#include "vservo/simulation/i4r_sim.hpp"

namespace vservo {

std::vector<RodSilhouette> rodSilhouettes(const I4rModel& robot, const CameraIntrinsics& camera,
                                          const Pose& cMb, const JointVector4& q, const I4rPose& pose) {
  std::vector<RodSilhouette> out;
  out.reserve(8);
  constexpr double z_near = 1e-3;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 2; ++j) {
      const RodImage img = imageRod(robot, camera, cMb, i, j, q(i), pose);
      if (!img.exists) continue;
      const Rod r = rod(robot, i, j, q(i), pose);
      Vector3d A = cMb * r.A, B = cMb * r.B;
      if (A.z() < z_near && B.z() < z_near) continue;
      if (A.z() < z_near) A = A + (B - A) * ((z_near - A.z()) / (B.z() - A.z()));
      if (B.z() < z_near) B = B + (A - B) * ((z_near - B.z()) / (A.z() - B.z()));
      RodSilhouette s;
      s.line[0] = img.p[0];
      s.line[1] = img.p[1];
      s.a_px = camera.toPixel(A.head<2>() / A.z());
      s.b_px = camera.toPixel(B.head<2>() / B.z());
      s.depth = 0.5 * (A.z() + B.z());
      out.push_back(s);
    }
  return out;
}

I4rImageMeasurer::I4rImageMeasurer(const I4rTask& task, const LegEdgeModel& model)
    : task_(task), model_(model), renderer_([&] {
        RenderSettings r = task.render;
        r.width = task.camera.width;
        r.height = task.camera.height;
        return r;
      }()),
      settings_(task.extraction) {
  normal_error_.fill(std::nan(""));
}

void I4rImageMeasurer::measure(const JointVector4& q, const I4rPose& pose, LegEdgeMeasurement& m,
                               const I4rPose* coarse_pose) {
  image_ = renderer_.renderRods(rodSilhouettes(task_.robot, task_.camera, task_.cMb, q, pose));
  const EdgeImage ei(image_);
  std::vector<cv::Vec4f> segments;
  bool have_segments = false;
  auto segs = [&]() -> const std::vector<cv::Vec4f>& {
    if (!have_segments) segments = detectSegments(image_), have_segments = true;
    return segments;
  };
  const int rods = task_.controller.rods == RodsUsed::Both ? 2 : 1;
  JointVector4 q_model = JointVector4::Zero();
  if (coarse_pose) inverseKinematics(model_.kinematics, *coarse_pose, q_model);
  const Matrix3d K_true = task_.camera.K();
  lost_ = 0;
  m.valid.fill(false);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < rods; ++j) {
      RodImage predicted;
      if (coarse_pose) predicted = imageRod(model_.kinematics, model_.camera, model_.cMb, i, j, q_model(i), *coarse_pose);
      for (int e = 0; e < 2; ++e) {
        const int idx = LegEdgeMeasurement::index(i, j, e);
        TrackedEdge out;
        EdgeStatus st = EdgeStatus::Lost;
        if (coarse_pose) {
          if (predicted.exists && predicted.visible_px > 0.0) {
            TrackedEdge coarse;
            const Vector3d& p = predicted.p[e];
            coarse.line = p / p.head<2>().norm();
            coarse.p0 = predicted.a_px;
            coarse.p1 = predicted.b_px;
            st = initialiseEdge(ei, segs(), coarse, settings_, out);
          }
        } else if (tracking_[idx]) {
          st = trackEdge(ei, edges_[idx], settings_, out);
          if (st != EdgeStatus::Ok) {
            st = initialiseEdge(ei, segs(), edges_[idx], settings_, out);
            ++reinit_;
          }
        } else if (edges_[idx].line.head<2>().norm() > 0.0) {
          st = initialiseEdge(ei, segs(), edges_[idx], settings_, out);
          ++reinit_;
        }
        tracking_[idx] = st == EdgeStatus::Ok;
        if (st == EdgeStatus::Ok) edges_[idx] = out;
      }
      // Both trackers of a rod must not sit on the same image edge.
      const int i0 = LegEdgeMeasurement::index(i, j, 0), i1 = LegEdgeMeasurement::index(i, j, 1);
      if (tracking_[i0] && tracking_[i1]) {
        const Vector2d mid = 0.5 * (edges_[i0].p0 + edges_[i0].p1);
        const double gap = std::abs(edges_[i1].line.head<2>().dot(mid) + edges_[i1].line.z());
        if (gap < 2.0) tracking_[i0] = tracking_[i1] = false;
      }
      for (int e = 0; e < 2; ++e) {
        const int idx = LegEdgeMeasurement::index(i, j, e);
        m.valid[idx] = tracking_[idx];
        if (!tracking_[idx]) {
          ++lost_;
          normal_error_[idx] = std::nan("");
          continue;
        }
        m.pixel_lines[idx] = edges_[idx].line.normalized();
        // Extraction error against the truth (diagnostics only).
        const RodImage truth = imageRod(task_.robot, task_.camera, task_.cMb, i, j, q(i), pose);
        if (truth.exists) {
          const Vector3d a = truth.n[e], b = cameraNormal(K_true, m.pixel_lines[idx]);
          normal_error_[idx] = std::atan2(a.cross(b).norm(), a.dot(b));
        }
      }
    }
}

cv::Mat I4rImageMeasurer::overlay() const {
  cv::Mat out;
  cv::cvtColor(image_, out, cv::COLOR_GRAY2BGR);
  for (int idx = 0; idx < 16; ++idx) {
    if (!tracking_[idx]) continue;
    const TrackedEdge& e = edges_[idx];
    const cv::Scalar colour = idx % 2 == 0 ? cv::Scalar(60, 220, 60) : cv::Scalar(40, 80, 240);
    // Sub-pixel drawing (4 fractional bits), between the ends of the edge itself (the tracked
    // extent minus the search margin).
    const Vector2d d = (e.p1 - e.p0).normalized();
    const Vector2d a = e.p0 + settings_.end_margin_px * d, b = e.p1 - settings_.end_margin_px * d;
    cv::line(out, cv::Point(cvRound(a.x() * 16), cvRound(a.y() * 16)), cv::Point(cvRound(b.x() * 16), cvRound(b.y() * 16)),
             colour, 1, cv::LINE_AA, 4);
  }
  return out;
}

}  // namespace vservo
