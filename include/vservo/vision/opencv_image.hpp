// vservo/vision/opencv_image.hpp - vservo's Image (core/image.hpp) and OpenCV's cv::Mat.
//
// Both use the same pixel convention (row r, column c centred on (u, v) = (c, r)); an Image's
// channels are interleaved as OpenCV's (1: grey, 3: BGR).
#pragma once

#include <string_view>

#include <opencv2/core.hpp>

#include "vservo/core/image.hpp"

namespace vservo {

/// An OpenCV header on an Image (no copy): CV_8UC1 or CV_8UC3. The Image must outlive it.
/// Throws InvalidArgument when the Image is inconsistent (Image::validate(): a pixel buffer shorter
/// than its size, channels other than 1 or 3).
cv::Mat toMat(const Image& image);
/// The checks an extractor makes of a frame's image before reading it: throws InvalidArgument,
/// "<who>: ...", when the Image is inconsistent (Image::validate()) or, when it is not empty,
/// not camera_width x camera_height pixels (a camera model of another resolution).
void checkFrameImage(std::string_view who, const Image& image, int camera_width, int camera_height);
/// A copy of an 8-bit OpenCV image (CV_8UC1 or CV_8UC3, continuous or not) into an Image (no
/// allocation when the size is unchanged).
void fromMat(const cv::Mat& mat, Image& image);

}  // namespace vservo
