// vservo/vision/opencv_image.hpp - vservo's Image (core/image.hpp) and OpenCV's cv::Mat.
//
// Both use the same pixel convention (row r, column c centred on (u, v) = (c, r)); an Image's
// channels are interleaved as OpenCV's (1: grey, 3: BGR).
#pragma once

#include <opencv2/core.hpp>

#include "vservo/core/image.hpp"

namespace vservo {

/// An OpenCV header on an Image (no copy): CV_8UC1 or CV_8UC3. The Image must outlive it.
cv::Mat toMat(const Image& image);
/// A copy of an 8-bit OpenCV image (CV_8UC1 or CV_8UC3, continuous or not) into an Image (no
/// allocation when the size is unchanged).
void fromMat(const cv::Mat& mat, Image& image);

}  // namespace vservo
