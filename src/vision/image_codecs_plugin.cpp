// libvservo_image_codecs.so: OpenCV's imgcodecs and videoio behind image_codec_backend.hpp,
// loaded on first use by image_files.cpp (include/vservo/vision/image_files.hpp says why).
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "image_codec_backend.hpp"

namespace {

using vservo::VideoProperty;

int cvProperty(VideoProperty p) {
  switch (p) {
    case VideoProperty::Fps: return cv::CAP_PROP_FPS;
    case VideoProperty::FrameCount: return cv::CAP_PROP_FRAME_COUNT;
    case VideoProperty::PositionMs: return cv::CAP_PROP_POS_MSEC;
    case VideoProperty::FrameWidth: return cv::CAP_PROP_FRAME_WIDTH;
    case VideoProperty::FrameHeight: return cv::CAP_PROP_FRAME_HEIGHT;
  }
  return -1;
}

class Reader final : public vservo::detail::VideoReaderBackend {
 public:
  bool openFile(const std::string& path) override { return cap_.open(path, cv::CAP_FFMPEG) && cap_.isOpened(); }
  bool openCamera(int index) override { return cap_.open(index, cv::CAP_V4L2) && cap_.isOpened(); }
  bool isOpened() const override { return cap_.isOpened(); }
  bool grab() override { return cap_.grab(); }
  bool read(cv::Mat& image) override { return cap_.read(image); }
  double get(VideoProperty p) const override { return cap_.get(cvProperty(p)); }
  bool set(VideoProperty p, double v) override { return cap_.set(cvProperty(p), v); }

 private:
  cv::VideoCapture cap_;
};

class Writer final : public vservo::detail::VideoWriterBackend {
 public:
  bool openMjpg(const std::string& path, double fps, int width, int height, bool colour) override {
    return video_.open(path, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), fps, cv::Size(width, height), colour) &&
           video_.isOpened();
  }
  bool isOpened() const override { return video_.isOpened(); }
  void write(const cv::Mat& image) override { video_.write(image); }
  void release() override { video_.release(); }

 private:
  cv::VideoWriter video_;
};

class Codecs final : public vservo::detail::ImageCodecBackend {
 public:
  cv::Mat read(const std::string& path, bool grey) const override {
    return cv::imread(path, grey ? cv::IMREAD_GRAYSCALE : cv::IMREAD_COLOR);
  }
  bool encode(const std::string& extension, const cv::Mat& image, std::vector<unsigned char>& out) const override {
    return cv::imencode(extension, image, out);
  }
  std::unique_ptr<vservo::detail::VideoReaderBackend> videoReader() const override { return std::make_unique<Reader>(); }
  std::unique_ptr<vservo::detail::VideoWriterBackend> videoWriter() const override { return std::make_unique<Writer>(); }
};

}  // namespace

extern "C" __attribute__((visibility("default"))) const vservo::detail::ImageCodecBackend* vservo_image_codec_backend_v1() {
  static const Codecs codecs;
  return &codecs;
}
