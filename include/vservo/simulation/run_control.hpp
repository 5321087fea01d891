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

/// Lets a caller stop a run from another thread or a signal handler, and receive its frames.
struct RunControl {
  const std::atomic<bool>* interrupt = nullptr;
  FrameSink* frames = nullptr;
  bool interrupted() const { return interrupt && interrupt->load(std::memory_order_relaxed); }
};

/// What a run produces: summary.json's content and trajectory.csv's table.
struct RunResult {
  nlohmann::json summary;
  TrajectoryLog trajectory;
};

}  // namespace vservo
