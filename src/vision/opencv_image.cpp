#include "vservo/vision/opencv_image.hpp"

#include <cstring>

namespace vservo {

cv::Mat toMat(const Image& image) {
  const int type = image.channels == 3 ? CV_8UC3 : CV_8UC1;
  return cv::Mat(image.height, image.width, type, const_cast<std::uint8_t*>(image.data()),
                 static_cast<std::size_t>(image.stride()));
}

void fromMat(const cv::Mat& mat, Image& image) {
  image.resize(mat.cols, mat.rows, mat.channels());
  for (int r = 0; r < mat.rows; ++r)
    std::memcpy(image.row(r), mat.ptr(r), static_cast<std::size_t>(image.stride()));
}

}  // namespace vservo
