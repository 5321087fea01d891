#include "vservo/io/scenario_file.hpp"

#include <fstream>
#include <sstream>

#include "scenario_parsers.hpp"
#include "vservo/core/error.hpp"
#include "vservo/core/files.hpp"
#include "vservo/core/text.hpp"

namespace vservo {

Scenario parseScenario(const std::string& yaml_text, const std::string& file) {
  const yaml::Field root = yaml::parseDocument(&file, yaml_text);
  Scenario sc;
  sc.file = file;
  // Every scenario kind: its name in the file and its parser (io/scenario_parsers.hpp).
  sc.kind = root.at("kind").oneOf({"ibvs", "i4r", "hexapod", "arm_ibvs", "planning"});
  if (const auto n = root.find("name")) {
    sc.name = n->text();
    if (sc.name.empty()) n->fail("must not be empty");
  } else {
    sc.name = std::filesystem::path(file).stem().string();
  }
  if (const auto d = root.find("description")) d->text();
  if (sc.kind == "ibvs") sc.task = yaml::parsePointIbvsScenario(root, sc.name);
  if (sc.kind == "i4r") sc.task = yaml::parseI4rScenario(root, sc.name);
  if (sc.kind == "hexapod") sc.task = yaml::parseHexapodScenario(root, sc.name);
  if (sc.kind == "arm_ibvs") sc.task = yaml::parseArmIbvsScenario(root, sc.name);
  if (sc.kind == "planning") sc.task = yaml::parsePlanningScenario(root, sc.name);
  // (one line per kind above)
  return sc;
}

Scenario loadScenario(const std::filesystem::path& file) {
  std::error_code ec;
  // Not a folder, device, FIFO or socket (reading /dev/zero would never end, a FIFO blocks), and
  // of a sane size. A symbolic link loop is named as such, not as a missing file.
  if (const std::string why = whyNotARegularFile(file); !why.empty()) {
    if (why == "no such file") throw ScenarioError(file.string(), 0, 0, "", "no such file");
    if (std::filesystem::is_directory(file, ec))
      throw ScenarioError(file.string(), 0, 0, "", "is a directory, not a scenario file");
    throw ScenarioError(file.string(), 0, 0, "", "is not a regular file: it " + why.substr(0, why.find(',')));
  }
  if (!isValidUtf8(file.string()))
    throw ScenarioError(file.string(), 0, 0, "",
                        "the file name is not valid UTF-8 (summary.json must name it): rename the file");
  constexpr std::uintmax_t kMaxBytes = 16u << 20;
  if (const std::uintmax_t bytes = std::filesystem::file_size(file, ec); !ec && bytes > kMaxBytes)
    throw ScenarioError(file.string(), 0, 0, "",
                        "is too large for a scenario file (" + std::to_string(bytes) + " bytes, at most 16 MiB)");
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ScenarioError(file.string(), 0, 0, "", "cannot be opened for reading");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parseScenario(ss.str(), file.string());
}

}  // namespace vservo
