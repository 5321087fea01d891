// The interface between libvservo_vision (image_files.cpp) and the image-codec plugin
// libvservo_image_codecs.so (image_codecs_plugin.cpp), which alone links OpenCV's imgcodecs and
// videoio. Private: the plugin is built from this source tree with the same compiler, so C++
// virtual calls and exceptions cross the boundary as within one library.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "vservo/vision/image_files.hpp"

namespace vservo::detail {

struct VideoReaderBackend {
  virtual ~VideoReaderBackend() = default;
  virtual bool openFile(const std::string& path) = 0;
  virtual bool openCamera(int index) = 0;
  virtual bool isOpened() const = 0;
  virtual bool grab() = 0;
  virtual bool read(cv::Mat& image) = 0;
  virtual double get(VideoProperty property) const = 0;
  virtual bool set(VideoProperty property, double value) = 0;
};

struct VideoWriterBackend {
  virtual ~VideoWriterBackend() = default;
  virtual bool openMjpg(const std::string& path, double fps, int width, int height, bool colour) = 0;
  virtual bool isOpened() const = 0;
  virtual void write(const cv::Mat& image) = 0;
  virtual void release() = 0;
};

struct ImageCodecBackend {
  virtual ~ImageCodecBackend() = default;
  virtual cv::Mat read(const std::string& path, bool grey) const = 0;
  virtual bool encode(const std::string& extension, const cv::Mat& image, std::vector<unsigned char>& out) const = 0;
  virtual std::unique_ptr<VideoReaderBackend> videoReader() const = 0;
  virtual std::unique_ptr<VideoWriterBackend> videoWriter() const = 0;
};

}  // namespace vservo::detail

/// The plugin's one entry point (looked up with dlsym): the backend, alive as long as the process.
#define VSERVO_IMAGE_CODECS_ENTRY "vservo_image_codec_backend_v1"
extern "C" const vservo::detail::ImageCodecBackend* vservo_image_codec_backend_v1();
