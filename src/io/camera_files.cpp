#include "vservo/io/camera_files.hpp"

#include <cstdio>
#include <fstream>
#include <sstream>

#include "scenario_common.hpp"
#include "vservo/core/error.hpp"
#include "vservo/core/files.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/core/format.hpp"
#include "yaml_field.hpp"

namespace vservo {

namespace {
std::string yamlNumber(double v) { return formatNumber(v, 12); }
}  // namespace

std::string cameraBlockYaml(const CameraIntrinsics& c, const std::string& comment) {
  std::string s;
  std::istringstream lines(comment);
  for (std::string line; std::getline(lines, line);) s += "# " + line + "\n";
  s += "camera:\n";
  s += "  fx_px: " + yamlNumber(c.fx) + "\n";
  s += "  fy_px: " + yamlNumber(c.fy) + "\n";
  s += "  u0_px: " + yamlNumber(c.u0) + "\n";
  s += "  v0_px: " + yamlNumber(c.v0) + "\n";
  s += "  width_px: " + std::to_string(c.width) + "\n";
  s += "  height_px: " + std::to_string(c.height) + "\n";
  s += "  distortion:  # OpenCV's radial-tangential model\n";
  s += "    k1: " + yamlNumber(c.distortion.k1) + "\n";
  s += "    k2: " + yamlNumber(c.distortion.k2) + "\n";
  s += "    p1: " + yamlNumber(c.distortion.p1) + "\n";
  s += "    p2: " + yamlNumber(c.distortion.p2) + "\n";
  s += "    k3: " + yamlNumber(c.distortion.k3) + "\n";
  return s;
}

CameraIntrinsics loadCameraFile(const std::filesystem::path& file) {
  std::string where;
  return loadCameraFile(file, where);
}

CameraIntrinsics loadCameraFile(const std::filesystem::path& file, std::string& where) {
  // A FIFO, a folder or a symbolic link loop is named as such, not as a missing file.
  if (const std::string why = whyNotARegularFile(file); !why.empty())
    throw ScenarioError(file.string(), 0, 0, "", why == "no such file" ? "no such camera file" : why);
  std::error_code ec;
  if (std::filesystem::file_size(file, ec) > (1u << 20))
    throw ScenarioError(file.string(), 0, 0, "", "is too large for a camera file (at most 1 MiB)");
  std::ifstream in(file, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::string name = file.string();
  const std::string text = ss.str();
  const yaml::Field root = yaml::parseDocument(&name, text);
  if (!root.isMap()) root.fail("a camera file is a mapping with a 'camera:' block");
  const yaml::Field cam = root.at("camera");
  const YAML::Mark m = cam.node().Mark();
  where = name + ":" + std::to_string(m.line + 1) + ":" + std::to_string(m.column + 1);
  return yaml::parseCamera(cam);
}

nlohmann::json calibrationReportJson(const CalibrationResult& r, const CalibrationSettings& s) {
  nlohmann::json j;
  j["pattern"] = std::string(toString(s.pattern));
  j["pattern_size"] = {s.columns, s.rows};
  j["spacing_m"] = s.spacing_m;
  j["rms_px"] = r.rms_px;
  j["used_views"] = r.used_views;
  nlohmann::json params = nlohmann::json::object();
  const double values[9] = {r.camera.fx, r.camera.fy, r.camera.u0, r.camera.v0, r.camera.distortion.k1,
                            r.camera.distortion.k2, r.camera.distortion.p1, r.camera.distortion.p2, r.camera.distortion.k3};
  for (int k = 0; k < 9; ++k)
    params[CalibrationResult::kParameterNames[static_cast<std::size_t>(k)]] = {{"value", values[k]},
                                                                               {"std", r.std_dev[static_cast<std::size_t>(k)]}};
  j["parameters"] = params;
  j["width_px"] = r.camera.width;
  j["height_px"] = r.camera.height;
  nlohmann::json views = nlohmann::json::array();
  for (const CalibrationView& v : r.views) {
    nlohmann::json e = {{"file", v.file}, {"used", v.used}};
    if (v.used) {
      e["rms_px"] = v.rms_px;
      e["max_px"] = v.max_px;
      const Vector3d tu = logSO3(v.cMo.linear());
      e["cMo"] = {{"translation_m", {v.cMo.translation().x(), v.cMo.translation().y(), v.cMo.translation().z()}},
                  {"thetau_rad", {tu.x(), tu.y(), tu.z()}}};
    } else {
      e["reason"] = v.reason;
    }
    views.push_back(e);
  }
  j["views"] = views;
  return j;
}

}  // namespace vservo
