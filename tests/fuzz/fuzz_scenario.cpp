// libFuzzer target: arbitrary bytes as a scenario file. parseScenario must either return a
// validated scenario or throw ScenarioError; any other exception, a crash, a hang, a huge
// allocation or a sanitizer report is a bug (docs/robustness.md, scripts/fuzz.sh).
#include <cstddef>
#include <cstdint>
#include <string>

#include "vservo/core/error.hpp"
#include "vservo/io/scenario_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const vservo::Scenario sc = vservo::parseScenario(text, "fuzz.yaml");
    (void)sc;
  } catch (const vservo::ScenarioError&) {
    // bad input, reported: the expected outcome for most inputs
  }
  return 0;
}
