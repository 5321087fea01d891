#include "vservo/vision/opencv_image.hpp"

#include <cstring>
#include <string>

#include "vservo/core/error.hpp"

namespace vservo {

cv::Mat toMat(const Image& image) {
  if (const std::string why = image.validate(); !why.empty()) throw InvalidArgument("toMat: image." + why);
  const int type = image.channels == 3 ? CV_8UC3 : CV_8UC1;
  return cv::Mat(image.height, image.width, type, const_cast<std::uint8_t*>(image.data()),
                 static_cast<std::size_t>(image.stride()));
}

void checkFrameImage(std::string_view who, const Image& image, int camera_width, int camera_height) {
  if (const std::string why = image.validate(); !why.empty())
    throw InvalidArgument(std::string(who) + ": frame.image." + why);
  if (!image.empty() && camera_width > 0 && camera_height > 0 &&
      (image.width != camera_width || image.height != camera_height))
    throw InvalidArgument(std::string(who) + ": the image is " + std::to_string(image.width) + " x " +
                          std::to_string(image.height) + " pixels, the camera model " + std::to_string(camera_width) +
                          " x " + std::to_string(camera_height) + " (a calibration of another resolution)");
}

void fromMat(const cv::Mat& mat, Image& image) {
  image.resize(mat.cols, mat.rows, mat.channels());
  for (int r = 0; r < mat.rows; ++r)
    std::memcpy(image.row(r), mat.ptr(r), static_cast<std::size_t>(image.stride()));
}

}  // namespace vservo
