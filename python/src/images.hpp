// python/src/images.hpp - numpy uint8 images as cv::Mat and back (defined in bind_vision.cpp).
//
// Pixel (row r, column c) is centred on (u, v) = (c, r): OpenCV's convention and that of
// CameraIntrinsics. Inputs must be C-contiguous uint8 (H, W) grey, or (H, W, 3) BGR where
// allowed; anything else raises TypeError (dtype, not an array) or ValueError (shape, layout,
// empty) naming the argument.
#pragma once

#include <opencv2/core.hpp>

#include "common.hpp"

namespace vservo::python {

/// A cv::Mat view of a numpy uint8 image (no copy; valid while the array lives).
cv::Mat matView(py::handle obj, const char* name, bool grey_only = true);

/// A numpy array sharing a cv::Mat's buffer (8-bit, 1 or 3 channels).
py::array matArray(const cv::Mat& mat);

}  // namespace vservo::python
