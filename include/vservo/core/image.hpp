// vservo/core/image.hpp - an 8-bit image buffer that needs no imaging library.
//
// Pixel (row r, column c) is the unit square centred on (u, v) = (c, r) of the pixel frame
// (u right, v down, pixels): OpenCV's convention and that of geometry/camera.hpp. Rows are stored
// top to bottom, each `stride` bytes long, channels interleaved (1: grey, 3: BGR as OpenCV).
// resize() allocates only when the image grows: a camera source that reuses one Image per frame
// allocates nothing after its first frame. An Image filled by hand must be consistent: channels 1
// or 3, and at least height * stride() bytes of pixels (validate()); every function of vservo
// that reads an Image's pixels checks it first (toMat(), the extractors) and throws
// InvalidArgument otherwise.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace vservo {

struct Image {
  int width = 0;
  int height = 0;
  int channels = 1;
  std::vector<std::uint8_t> pixels;  ///< height * stride() bytes

  int stride() const { return width * channels; }
  bool empty() const { return width <= 0 || height <= 0; }
  std::uint8_t* data() { return pixels.data(); }
  const std::uint8_t* data() const { return pixels.data(); }
  std::uint8_t* row(int r) { return pixels.data() + static_cast<std::size_t>(r) * stride(); }
  const std::uint8_t* row(int r) const { return pixels.data() + static_cast<std::size_t>(r) * stride(); }
  /// Empty when the fields agree, otherwise why not ("pixels: 10 bytes, 1024 x 768 x 1 needs
  /// 786432"): width and height >= 0, channels 1 or 3, pixels at least height * stride() bytes.
  std::string validate() const {
    if (width < 0 || height < 0)
      return "width, height: must be >= 0 (" + std::to_string(width) + " x " + std::to_string(height) + ")";
    if (channels != 1 && channels != 3) return "channels: must be 1 (grey) or 3 (BGR), not " + std::to_string(channels);
    const std::size_t need = static_cast<std::size_t>(width) * static_cast<std::size_t>(height) *
                             static_cast<std::size_t>(channels);
    if (pixels.size() < need)
      return "pixels: " + std::to_string(pixels.size()) + " bytes, " + std::to_string(width) + " x " +
             std::to_string(height) + " x " + std::to_string(channels) + " needs " + std::to_string(need);
    return {};
  }
  /// Sets the size; the content is unspecified afterwards.
  void resize(int w, int h, int c = 1) {
    width = w;
    height = h;
    channels = c;
    pixels.resize(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * static_cast<std::size_t>(c));
  }
};

}  // namespace vservo
