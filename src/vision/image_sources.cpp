#include "vservo/vision/image_sources.hpp"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <opencv2/imgproc.hpp>

#include "vservo/core/clock.hpp"
#include "vservo/core/error.hpp"
#include "vservo/vision/image_files.hpp"
#include "vservo/vision/opencv_image.hpp"
#include "vservo/core/units.hpp"

namespace fs = std::filesystem;

namespace vservo {

namespace {

bool isImageExtension(std::string ext) {
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  for (const char* e : {".pgm", ".ppm", ".pnm", ".pbm", ".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp"})
    if (ext == e) return true;
  return false;
}

/// Converts a decoded image to the wanted colour (8 bits).
bool toColour(const cv::Mat& in, ImageColour colour, cv::Mat& out) {
  if (in.empty()) return false;
  cv::Mat m8 = in;
  if (in.depth() != CV_8U) {
    in.convertTo(m8, CV_8U, in.depth() == CV_16U ? 1.0 / 256.0 : 1.0);
  }
  const int ch = m8.channels();
  if (colour == ImageColour::Grey) {
    if (ch == 1) out = m8;
    else if (ch == 3) cv::cvtColor(m8, out, cv::COLOR_BGR2GRAY);
    else if (ch == 4) cv::cvtColor(m8, out, cv::COLOR_BGRA2GRAY);
    else return false;
  } else {
    if (ch == 3) out = m8;
    else if (ch == 1) cv::cvtColor(m8, out, cv::COLOR_GRAY2BGR);
    else if (ch == 4) cv::cvtColor(m8, out, cv::COLOR_BGRA2BGR);
    else return false;
  }
  return true;
}

/// Checks the size against the expected one (fixing it at the first good frame).
bool checkSize(const cv::Mat& m, int& width, int& height, std::string& why) {
  if (width <= 0 || height <= 0) {
    width = m.cols;
    height = m.rows;
    return true;
  }
  if (m.cols == width && m.rows == height) return true;
  why = "is " + std::to_string(m.cols) + " x " + std::to_string(m.rows) + " px, the sequence's frames are " +
        std::to_string(width) + " x " + std::to_string(height);
  return false;
}

}  // namespace

std::string ImageSourceSettings::validate() const {
  if (!(fps >= 0.0) || !std::isfinite(fps)) return "fps: must be a finite number >= 0 (0: the source's time stamps)";
  if (width < 0 || height < 0 || width > 100000 || height > 100000) return "width, height: must be in [0, 100000] px";
  if ((width == 0) != (height == 0)) return "width, height: give both or neither";
  if (first < 0) return "first: must be >= 0";
  if (step < 1) return "step: must be >= 1";
  if (max_frames < 0) return "max_frames: must be >= 0";
  return {};
}

void naturalSort(std::vector<std::string>& names) {
  auto less = [](const std::string& a, const std::string& b) {
    std::size_t i = 0, j = 0;
    while (i < a.size() && j < b.size()) {
      if (std::isdigit(static_cast<unsigned char>(a[i])) && std::isdigit(static_cast<unsigned char>(b[j]))) {
        std::size_t i2 = i, j2 = j;
        while (i2 < a.size() && std::isdigit(static_cast<unsigned char>(a[i2]))) ++i2;
        while (j2 < b.size() && std::isdigit(static_cast<unsigned char>(b[j2]))) ++j2;
        // Compare the digit runs as numbers: strip leading zeros, then length, then digits.
        std::size_t ia = i, jb = j;
        while (ia + 1 < i2 && a[ia] == '0') ++ia;
        while (jb + 1 < j2 && b[jb] == '0') ++jb;
        const std::string_view na(a.data() + ia, i2 - ia), nb(b.data() + jb, j2 - jb);
        if (na.size() != nb.size()) return na.size() < nb.size();
        if (na != nb) return na < nb;
        if (i2 - i != j2 - j) return i2 - i < j2 - j;  // "01" before "001"... then by zeros
        i = i2;
        j = j2;
        continue;
      }
      if (a[i] != b[j]) return a[i] < b[j];
      ++i, ++j;
    }
    return a.size() - i < b.size() - j;
  };
  std::stable_sort(names.begin(), names.end(), less);
}

std::string formatFramePattern(const std::string& pattern, long index) {
  // Exactly one conversion %[0][width][l]d (and %% escapes).
  std::string out;
  int conversions = 0;
  for (std::size_t i = 0; i < pattern.size(); ++i) {
    if (pattern[i] != '%') {
      out += pattern[i];
      continue;
    }
    if (i + 1 < pattern.size() && pattern[i + 1] == '%') {
      out += '%';
      ++i;
      continue;
    }
    std::size_t k = i + 1;
    bool zero = false;
    if (k < pattern.size() && pattern[k] == '0') zero = true, ++k;
    int width = 0;
    while (k < pattern.size() && std::isdigit(static_cast<unsigned char>(pattern[k])) && width < 100)
      width = width * 10 + (pattern[k++] - '0');
    while (k < pattern.size() && pattern[k] == 'l') ++k;
    if (k >= pattern.size() || (pattern[k] != 'd' && pattern[k] != 'i' && pattern[k] != 'u'))
      throw InvalidArgument(pattern + ": a frame pattern takes one integer conversion such as %04d");
    if (width > 12) throw InvalidArgument(pattern + ": the conversion's width must be at most 12");
    std::string digits = std::to_string(index);
    while (static_cast<int>(digits.size()) < width) digits.insert(digits.begin(), zero ? '0' : ' ');
    out += digits;
    ++conversions;
    i = k;
  }
  if (conversions != 1)
    throw InvalidArgument(pattern + ": a frame pattern takes exactly one integer conversion such as %04d (found " +
                          std::to_string(conversions) + ")");
  return out;
}

// ------------------------------------------------------------------ image files

ImageFileSource::ImageFileSource(const std::string& what, const ImageSourceSettings& settings) : s_(settings) {
  if (const std::string why = settings.validate(); !why.empty()) throw InvalidArgument("source." + why);
  std::error_code ec;
  if (what.find('%') != std::string::npos) {
    constexpr int kMaxGap = 10;
    int gap = 0;
    std::vector<std::string> names;
    std::vector<bool> missing;
    for (long k = s_.first; gap < kMaxGap && k < s_.first + 100000000; ++k) {
      const std::string f = formatFramePattern(what, k);
      const bool exists = fs::is_regular_file(f, ec);
      names.push_back(f);
      missing.push_back(!exists);
      gap = exists ? 0 : gap + 1;
    }
    while (!missing.empty() && missing.back()) names.pop_back(), missing.pop_back();
    if (names.empty())
      throw InvalidArgument(what + ": no file matches the pattern from index " + std::to_string(s_.first) + " (" +
                            formatFramePattern(what, s_.first) + " does not exist)");
    files_ = std::move(names);
    missing_ = std::move(missing);
  } else {
    if (!fs::is_directory(what, ec)) throw InvalidArgument(what + ": not a folder of images (and no %d pattern)");
    for (const auto& e : fs::directory_iterator(what, ec))
      if (e.is_regular_file(ec) && isImageExtension(e.path().extension().string())) files_.push_back(e.path().string());
    if (ec) throw InvalidArgument(what + ": cannot list the folder (" + ec.message() + ")");
    if (files_.empty()) throw InvalidArgument(what + ": the folder holds no image file (.pgm, .png, .jpg, ...)");
    naturalSort(files_);
    missing_.assign(files_.size(), false);
  }
}

FrameStatus ImageFileSource::grab(const FrameRequest& /*request*/, Frame& frame) {
  if (next_ >= files_.size() || (s_.max_frames > 0 && delivered_ >= s_.max_frames)) return FrameStatus::Ended;
  const std::size_t k = next_;
  next_ += static_cast<std::size_t>(s_.step);
  ++delivered_;
  current_ = files_[k];
  frame.index = static_cast<long>(k);
  frame.has_features = false;
  frame.has_image = false;
  frame.capture_time_s = s_.fps > 0.0 ? static_cast<double>(k) / s_.fps : kNaN;
  if (missing_[k]) {
    error_ = files_[k] + ": missing (a gap in the numbered sequence)";
    return FrameStatus::Failed;
  }
  if (!(s_.fps > 0.0)) {
    std::error_code ec;
    const auto t = fs::last_write_time(files_[k], ec);
    if (!ec) {
      const double secs = std::chrono::duration<double>(t.time_since_epoch()).count();
      if (!have_t0_) t0_ = secs, have_t0_ = true;
      frame.capture_time_s = secs - t0_;
    }
  }
  const cv::Mat img = readImageFile(files_[k], s_.colour == ImageColour::Grey);
  cv::Mat out;
  if (!toColour(img, s_.colour, out)) {
    error_ = files_[k] + ": cannot be read as an image (unreadable, corrupt or truncated)";
    return FrameStatus::Failed;
  }
  std::string why;
  if (!checkSize(out, s_.width, s_.height, why)) {
    error_ = files_[k] + ": " + why;
    return FrameStatus::Failed;
  }
  fromMat(out, frame.image);
  frame.has_image = true;
  return FrameStatus::New;
}

// ------------------------------------------------------------------ video file

struct VideoFileSource::Impl {
  VideoReader cap;
};

VideoFileSource::VideoFileSource(const std::string& path, const ImageSourceSettings& settings)
    : impl_(std::make_unique<Impl>()), path_(path), s_(settings) {
  if (const std::string why = settings.validate(); !why.empty()) throw InvalidArgument("source." + why);
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw InvalidArgument(path + ": no such video file");
  if (!impl_->cap.openFile(path))
    throw InvalidArgument(path + ": cannot be opened as a video (not a video, or a format this OpenCV cannot decode)");
  file_fps_ = impl_->cap.get(VideoProperty::Fps);
  if (!(file_fps_ > 0.0) || !std::isfinite(file_fps_)) file_fps_ = 0.0;
  const double n = impl_->cap.get(VideoProperty::FrameCount);
  frame_count_ = n > 0.0 && std::isfinite(n) ? static_cast<long>(n) : -1;
}

VideoFileSource::~VideoFileSource() = default;

FrameStatus VideoFileSource::grab(const FrameRequest& /*request*/, Frame& frame) {
  if (s_.max_frames > 0 && delivered_ >= s_.max_frames) return FrameStatus::Ended;
  if (failures_in_row_ >= 10) return FrameStatus::Ended;
  cv::Mat img;
  bool ok = false;
  try {
    for (long skip = 1; skip < s_.step && index_ > 0; ++skip) {
      if (!impl_->cap.grab()) break;
      ++index_;
    }
    ok = impl_->cap.read(img);
  } catch (const cv::Exception&) {
    ok = false;
  }
  const long k = index_++;
  frame.index = k;
  frame.has_image = false;
  frame.has_features = false;
  if (!ok || img.empty()) {
    if (frame_count_ > 0 && k < frame_count_) {
      ++failures_in_row_;
      error_ = path_ + ": frame " + std::to_string(k) + " cannot be decoded (truncated or corrupt video; " +
               std::to_string(frame_count_) + " frames announced)";
      frame.capture_time_s = s_.fps > 0.0 ? k / s_.fps : (file_fps_ > 0.0 ? k / file_fps_ : kNaN);
      return FrameStatus::Failed;
    }
    return FrameStatus::Ended;
  }
  failures_in_row_ = 0;
  ++delivered_;
  const double pos_ms = impl_->cap.get(VideoProperty::PositionMs);
  if (s_.fps > 0.0) frame.capture_time_s = static_cast<double>(k) / s_.fps;
  else if (std::isfinite(pos_ms) && pos_ms >= 0.0 && (k == 0 || pos_ms > 0.0)) frame.capture_time_s = pos_ms / 1000.0;
  else frame.capture_time_s = file_fps_ > 0.0 ? static_cast<double>(k) / file_fps_ : kNaN;
  cv::Mat out;
  if (!toColour(img, s_.colour, out)) {
    error_ = path_ + ": frame " + std::to_string(k) + " has an unsupported pixel format";
    return FrameStatus::Failed;
  }
  std::string why;
  if (!checkSize(out, s_.width, s_.height, why)) {
    error_ = path_ + ": frame " + std::to_string(k) + " " + why;
    return FrameStatus::Failed;
  }
  fromMat(out, frame.image);
  frame.has_image = true;
  return FrameStatus::New;
}

// ------------------------------------------------------------------ live camera

struct LiveCameraSource::Impl {
  VideoReader cap;
};

LiveCameraSource::LiveCameraSource(const std::string& device, const ImageSourceSettings& settings)
    : impl_(std::make_unique<Impl>()), device_(device), s_(settings) {
  if (const std::string why = settings.validate(); !why.empty()) throw InvalidArgument("source." + why);
  std::string path = device;
  int number = -1;
  if (device.rfind("v4l2:", 0) == 0) path = "/dev/video" + device.substr(5);
  if (path.rfind("/dev/video", 0) == 0) {
    const std::string digits = path.substr(10);
    if (!digits.empty() && digits.size() < 6 && std::all_of(digits.begin(), digits.end(), [](unsigned char c) { return std::isdigit(c); }))
      number = std::stoi(digits);
  }
  if (number < 0) throw InvalidArgument(device + ": not a V4L2 camera (give /dev/videoN or v4l2:N)");
  std::error_code ec;
  if (!fs::exists(path, ec))
    throw InvalidArgument("no camera at " + path + ": the device does not exist (is a camera plugged in? `ls /dev/video*`)");
  if (!impl_->cap.openCamera(number))
    throw InvalidArgument("camera " + path + ": cannot be opened through V4L2 (busy, no permission: is the user in "
                          "the 'video' group?, or not a capture device)");
  if (s_.width > 0) impl_->cap.set(VideoProperty::FrameWidth, s_.width), impl_->cap.set(VideoProperty::FrameHeight, s_.height);
  if (s_.fps > 0.0) impl_->cap.set(VideoProperty::Fps, s_.fps);
  device_ = path;
}

LiveCameraSource::~LiveCameraSource() = default;

bool LiveCameraSource::capture(Frame& frame) {
  cv::Mat img;
  bool ok = false;
  try {
    ok = impl_->cap.read(img);
  } catch (const cv::Exception&) {
    ok = false;
  }
  frame.capture_time_s = monotonicSeconds();
  frame.index = index_++;
  frame.has_features = false;
  frame.has_image = false;
  cv::Mat out;
  if (!ok || !toColour(img, s_.colour, out)) {
    error_ = device_ + ": frame " + std::to_string(frame.index) + " could not be read (dropped by the driver)";
    return false;
  }
  std::string why;
  if (!checkSize(out, s_.width, s_.height, why)) {
    error_ = device_ + ": frame " + std::to_string(frame.index) + " " + why;
    return false;
  }
  fromMat(out, frame.image);
  frame.has_image = true;
  return true;
}

FrameStatus LiveCameraSource::grab(const FrameRequest& /*request*/, Frame& frame) {
  return capture(frame) ? FrameStatus::New : FrameStatus::Failed;
}

// ------------------------------------------------------------------ by name

std::unique_ptr<CameraSource> openImageSource(const std::string& what, const ImageSourceSettings& settings) {
  std::error_code ec;
  if (what.rfind("/dev/video", 0) == 0 || what.rfind("v4l2:", 0) == 0)
    return std::make_unique<LiveCameraSource>(what, settings);
  if (what.find('%') != std::string::npos || fs::is_directory(what, ec))
    return std::make_unique<ImageFileSource>(what, settings);
  return std::make_unique<VideoFileSource>(what, settings);
}

}  // namespace vservo
