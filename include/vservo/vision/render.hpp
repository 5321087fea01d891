// vservo/vision/render.hpp - synthetic grey images of the scenes, with area-exact silhouettes.
//
// Pixel frame: OpenCV's convention, pixel (row r, column c) is the unit square centred on
// (u, v) = (c, r); u right, v down, in pixels. This matches CameraIntrinsics::toPixel.
//
// Silhouettes are convex polygons in the image (the image of a planar polygon, or the band
// between a rod's two edge lines cut at its ends). Each pixel receives the exact area of its
// square covered by the polygon (polygon clipping), so an edge is placed to within rounding
// error and any extraction error measured on these images belongs to the extractor.
// Then: optical blur (Gaussian), illumination (gain, offset), sensor noise (Gaussian), 8-bit
// quantisation. The background texture is fixed per renderer (from its seed); the noise is fresh
// at each frame from the renderer's generator: the same seed gives the same image sequence.
#pragma once

#include <array>
#include <random>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "vservo/core/types.hpp"

namespace vservo {

struct RenderSettings {
  int width = 1024;
  int height = 768;
  double blur_sigma_px = 0.8;      ///< optical blur (Gaussian std), 0 = none
  double noise_std = 0.0;          ///< sensor noise std, grey levels (0-255 scale)
  double gain = 1.0;               ///< illumination: I' = gain * I + offset
  double offset = 0.0;
  double light_angle_deg = 30.0;   ///< direction of the light across a rod (0 = facing the camera)
  double background_level = 60.0;  ///< mean background grey level
  double background_texture = 12.0;     ///< std of the background texture, grey levels
  double background_texture_scale_px = 6.0;  ///< correlation length of the texture
  unsigned long seed = 0;
  std::string validate() const;  ///< empty when valid, else "field: reason"
};

/// Exact area of the intersection of a convex polygon (vertices in order, either orientation) with
/// the axis-aligned unit square centred on (u, v).
double pixelCoverage(const std::vector<Vector2d>& polygon, double u, double v);

/// A rod as the renderer sees it: its two edge lines in pixels (a u + b v + c = 0, any scale;
/// the rod's band is where both are negative, as by the cylinder_edge.hpp convention), the image
/// of its axis end points, and its depth (for drawing order).
struct RodSilhouette {
  Vector3d line[2];
  Vector2d a_px, b_px;
  double depth = 1.0;
  double albedo = 210.0;  ///< grey level of the lit surface
};

/// A planar polygon seen in the image (vertices in pixels, convex) with a uniform grey level.
struct FlatPolygon {
  std::vector<Vector2d> vertices;
  double level = 200.0;
  double depth = 1.0;
};

class SceneRenderer {
 public:
  /// Builds the background texture once. Throws InvalidArgument on bad settings.
  explicit SceneRenderer(const RenderSettings& settings);

  /// Renders the rods (shaded cylinders, far to near) over the background.
  cv::Mat renderRods(const std::vector<RodSilhouette>& rods);

  /// Renders flat polygons (far to near) over the background.
  cv::Mat renderPolygons(const std::vector<FlatPolygon>& polygons);

  const RenderSettings& settings() const { return settings_; }

 private:
  cv::Mat finish(cv::Mat& canvas);  // blur, illumination, noise, 8-bit
  void drawPolygon(cv::Mat& canvas, const std::vector<Vector2d>& poly, double level,
                   const RodSilhouette* shading);

  RenderSettings settings_;
  cv::Mat background_;  // CV_32F
  std::mt19937_64 rng_;
};

/// The silhouette polygon of a rod: its band cut by the lines through the axis end points
/// perpendicular to the axis. Empty when the band is degenerate.
std::vector<Vector2d> rodPolygon(const RodSilhouette& rod);

}  // namespace vservo
