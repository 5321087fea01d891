// vservo/vision/threaded_camera.hpp - a camera source that delivers frames on its own thread at a
// fixed rate on the wall clock, for the servo loop's wall-clock mode (loop/servo_loop.hpp).
//
// The thread calls `capture(frame)` every 1 / fps seconds on CLOCK_MONOTONIC (core/clock.hpp),
// stamps the frame with the capture time (monotonicSeconds() at the call), waits `delay_s`
// (transfer latency, for simulated cameras) and publishes it. grab() never blocks for long: it
// takes the newest published frame the loop has not seen (frames published in between are
// dropped and counted) by swapping buffers, so that after the first frames nothing is allocated.
// `capture` runs on the camera thread: it must be thread-safe with respect to what it reads (a
// simulated camera reads the simulated robot's published pose under its own lock). A capture that
// returns false is a failed frame (grab() reports Failed once).
//
// With an extractor, the features are extracted on a second thread, pipelined with the capture
// (frame k is tracked while frame k + 1 is captured), and the frames the loop receives carry them
// (Frame::has_features): give the loop a PassThroughExtractor. A tracker that takes several
// milliseconds then does not hold up a 1 kHz control cycle. The extractor belongs to that thread
// once start() was called.
#pragma once

#include <atomic>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>

#include "vservo/vision/camera_source.hpp"
#include "vservo/vision/feature_extractor.hpp"

namespace vservo {

class ThreadedCamera final : public CameraSource {
 public:
  using Capture = std::function<bool(Frame& frame)>;
  /// Throws InvalidArgument unless fps > 0 and delay_s >= 0.
  ThreadedCamera(Capture capture, double fps, double delay_s = 0.0, std::string name = "threaded_camera",
                 FeatureExtractor* extractor = nullptr);
  ~ThreadedCamera() override;
  ThreadedCamera(const ThreadedCamera&) = delete;
  ThreadedCamera& operator=(const ThreadedCamera&) = delete;

  /// Starts the capture thread (idempotent).
  void start();
  /// Stops and joins it (idempotent; the destructor calls it).
  void stop();

  std::string_view name() const override { return name_; }
  /// Returns New with the newest published frame the loop has not taken, None when nothing new
  /// was published since, Failed once after a capture returned false; never Ended.
  FrameStatus grab(const FrameRequest& request, Frame& frame) override;

  long captured() const { return captured_.load(); }
  /// Frames published but replaced by a newer one before the loop took them.
  long dropped() const { return dropped_.load(); }

 private:
  void run();
  void extractLoop();
  void publish(Frame& frame);
  Capture capture_;
  FeatureExtractor* extractor_;
  double period_s_;
  double delay_s_;
  std::string name_;
  std::thread thread_, extract_thread_;
  std::atomic<bool> running_{false};
  std::mutex mutex_;
  Frame back_, ready_;
  bool has_ready_ = false;
  // Capture -> extraction hand-over (with an extractor).
  std::mutex mid_mutex_;
  std::condition_variable mid_cv_;
  Frame mid_, work_;
  bool has_mid_ = false;
  bool failed_ = false;
  long index_ = 0;
  std::atomic<long> captured_{0}, dropped_{0};
};

}  // namespace vservo
