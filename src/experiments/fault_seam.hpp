// Private (tests only): faults met by the scenario runs, to check that each ends with a status
// and a zero command (tests/test_run_faults.cpp, docs/robustness.md). Not reachable from scenario
// files, the command line or the installed headers. The fault applies to the runs started on the
// calling thread while it is set; a run without it pays one branch per frame.
//
// `step` counts the run's control steps: the frame (iteration) for ibvs, i4r and arm_ibvs, the
// stage-4 AIBVS frame for planning; the fault applies from that frame on.
#pragma once

#include <memory>

#include "vservo/control/controller.hpp"
#include "vservo/control/point_depth.hpp"
#include "vservo/vision/feature_extractor.hpp"

namespace vservo::detail {

struct FaultInjection {
  enum class Kind {
    None,
    NanMeasurement,  ///< the first measured feature (point or edge line) becomes NaN
    LostFeature,     ///< the first feature disappears (occlusion, extraction failure)
    NanDepth,        ///< the depth the controller uses for the first point becomes NaN (point kinds)
    NanCommand,      ///< the controller's command becomes NaN before it reaches the robot
  };
  Kind kind = Kind::None;
  long step = 0;
};

/// The fault of the runs on this thread (Kind::None: none).
void setFaultInjection(const FaultInjection& fault);
const FaultInjection& faultInjection();

/// Scoped: sets a fault for the lifetime of the object.
struct ScopedFault {
  explicit ScopedFault(const FaultInjection& f) { setFaultInjection(f); }
  ScopedFault(FaultInjection::Kind kind, long step) { setFaultInjection({kind, step}); }
  ~ScopedFault() { setFaultInjection({}); }
};

/// An extractor that meets the thread's fault from its `step`-th frame on (counted from arm()).
class FaultyExtractor final : public FeatureExtractor {
 public:
  FaultyExtractor(FeatureExtractor& inner, const FaultInjection& fault, bool armed = true)
      : inner_(inner), fault_(fault), armed_(armed) {}
  std::string_view name() const override { return inner_.name(); }
  int pointCount() const override { return inner_.pointCount(); }
  int lineCount() const override { return inner_.lineCount(); }
  void extract(const Frame& frame, Measurements& out) override;
  void reinitialise(const Eigen::Matrix2Xd& uv) override { inner_.reinitialise(uv); }
  /// Starts counting frames (for faults that apply to one stage only).
  void arm() {
    armed_ = true;
    frame_ = -1;
  }

 private:
  FeatureExtractor& inner_;
  FaultInjection fault_;
  bool armed_;
  long frame_ = -1;
};

/// A controller whose command becomes NaN (NanCommand) from the `step`-th frame on.
class FaultyController final : public Controller {
 public:
  FaultyController(Controller& inner, const FaultInjection& fault) : inner_(inner), fault_(fault) {}
  std::string_view name() const override { return inner_.name(); }
  CommandKinds produces() const override { return inner_.produces(); }
  void start(const ControlInput& in) override { inner_.start(in); }
  StepStatus update(const ControlInput& in, Command& command) override;
  double errorNorm() const override { return inner_.errorNorm(); }
  const InverseReport* inverseReport() const override { return inner_.inverseReport(); }
  bool finished() const override { return inner_.finished(); }

 private:
  Controller& inner_;
  FaultInjection fault_;
  long frame_ = -1;
};

/// A depth rule whose first depth becomes NaN (NanDepth) from the `step`-th frame on.
class FaultyDepth final : public PointDepth {
 public:
  FaultyDepth(PointDepth& inner, const FaultInjection& fault) : inner_(inner), fault_(fault) {}
  bool depths(const ControlInput& in, const Measurements& m, Eigen::VectorXd& Z) override;

 private:
  PointDepth& inner_;
  FaultInjection fault_;
  long frame_ = -1;
};

}  // namespace vservo::detail
