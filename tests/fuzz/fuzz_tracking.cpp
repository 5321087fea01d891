// libFuzzer target: arbitrary bytes as a tracking file (`vservo track`, io/tracking_file.hpp).
// parseTrackingFile must either return a validated configuration or throw ScenarioError; any
// other exception, a crash, a hang, a huge allocation or a sanitizer report is a bug
// (docs/robustness.md, scripts/fuzz.sh with VSERVO_FUZZ_TARGET=tracking).
#include <cstddef>
#include <cstdint>
#include <string>

#include "vservo/core/error.hpp"
#include "vservo/io/tracking_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const vservo::TrackingConfig c = vservo::parseTrackingFile(text, "fuzz_tracking.yaml");
    (void)c;
  } catch (const vservo::ScenarioError&) {
    // bad input, reported
  }
  return 0;
}
