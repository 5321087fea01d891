// vservo/simulation/run_control.hpp - what every simulated run takes and returns.
#pragma once

#include <atomic>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "vservo/io/trajectory_log.hpp"

namespace vservo {

/// Where a run's image features come from.
enum class VisionMode {
  Geometric,  ///< exact projection of the simulated geometry (plus the scenario's noise model)
  Images,     ///< rendered images, features extracted by vision/ (docs/vision.md)
};

/// Receives the camera images of a run (vision: images), e.g. to save them as PNG.
class FrameSink {
 public:
  virtual ~FrameSink() = default;
  /// `image`: the rendered grey image the extractor saw; `overlay`: a colour copy with the
  /// extracted features drawn over it. Called outside the control step.
  virtual void frame(long index, double time_s, const cv::Mat& image, const cv::Mat& overlay) = 0;
};

/// Test hook (tests/test_run_faults.cpp, docs/robustness.md): from control step `step` on, the
/// loop meets a fault, to check that the run ends with a status and a zero command. Not reachable
/// from scenario files or the command line; a run without it pays one comparison per step.
/// `step` counts the loop's control steps: the iteration (ibvs), the camera frame (i4r,
/// arm_ibvs) or the stage-4 AIBVS frame (planning).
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

/// Lets a caller stop a run from another thread or a signal handler, and receive its frames.
struct RunControl {
  const std::atomic<bool>* interrupt = nullptr;
  FrameSink* frames = nullptr;
  FaultInjection fault;  ///< tests only
  bool interrupted() const { return interrupt && interrupt->load(std::memory_order_relaxed); }
  /// True when the test hook asks for fault `k` at control step `step`.
  bool injects(FaultInjection::Kind k, long step) const { return fault.kind == k && step >= fault.step; }
};

/// What a run produces: summary.json's content and trajectory.csv's table.
struct RunResult {
  nlohmann::json summary;
  TrajectoryLog trajectory;
};

}  // namespace vservo
