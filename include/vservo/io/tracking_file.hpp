// vservo/io/tracking_file.hpp - tracking files (`vservo track CONFIG.yaml --out DIR`): read and
// validate, run the trackers over the source, write the results.
//
// A tracking file (YAML; docs/real-images.md, "Tracking files"):
//   source:   {path: image.%04d.pgm | folder | video.mp4 | /dev/video0, first: 1, fps: 30,
//              step: 1, max_frames: 0}
//   camera:   the camera block of docs/scenarios.md (intrinsics and distortion), or
//   camera_file: calib/camera.yaml (what `vservo calibrate` writes), relative to the file
//   features: a list; each {name, type, ...}:
//     type: line    points_px: [[u, v], [u, v]]          two image pixels on the edge
//     type: rod     edges_px: [[[u, v], [u, v]], [[u, v], [u, v]]]  its two edges
//     type: dot     at_px: [u, v]                        a pixel on (or near) the dot
//     type: corner  at_px: [u, v]
//     type: tag     id: 3, family: 36h11, size_mm: 53 (size optional: the pose needs it)
//   line / dot / corner / apriltag: optional tracker settings blocks (search_range_px, ...)
//   output:   {overlay: png | video | none, overlay_every: 1}
// Units: pixels (_px), millimetres (_mm) converted at the parser; everything else SI.
// Every problem is a ScenarioError "file:line:column: field: reason"; a feature that is not
// found in the first frame is refused by name before anything is written.
//
// Outputs in DIR (each written atomically):
//   features.csv  one row per frame and feature part: frame, time_s, feature, type, part,
//                 u_px, v_px (image pixels), x, y (normalised, undistorted), line_a, line_b,
//                 line_c (ideal-pixel line), status, sigma (px for points, rad for lines),
//                 area_px2, mu20_px2, mu11_px2, mu02_px2 (dots), tx_m, ty_m, tz_m,
//                 rx_rad, ry_rad, rz_rad (tags with a size: cMo, theta u)
//   summary.json  frames (every frame of the source, failed ones included), failed_frames, per feature: frames measured, losses,
//                 re-initialisations; time per frame p50, p99, max (ms); the source
//   overlay/      frame_NNNNNN.png (overlay: png) or overlay.avi (overlay: video, MJPG)
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "vservo/geometry/camera.hpp"
#include "vservo/vision/image_sources.hpp"
#include "vservo/vision/trackers.hpp"

namespace vservo {

enum class TrackedKind { Line, Rod, Dot, Corner, Tag };
enum class OverlayKind { None, Png, Video };

struct TrackedFeatureSpec {
  std::string name;
  TrackedKind kind = TrackedKind::Dot;
  std::vector<Vector2d> points;  ///< line: 2; rod: 4 (edge 1's two, edge 2's two); dot, corner: 1
  int tag_id = -1;
  double tag_size_m = 0.0;
  std::string path;              ///< "features[k]" for messages
};

struct TrackingConfig {
  std::string file;              ///< the tracking file
  std::string source;            ///< as given, resolved relative to the file
  ImageSourceSettings source_settings;
  CameraIntrinsics camera;
  /// Where the camera was given, "FILE:LINE:COLUMN: camera" (the tracking file's camera: block)
  /// or the camera file's camera: block: named when the images are not the camera's size.
  std::string camera_where;
  std::vector<TrackedFeatureSpec> features;
  LineTrackerSettings line;
  DotTrackerSettings dot;
  CornerPointTrackerSettings corner;
  AprilTagSettings apriltag;
  OverlayKind overlay = OverlayKind::Png;
  long overlay_every = 1;
};

/// Parses and validates a tracking file's text (`file` for messages). Throws ScenarioError.
TrackingConfig parseTrackingFile(const std::string& yaml_text, const std::string& file);
/// The same from a file (size and type checked first).
TrackingConfig loadTrackingFile(const std::filesystem::path& file);

struct TrackingProgress {
  long frame = 0;
  long total = -1;  ///< -1: unknown (a live camera)
};

struct TrackingResult {
  long frames = 0, failed_frames = 0;
  bool interrupted = false;
  nlohmann::json summary;
};

/// Runs the trackers over the source and writes the outputs into `out` (an existing folder).
/// Throws InvalidArgument (the source cannot be opened, a feature is not in the first frame:
/// "features[2] (dot 'left'): not found in the first frame (image.0001.pgm) near (85, 179)");
/// nothing is written then. `interrupt` (optional) ends the run after the current frame; the
/// results of the frames so far are written.
TrackingResult runTracking(const TrackingConfig& config, const std::filesystem::path& out,
                           const std::atomic<bool>* interrupt = nullptr,
                           const std::function<void(const TrackingProgress&)>& progress = {});

}  // namespace vservo
