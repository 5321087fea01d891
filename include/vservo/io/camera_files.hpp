// vservo/io/camera_files.hpp - the `camera:` block as a file (what `vservo calibrate` writes and
// scenarios and tracking files read) and the calibration report.
//
// The block is the one of docs/scenarios.md: fx_px, fy_px, u0_px, v0_px, width_px, height_px and
// distortion {k1, k2, p1, p2, k3} (OpenCV's model, unitless). Reading goes through the scenario
// parser's checks: every problem is a ScenarioError "file:line:column: camera.field: reason".
#pragma once

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "vservo/geometry/camera.hpp"
#include "vservo/vision/calibration.hpp"

namespace vservo {

/// "camera:\n  fx_px: ...\n ..." (12 significant digits), with a comment line per entry of
/// `comments` before it.
std::string cameraBlockYaml(const CameraIntrinsics& camera, const std::string& comment = "");

/// A YAML file whose top level holds `camera:` (other top-level keys are ignored). Throws
/// ScenarioError naming the file, line and field.
CameraIntrinsics loadCameraFile(const std::filesystem::path& file);
/// The same, and `where` = "FILE:LINE:COLUMN" of its `camera:` block, for later messages about
/// the camera (an image of another size).
CameraIntrinsics loadCameraFile(const std::filesystem::path& file, std::string& where);

/// The calibration's report: RMS, per-view errors and poses, each parameter with its 1-sigma.
nlohmann::json calibrationReportJson(const CalibrationResult& result, const CalibrationSettings& settings);

}  // namespace vservo
