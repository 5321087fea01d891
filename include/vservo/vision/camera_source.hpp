// vservo/vision/camera_source.hpp - where the servo loop's frames come from.
//
// A Frame is one capture: its index, its capture time and either an image (core/image.hpp, pixel
// frame of geometry/camera.hpp) or, for sources that observe features directly (the geometric
// projection of a simulated scene, a motion-capture system), the measured features themselves.
//
// CameraSource::grab() is polled by the loop once per cycle and never blocks: it returns New with
// a frame the loop has not seen yet, or why there is none (the list is at grab() below).
//
// Time. `request.time_s` is the loop's clock (simulated seconds, or monotonicSeconds() of
// core/clock.hpp on the wall clock) and `request.cycle` the loop's cycle counter. A simulated source
// decides from them whether a frame is due (a camera at 30 fps beside a 1 kHz robot); a live
// source stamps each frame with its capture time on the same clock, so that the loop can compute
// the image's age.
#pragma once

#include <limits>
#include <string_view>

#include "vservo/core/image.hpp"
#include "vservo/core/measurement.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

struct Frame {
  /// The source's number for this frame, increasing (-1: none yet). Not a count of delivered
  /// frames: failed frames and ImageSourceSettings::step advance it too, so it need not start at
  /// 0 nor be contiguous among delivered frames (ImageFileSource: the position in its file list,
  /// counted from `first`, missing files included; a video: the frame's number in the file; the
  /// simulated cameras: their frame counter, from the loop's cycle for the rod cameras). Test
  /// "first frame" with a flag, not with index == 0.
  long index = -1;
  double capture_time_s = kNaN;  ///< on the loop's clock
  bool has_image = false;
  Image image;             ///< when has_image
  bool has_features = false;
  Measurements features;   ///< when has_features (sources that observe features directly)
};

enum class FrameStatus { New, None, Failed, Ended };

constexpr std::string_view toString(FrameStatus s) {
  switch (s) {
    case FrameStatus::New: return "new";
    case FrameStatus::None: return "none";
    case FrameStatus::Failed: return "failed";
    case FrameStatus::Ended: return "ended";
  }
  return "failed";
}

struct FrameRequest {
  long cycle = 0;      ///< the loop's cycle counter
  double time_s = 0.0;  ///< the loop's clock, s
};

class CameraSource {
 public:
  virtual ~CameraSource() = default;
  virtual std::string_view name() const = 0;
  /// Polls for a new frame (never blocks, never throws); see the header comment. Returns
  ///   New     a frame the loop has not seen yet, in `frame`: the loop extracts its features
  ///   None    nothing new is available: the loop goes on (the controller holds its command)
  ///   Failed  a frame could not be read (a corrupt file, a dropped frame): the loop counts it
  ///           (LoopTimingReport::failed_frames) and goes on
  ///   Ended   the source has no more frames (the end of a video or file sequence): the loop
  ///           ends the run (RunStatus::Failed, loop/servo_loop.hpp)
  virtual FrameStatus grab(const FrameRequest& request, Frame& frame) = 0;
};

}  // namespace vservo
