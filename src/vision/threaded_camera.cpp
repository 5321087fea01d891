#include "vservo/vision/threaded_camera.hpp"

#include <cmath>

#include "vservo/core/clock.hpp"
#include "vservo/core/error.hpp"

namespace vservo {

ThreadedCamera::ThreadedCamera(Capture capture, double fps, double delay_s, std::string name)
    : capture_(std::move(capture)), period_s_(1.0 / fps), delay_s_(delay_s), name_(std::move(name)) {
  if (!(fps > 0.0) || !std::isfinite(fps)) throw InvalidArgument("ThreadedCamera: fps must be a finite number > 0");
  if (!(delay_s >= 0.0) || !std::isfinite(delay_s)) throw InvalidArgument("ThreadedCamera: delay_s must be >= 0");
  if (!capture_) throw InvalidArgument("ThreadedCamera: no capture function");
}

ThreadedCamera::~ThreadedCamera() { stop(); }

void ThreadedCamera::start() {
  if (running_.exchange(true)) return;
  thread_ = std::thread([this] { run(); });
}

void ThreadedCamera::stop() {
  running_.store(false);
  if (thread_.joinable()) thread_.join();
}

void ThreadedCamera::run() {
  const std::int64_t period_ns = std::llround(period_s_ * 1e9), delay_ns = std::llround(delay_s_ * 1e9);
  std::int64_t next = monotonicNanoseconds();
  while (running_.load()) {
    sleepUntilNanoseconds(next);
    next += period_ns;
    const double t = monotonicSeconds();
    const bool ok = capture_(back_);
    back_.capture_time_s = t;
    if (delay_ns > 0) sleepUntilNanoseconds(monotonicNanoseconds() + delay_ns);
    std::lock_guard<std::mutex> lock(mutex_);
    if (!ok) {
      failed_ = true;
      continue;
    }
    back_.index = index_++;
    if (has_ready_) dropped_.fetch_add(1);
    std::swap(back_, ready_);
    has_ready_ = true;
    captured_.fetch_add(1);
  }
}

FrameStatus ThreadedCamera::grab(const FrameRequest&, Frame& frame) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (failed_) {
    failed_ = false;
    return FrameStatus::Failed;
  }
  if (!has_ready_) return FrameStatus::None;
  std::swap(ready_, frame);
  has_ready_ = false;
  return FrameStatus::New;
}

}  // namespace vservo
