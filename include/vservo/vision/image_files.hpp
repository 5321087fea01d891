// vservo/vision/image_files.hpp - reading and writing image files and videos.
//
// The image codecs (PNG, JPEG, TIFF, WebP, ... through OpenCV's imgcodecs) and the video back ends
// (FFmpeg, V4L2 through OpenCV's videoio) are not linked into libvservo_vision: together they
// bring about 240 shared libraries (GDAL, libjxl and libhwy, the FFmpeg codecs, database
// clients). They live in the plugin libvservo_image_codecs.so, installed next to
// libvservo_vision, which is loaded the first time one of the functions or classes below is used
// and stays loaded. A program that never reads or writes an image file or a video never loads it.
// When the plugin cannot be loaded, the first use throws ImageCodecsUnavailable naming the file it
// looked for and the loader's reason. With the environment variable VSERVO_IMAGE_CODECS=off it is
// never loaded and the first use throws (scripts/test-memcheck.sh sets it: docs/robustness.md).
//
// Images are OpenCV matrices, pixels as in opencv_image.hpp (row r, column c centred on
// (u, v) = (c, r)); colour images are BGR.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace vservo {

/// The image codecs cannot be used: the plugin is missing or broken, or VSERVO_IMAGE_CODECS=off.
/// An installation problem, not bad input: the message names the file and the reason.
class ImageCodecsUnavailable : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace detail {
struct VideoReaderBackend;
struct VideoWriterBackend;
}  // namespace detail

/// Reads an image file as 8-bit grey (`grey`) or 8-bit BGR: an empty matrix when the file is
/// missing, unreadable, truncated or not an image (OpenCV's decoder errors are caught).
/// Throws ImageCodecsUnavailable when the image codecs cannot be loaded.
cv::Mat readImageFile(const std::string& path, bool grey);

/// Encodes an image of 8- or 16-bit pixels with 1 (grey), 3 (BGR) or 4 (BGRA) channels as PNG.
/// Throws InvalidArgument when the image cannot be encoded (empty, another depth or channel
/// count), ImageCodecsUnavailable when the image codecs cannot be loaded.
std::vector<unsigned char> encodePng(const cv::Mat& image);

/// Whether this process has loaded the image codecs yet (for tests and start-up measurements).
bool imageCodecsLoaded();

/// A property of an open video (OpenCV's CAP_PROP_* of the same name).
enum class VideoProperty { Fps, FrameCount, PositionMs, FrameWidth, FrameHeight };

/// A video file (FFmpeg back end) or a V4L2 camera, frame by frame. The codecs are loaded by the
/// first openFile()/openCamera(); before a successful open every other call returns false/0.
class VideoReader {
 public:
  VideoReader();
  ~VideoReader();
  VideoReader(const VideoReader&) = delete;
  VideoReader& operator=(const VideoReader&) = delete;
  /// Opens a video file with FFmpeg (GStreamer, which OpenCV would try next, leaks its
  /// initialisation and prints for every file it cannot type). False when it cannot be opened.
  bool openFile(const std::string& path);
  /// Opens V4L2 camera number `index` (/dev/videoN). False when it cannot be opened.
  bool openCamera(int index);
  bool isOpened() const;
  /// Skips one frame without decoding it; false at the end or on an error.
  bool grab();
  /// Decodes the next frame; false (and `image` unspecified) at the end or on an error.
  bool read(cv::Mat& image);
  /// The property's value, NaN or 0 when the back end does not know it.
  double get(VideoProperty property) const;
  /// Asks the back end to set a property (a camera's size or rate); false when refused.
  bool set(VideoProperty property, double value);

 private:
  std::unique_ptr<detail::VideoReaderBackend> impl_;
};

/// An MJPG AVI video written with FFmpeg. The codecs are loaded by the first openMjpg().
class VideoWriter {
 public:
  VideoWriter();
  ~VideoWriter();
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;
  /// Opens `path` (its extension chooses the container: give ".avi") for frames of
  /// width x height px at `fps` frames per second, colour (BGR) or grey. False when it cannot.
  bool openMjpg(const std::string& path, double fps, int width, int height, bool colour);
  bool isOpened() const;
  /// Appends a frame of the opened size and colour.
  void write(const cv::Mat& image);
  /// Finishes the file (also done by the destructor).
  void release();

 private:
  std::unique_ptr<detail::VideoWriterBackend> impl_;
};

}  // namespace vservo
