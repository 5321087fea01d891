// Private: parsers for the blocks every scenario kind shares (camera, pose, stop rule, inverse,
// saturation). Each validates its block completely and reports through yaml::Field::fail.
#pragma once

#include "vservo/control/least_squares.hpp"
#include "vservo/control/saturation.hpp"
#include "vservo/control/stop_rule.hpp"
#include "vservo/geometry/camera.hpp"
#include "vservo/control/point_depth.hpp"
#include "vservo/control/ibvs.hpp"
#include "vservo/vision/corner_tracker.hpp"
#include "vservo/vision/edge_tracker.hpp"
#include "vservo/vision/render.hpp"
#include "yaml_field.hpp"

namespace vservo::yaml {

/// Largest image side accepted (pixels): beyond it a typo, not a camera.
constexpr long kMaxImageSidePx = 100000;
/// Largest number of control steps or camera frames a run may log (rows of trajectory.csv):
/// a longer run is a typo in a time or a rate, and would need gigabytes.
constexpr long kMaxLoggedSteps = 2000000;
/// Largest number of target points of the free-camera kind (`target.points_m`): each point is 5
/// columns of trajectory.csv and a 2 x 6 block of the interaction matrix at every step.
constexpr long kMaxTargetPoints = 1000;
/// Largest number of values (rows x columns) a run may log in trajectory.csv: 1e8 values are
/// about 1.5 GB of CSV and 0.8 GB in memory. A 4-point run at kMaxLoggedSteps stays below it.
constexpr double kMaxTrajectoryValues = 1e8;
/// Largest joint or camera rate accepted (Hz).
constexpr double kMaxRateHz = 100000.0;

/// The `camera:` block: fx_px/fy_px or focal_length_m/pixels_per_m, u0_px, v0_px, width_px,
/// height_px and, optionally, `distortion: {k1, k2, p1, p2, k3}` (OpenCV's model, each default 0).
CameraIntrinsics parseCamera(const Field& f);
/// `distortion: {k1, k2, p1, p2, k3}` (unitless, each optional, default 0).
LensDistortion parseDistortion(const Field& f);
/// How a pose block may be written beyond its translation and rotation.
struct PoseFieldOptions {
  bool translation_required = true;  ///< false: an absent translation is zero (offsets)
  bool frame_field = false;          ///< accept `frame: <one of frames>` (parsePose ignores it)
};
/// {translation_m: [x,y,z] or translation_mm: [..], rpy_deg: [r,p,y] or thetau_deg: [..]}:
/// exactly one translation (metres or millimetres), at most one rotation.
Pose parsePose(const Field& f, const PoseFieldOptions& options = {});
/// The `stop` block (control/stop_rule.hpp), the same keys for every kind: feature_error,
/// pixel_error_px, hold_s, run_full_time, max_time_s, max_iterations, divergence_error,
/// max_depth_m. Absent keys keep the kind's defaults.
StopRule parseStopRule(const Field& f, const StopRule& defaults);
/// The same for root[key] when present, else the defaults.
StopRule parseStopRule(const Field& root, const char* key, const StopRule& defaults);
InverseSettings parseInverse(const Field& f);
VelocityLimits parseSaturation(const Field& f);
/// `controller:` block of classic point IBVS (kinds ibvs and arm_ibvs): type, lambda,
/// interaction, depth (+ depth_m), inverse, saturation.
void parsePointIbvsController(const Field& ctl, PointIbvsSettings& settings, DepthSource& depth,
                              double& constant_depth_m, VelocityLimits& saturation);

/// `rendering:` block of vision: images (resolution comes from the camera); seed defaults to
/// the scenario's.
RenderSettings parseRendering(const Field& f, unsigned long seed);
/// `extraction:` block (moving-edge tracker settings).
MovingEdgeSettings parseExtraction(const Field& f);
/// `extraction:` block of the arm kinds (corner tracker settings).
CornerTrackerSettings parseCornerExtraction(const Field& f);

}  // namespace vservo::yaml
