// Where the real test images are: Debian's visp-images-data (ViSP's test sequences) and
// opencv-doc (OpenCV's sample chessboard views), both installed by scripts/install-deps.sh.
#pragma once

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

namespace vservo::testing {

inline std::string vispImages() { return "/usr/share/visp-images-data/ViSP-images"; }
inline std::string opencvSamples() { return "/usr/share/doc/opencv-doc/examples/data"; }

/// Fails the test (with the fix) when the data set is not installed.
#define VSERVO_REQUIRE_REAL_DATA(dir)                                                                     \
  do {                                                                                                     \
    if (!std::filesystem::is_directory(dir))                                                               \
      FAIL() << (dir) << " is missing: scripts/install-deps.sh installs visp-images-data and opencv-doc"; \
  } while (0)

}  // namespace vservo::testing
