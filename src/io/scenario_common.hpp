// Private: parsers for the blocks every scenario kind shares (camera, pose, stop rule, inverse,
// saturation). Each validates its block completely and reports through yaml::Field::fail.
#pragma once

#include "vservo/control/least_squares.hpp"
#include "vservo/control/saturation.hpp"
#include "vservo/control/stop_rule.hpp"
#include "vservo/geometry/camera.hpp"
#include "vservo/control/point_depth.hpp"
#include "vservo/control/gain.hpp"
#include "vservo/control/ibvs.hpp"
#include "vservo/control/pbvs.hpp"
#include "vservo/control/task_controller.hpp"
#include "vservo/control/two_half_d.hpp"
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
/// `controller:` block of classic point IBVS (kinds ibvs and arm_ibvs): type (checked by the
/// caller), lambda or gain (parseGain), interaction, depth (+ depth_m), inverse, saturation.
void parsePointIbvsController(const Field& ctl, PointIbvsSettings& settings, DepthSource& depth,
                              double& constant_depth_m, VelocityLimits& saturation);

/// The gain of a law's `controller:` block: `lambda` (a constant, 1/s) or `gain: {lambda_0,
/// lambda_inf, slope_0}` (control/gain.hpp: ViSP's adaptive gain), exactly one of the two. Each
/// bad value is refused at its field.
AdaptiveGain parseGain(const Field& ctl);
/// `mu` of the continuous variant of the gain (control/gain.hpp, 1/s; absent or 0: off), in a
/// `controller:` block whose keys the caller checks.
SmoothStart parseSmoothStart(const Field& ctl);
/// `interaction: current | desired | mean`, when present.
InteractionAt parseInteraction(const Field& f);
/// The `controller:` block of the pose laws (`type: pbvs` or `type: 2.5d`, docs/tasks.md
/// "Scenario fields"), on the free camera and the arm: lambda or gain, interaction, inverse,
/// saturation; pbvs: error (cdMc, cMo); 2.5d: rotation (homography, pose) and reference_point
/// (1 .. n_points, stored 0-based). A field of another law is refused naming the law it belongs
/// to.
void parsePoseLawController(const Field& ctl, const std::string& type, long n_points, PbvsSettings& pbvs,
                            TwoHalfDSettings& two_half_d, TwoHalfDSource& source, int& reference_point,
                            VelocityLimits& saturation);
/// The `controller:` block of `type: task` (docs/tasks.md "Scenario fields"): lambda or gain,
/// interaction, inverse, saturation and `features`, a list of `{feature: point, point: i}`,
/// `{feature: line, points: [i, j]}`, `{feature: translation, of: cdMc | cMo}`,
/// `{feature: theta_u, of: cdRc | cRcd}`, `{feature: log_depth, point: i}` (points 1 .. n_points,
/// stored 0-based).
void parseTaskController(const Field& ctl, long n_points, TaskSettings& task,
                         std::vector<TaskControllerFeature>& features, VelocityLimits& saturation);
/// Refuses the fields of the other controller types in a `controller:` block of type `type`.
void refuseOtherLawFields(const Field& ctl, const std::string& type);

/// `rendering:` block of vision: images (resolution comes from the camera); seed defaults to
/// the scenario's.
RenderSettings parseRendering(const Field& f, unsigned long seed);
/// `extraction:` block (moving-edge tracker settings).
MovingEdgeSettings parseExtraction(const Field& f);
/// `extraction:` block of the arm kinds (corner tracker settings).
CornerTrackerSettings parseCornerExtraction(const Field& f);

}  // namespace vservo::yaml
