// AprilTag detection through Debian's libapriltag (linked privately to the library).
#include <cmath>

#include <apriltag/apriltag.h>
#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h10.h>
#include <apriltag/tag36h11.h>
#include <apriltag/tagCircle21h7.h>
#include <apriltag/tagCircle49h12.h>
#include <apriltag/tagCustom48h12.h>
#include <apriltag/tagStandard41h12.h>
#include <apriltag/tagStandard52h13.h>

#include "vservo/core/error.hpp"
#include "vservo/vision/pnp.hpp"
#include "vservo/vision/trackers.hpp"

namespace vservo {

namespace {
struct Family {
  const char* name;
  apriltag_family_t* (*create)();
  void (*destroy)(apriltag_family_t*);
};
const Family kFamilies[] = {
    {"16h5", tag16h5_create, tag16h5_destroy},
    {"25h9", tag25h9_create, tag25h9_destroy},
    {"36h10", tag36h10_create, tag36h10_destroy},
    {"36h11", tag36h11_create, tag36h11_destroy},
    {"Circle21h7", tagCircle21h7_create, tagCircle21h7_destroy},
    {"Circle49h12", tagCircle49h12_create, tagCircle49h12_destroy},
    {"Custom48h12", tagCustom48h12_create, tagCustom48h12_destroy},
    {"Standard41h12", tagStandard41h12_create, tagStandard41h12_destroy},
    {"Standard52h13", tagStandard52h13_create, tagStandard52h13_destroy},
};
const Family* findFamily(const std::string& name) {
  for (const Family& f : kFamilies)
    if (name == f.name) return &f;
  return nullptr;
}
}  // namespace

std::string AprilTagSettings::validate() const {
  if (!findFamily(family)) {
    std::string all;
    for (const Family& f : kFamilies) all += std::string(all.empty() ? "" : ", ") + f.name;
    return "family: unknown '" + family + "' (one of " + all + ")";
  }
  if (!(decimate >= 1.0f && decimate <= 8.0f)) return "decimate: in [1, 8]";
  if (!(blur >= 0.0f && blur <= 10.0f)) return "blur: in [0, 10] px";
  if (threads < 1 || threads > 64) return "threads: in [1, 64]";
  if (max_hamming < 0 || max_hamming > 2) return "max_hamming: 0, 1 or 2";
  return {};
}

struct AprilTagDetector::Impl {
  const Family* family = nullptr;
  apriltag_family_t* tf = nullptr;
  apriltag_detector_t* td = nullptr;
};

AprilTagDetector::AprilTagDetector(const AprilTagSettings& s, const CameraIntrinsics& camera)
    : impl_(std::make_unique<Impl>()), camera_(camera), s_(s) {
  if (const std::string why = s.validate(); !why.empty()) throw InvalidArgument("apriltag: " + why);
  if (const std::string why = camera.validate(); !why.empty()) throw InvalidArgument("apriltag: camera." + why);
  impl_->family = findFamily(s.family);
  impl_->tf = impl_->family->create();
  impl_->td = apriltag_detector_create();
  apriltag_detector_add_family_bits(impl_->td, impl_->tf, s.max_hamming);
  impl_->td->quad_decimate = s.decimate;
  impl_->td->quad_sigma = s.blur;
  impl_->td->nthreads = s.threads;
  impl_->td->refine_edges = s.refine_edges ? 1 : 0;
}

AprilTagDetector::~AprilTagDetector() {
  if (impl_->td) apriltag_detector_destroy(impl_->td);
  if (impl_->tf) impl_->family->destroy(impl_->tf);
}

std::vector<AprilTagDetection> AprilTagDetector::detect(const cv::Mat& grey_in, double tag_size_m) {
  std::vector<AprilTagDetection> out;
  checkTrackerImage("AprilTagDetector", grey_in, camera_);
  if (grey_in.empty()) return out;
  cv::Mat grey = grey_in.isContinuous() ? grey_in : grey_in.clone();
  image_u8_t im{grey.cols, grey.rows, static_cast<int32_t>(grey.step[0]), grey.data};
  zarray_t* dets = apriltag_detector_detect(impl_->td, &im);
  const double h = 0.5 * tag_size_m;
  Eigen::Matrix3Xd oP(3, 4);
  oP << -h, h, h, -h, -h, -h, h, h, 0, 0, 0, 0;
  for (int i = 0; i < zarray_size(dets); ++i) {
    apriltag_detection_t* d = nullptr;
    zarray_get(dets, i, &d);
    if (d->hamming > s_.max_hamming) continue;
    AprilTagDetection t;
    t.id = d->id;
    t.hamming = d->hamming;
    t.decision_margin = d->decision_margin;
    t.centre = Vector2d(d->c[0], d->c[1]);
    Eigen::Matrix2Xd uv(2, 4);
    for (int k = 0; k < 4; ++k) {
      t.corners[k] = Vector2d(d->p[k][0], d->p[k][1]);
      uv.col(k) = t.corners[k];
    }
    if (tag_size_m > 0.0) {
      if (const auto pose = solvePnp(camera_, oP, uv)) {
        t.has_pose = true;
        t.cMo = pose->cMo;
        t.pose_rms_px = pose->rms_reprojection_px;
      }
    }
    out.push_back(t);
  }
  apriltag_detections_destroy(dets);
  return out;
}

}  // namespace vservo
