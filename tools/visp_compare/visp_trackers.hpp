// ViSP 3.5's trackers behind a plain C++ interface (visp_trackers.cpp is compiled as C++17: ViSP's
// headers are not valid C++20), for tools/visp_compare. Pixels: u = column, v = row.
#pragma once

#include <array>
#include <string>
#include <vector>

namespace vispcmp {

struct Pt {
  double u = 0.0, v = 0.0;
};

struct LineRun {
  std::vector<std::array<double, 4>> ends;  ///< per frame: the extremities (u1, v1, u2, v2)
  std::vector<bool> ok;                     ///< per frame: tracked (no exception)
  double ms_per_frame = 0.0;                ///< mean time of track()
};
/// vpMeLine initialised from a and b in the first file, tracked through the others.
LineRun meLine(const std::vector<std::string>& files, Pt a, Pt b);

struct DotRun {
  std::vector<std::vector<Pt>> cog;  ///< per frame, per dot
  std::vector<std::vector<bool>> ok;
  double ms_per_frame = 0.0;         ///< all dots of a frame
};
/// vpDot2 on each seed (first file), tracked through the others.
DotRun dot2(const std::vector<std::string>& files, const std::vector<Pt>& seeds);

struct Tag {
  int id = -1;
  std::array<Pt, 4> corners;
  std::array<double, 6> pose{};  ///< t (m), theta u (rad), with a size
};
/// vpDetectorAprilTag (family "36h11", ...) on one image; poses with the camera and tag size.
std::vector<Tag> aprilTags(const std::string& file, const std::string& family, double fx, double fy, double u0,
                           double v0, double tag_size_m, double* ms);

struct CalibView {
  std::vector<std::array<double, 3>> oP;  ///< the pattern's points (metres, pattern frame)
  std::vector<Pt> uv;                     ///< where they were detected (image pixels)
};
struct CalibRun {
  double px = 0.0, py = 0.0, u0 = 0.0, v0 = 0.0;  ///< pixels
  double kud = 0.0;  ///< ViSP's undistorted-to-distorted term: u = u0 + px x (1 + kud r^2)
  double kdu = 0.0;  ///< its distorted-to-undistorted term
  double rms_px = 0.0;  ///< reprojection RMS of the kud model over every point, ViSP's poses
  double ms = 0.0;      ///< time of computeCalibrationMulti
};
/// vpCalibration (CALIB_VIRTUAL_VS then CALIB_VIRTUAL_VS_DIST, as ViSP's calibration example)
/// on the given views, from px = py = 600 and the image centre.
CalibRun vpCalibrate(const std::vector<CalibView>& views, int width, int height);

}  // namespace vispcmp
