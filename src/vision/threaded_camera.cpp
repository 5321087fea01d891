#include "vservo/vision/threaded_camera.hpp"

#include <cmath>

#include "vservo/core/clock.hpp"
#include "vservo/core/error.hpp"

namespace vservo {

ThreadedCamera::ThreadedCamera(Capture capture, double fps, double delay_s, std::string name,
                               FeatureExtractor* extractor)
    : capture_(std::move(capture)), extractor_(extractor), period_s_(1.0 / fps), delay_s_(delay_s), name_(std::move(name)) {
  if (extractor_) {
    work_.features.resize(extractor_->pointCount(), extractor_->lineCount());
    back_.features = work_.features;
    mid_.features = work_.features;
    ready_.features = work_.features;
  }
  if (!(fps > 0.0) || !std::isfinite(fps)) throw InvalidArgument("ThreadedCamera: fps must be a finite number > 0");
  if (!(delay_s >= 0.0) || !std::isfinite(delay_s)) throw InvalidArgument("ThreadedCamera: delay_s must be >= 0");
  if (!capture_) throw InvalidArgument("ThreadedCamera: no capture function");
}

ThreadedCamera::~ThreadedCamera() { stop(); }

void ThreadedCamera::start() {
  if (running_.exchange(true)) return;
  thread_ = std::thread([this] { run(); });
  if (extractor_) extract_thread_ = std::thread([this] { extractLoop(); });
}

void ThreadedCamera::stop() {
  running_.store(false);
  mid_cv_.notify_all();
  if (thread_.joinable()) thread_.join();
  if (extract_thread_.joinable()) extract_thread_.join();
}

void ThreadedCamera::publish(Frame& frame) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (has_ready_) dropped_.fetch_add(1);
  std::swap(frame, ready_);
  has_ready_ = true;
  captured_.fetch_add(1);
}

void ThreadedCamera::extractLoop() {
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(mid_mutex_);
      mid_cv_.wait(lock, [this] { return has_mid_ || !running_.load(); });
      if (!has_mid_) return;
      std::swap(mid_, work_);
      has_mid_ = false;
    }
    if (work_.features.pointCount() != extractor_->pointCount() || work_.features.lineCount() != extractor_->lineCount())
      work_.features.resize(extractor_->pointCount(), extractor_->lineCount());  // a buffer the loop gave back
    extractor_->extract(work_, work_.features);
    work_.has_features = true;
    publish(work_);
  }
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
    back_.index = index_++;
    if (delay_ns > 0) sleepUntilNanoseconds(monotonicNanoseconds() + delay_ns);
    if (!ok) {
      std::lock_guard<std::mutex> lock(mutex_);
      failed_ = true;
      continue;
    }
    if (!extractor_) {
      publish(back_);
      continue;
    }
    {  // hand over to the extraction thread (a frame it has not started is replaced)
      std::lock_guard<std::mutex> lock(mid_mutex_);
      if (has_mid_) dropped_.fetch_add(1);
      std::swap(back_, mid_);
      has_mid_ = true;
    }
    mid_cv_.notify_one();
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
