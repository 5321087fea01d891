// vservo/experiments/vision_mode.hpp - where a simulated run's image features come from.
#pragma once

#include <string_view>

namespace vservo {

enum class VisionMode {
  Geometric,  ///< exact projection of the simulated geometry (plus the scenario's noise model)
  Images,     ///< rendered images, features extracted by vision/ (docs/vision.md)
};

constexpr std::string_view toString(VisionMode m) {
  switch (m) {
    case VisionMode::Geometric: return "geometric";
    case VisionMode::Images: return "images";
  }
  return "geometric";
}

}  // namespace vservo
