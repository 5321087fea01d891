// vservo/vision/image_sources.hpp - camera sources (vision/camera_source.hpp) that read real
// images: ordered image files, a video file, a live V4L2 camera.
//
// Every frame is delivered as a grey (1 channel) or BGR (3 channels) 8-bit Image in the pixel
// frame of geometry/camera.hpp (as the camera saw it: distorted), with its index (0, 1, ... in
// the order of the source) and a capture time in seconds:
//   - image files: index / fps with a given rate (fps > 0), else the files' modification times
//     relative to the first file's (fps = 0);
//   - a video file: the container's time stamp of the frame (CAP_PROP_POS_MSEC), else
//     index / (the file's rate), or index / fps when fps > 0 is given;
//   - a live camera: monotonicSeconds() (core/clock.hpp) when the frame was read, the clock of
//     the wall-clock servo loop.
// The file and video stamps are not on the loop's clock: in a wall-clock ServoLoop (whose time is
// monotonicSeconds()) their frames look thousands of seconds old and the watchdog ends the run
// at once with StaleImage. Replay files in simulated timing, or put the source behind a
// ThreadedCamera, which stamps each frame with its capture time on the loop's clock. The end of
// the files or of the video ends a ServoLoop run as Failed [FeatureLost] with the message
// "camera '...' has no more frames".
// A missing, unreadable or wrong-size frame is FrameStatus::Failed for that frame (the reason
// in lastError(); the index advances), never an exception or a crash; the end of the files or
// of the video is Ended. The expected size is the given one (width, height > 0), else the first
// good frame's.
//
// grab() of the file sources never waits for anything but the disk. The live camera's grab()
// waits for the driver's next frame (up to one frame period): in the wall-clock loop put it
// behind a ThreadedCamera (vision/threaded_camera.hpp) with capture() as its capture function.
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "vservo/vision/camera_source.hpp"

namespace vservo {

enum class ImageColour { Grey, Bgr };

struct ImageSourceSettings {
  ImageColour colour = ImageColour::Grey;
  double fps = 0.0;  ///< > 0: frame k at k / fps; 0: the source's own time stamps
  int width = 0;     ///< expected frame size (0: the first good frame's)
  int height = 0;
  long first = 0;    ///< image files with a printf pattern: the first index
  long step = 1;     ///< deliver every step-th frame (fast-motion tests; >= 1)
  long max_frames = 0;  ///< stop after this many delivered frames (0: all)
  std::string validate() const;
};

/// Image files in order: a printf pattern ("image.%04d.pgm": indices first, first + 1, ...
/// until the first missing index, up to 10 missing in a row counted as failed frames) or a
/// folder (every file with an image extension, in natural order: "img2" before "img10").
class ImageFileSource final : public CameraSource {
 public:
  /// Throws InvalidArgument naming the path when the pattern matches no file, the folder holds
  /// no image, or the settings are bad.
  ImageFileSource(const std::string& pattern_or_folder, const ImageSourceSettings& settings = {});
  std::string_view name() const override { return "image_files"; }
  /// New: the next file's image; Failed: a missing, unreadable or wrong-size file (lastError()
  /// says why; the source goes on to the next); Ended: after the last file.
  FrameStatus grab(const FrameRequest& request, Frame& frame) override;

  /// The files in order (a pattern: those that exist, up to the first gap of 10).
  const std::vector<std::string>& files() const { return files_; }
  /// Why the last Failed frame failed ("image.0004.pgm: cannot be read as an image").
  const std::string& lastError() const { return error_; }
  /// The file of the last delivered or failed frame.
  const std::string& currentFile() const { return current_; }

 private:
  ImageSourceSettings s_;
  std::vector<std::string> files_;
  std::vector<bool> missing_;
  std::size_t next_ = 0;
  long delivered_ = 0;
  double t0_ = 0.0;
  bool have_t0_ = false;
  std::string error_, current_;
};

/// Sorts file names in natural order (digit runs compared as numbers).
void naturalSort(std::vector<std::string>& names);
/// Expands a printf pattern with one integer conversion ("%d", "%04d", "%05ld"); throws
/// InvalidArgument when the pattern has none or several.
std::string formatFramePattern(const std::string& pattern, long index);

/// A video file read with OpenCV's VideoCapture through its FFmpeg back end (whatever Debian's
/// FFmpeg decodes: MP4/H.264, AVI/MJPG, MKV, WebM, ...). A frame the decoder cannot return before the container's frame count is
/// reached is Failed (a truncated file: at most 10 in a row, then Ended).
class VideoFileSource final : public CameraSource {
 public:
  /// Throws InvalidArgument naming the file when it cannot be opened as a video.
  VideoFileSource(const std::string& path, const ImageSourceSettings& settings = {});
  ~VideoFileSource() override;
  std::string_view name() const override { return "video_file"; }
  /// New: the next decoded frame; Failed: a frame the decoder could not return (lastError());
  /// Ended: the end of the file, or 10 failures in a row.
  FrameStatus grab(const FrameRequest& request, Frame& frame) override;
  double fileFps() const { return file_fps_; }
  long frameCount() const { return frame_count_; }  ///< as the container says (-1: unknown)
  const std::string& lastError() const { return error_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string path_;
  ImageSourceSettings s_;
  double file_fps_ = 0.0;
  long frame_count_ = -1;
  long index_ = 0, delivered_ = 0, failures_in_row_ = 0;
  std::string error_;
};

/// A live camera through V4L2 (VideoCapture with CAP_V4L2): a device path ("/dev/video0") or
/// its number. Frames are stamped with monotonicSeconds().
class LiveCameraSource final : public CameraSource {
 public:
  /// Throws InvalidArgument with a clear message when there is no such device or it cannot be
  /// opened ("no camera at /dev/video0: the device does not exist (is a camera plugged in?
  /// `ls /dev/video*`)"). width/height/fps in the settings are requested from the driver.
  LiveCameraSource(const std::string& device, const ImageSourceSettings& settings = {});
  ~LiveCameraSource() override;
  std::string_view name() const override { return "v4l2_camera"; }
  /// Waits for the driver's next frame (see the header comment): New, or Failed when the driver
  /// returns none (lastError() says why).
  FrameStatus grab(const FrameRequest& request, Frame& frame) override;
  /// The same as a ThreadedCamera capture function (true: a frame; false: a failed one).
  bool capture(Frame& frame);
  const std::string& lastError() const { return error_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string device_;
  ImageSourceSettings s_;
  long index_ = 0;
  std::string error_;
};

/// Opens the right source for a name: an existing folder (image files), a printf pattern (a '%'
/// in the name), "/dev/video*" or "v4l2:N" (a live camera), else a video file. Throws
/// InvalidArgument as the constructors do.
std::unique_ptr<CameraSource> openImageSource(const std::string& what, const ImageSourceSettings& settings = {});

}  // namespace vservo
