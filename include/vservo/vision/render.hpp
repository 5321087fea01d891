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
//
// Lens distortion (geometry/camera.hpp): a renderer built with a camera that has distortion takes
// its scenes in IDEAL pixels (undistorted, u = u0 + fx x), draws them area-exact on a canvas
// that covers the ideal preimage of the whole image, and resamples the canvas into the image
// through the distortion (cv::remap, bilinear: each image pixel reads the canvas at the ideal
// position of its centre) before the blur, illumination and noise. The loss of exactness: the
// bilinear resampling adds a little blur (a tent of one canvas pixel) and the pixel's area is
// not integrated through the distortion (the local scale change within one pixel is ignored);
// docs/real-images.md measures the trackers on such images. Image pixels beyond the fold of the
// radial polynomial (LensDistortion::maxRadius) have no preimage and show the flat background.
// Without distortion the renderer is exactly the one above (no canvas, no resampling).
#pragma once

#include <array>
#include <random>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "vservo/core/types.hpp"
#include "vservo/geometry/camera.hpp"

namespace vservo {

struct RenderSettings {
  int width = 1024;   ///< image size, pixels: a rendered camera's must equal its camera model's
  int height = 768;
  double blur_sigma_px = 0.8;      ///< optical blur (Gaussian std), 0 = none
  double noise_std = 0.0;          ///< sensor noise std, grey levels (0-255 scale); `noise_std_grey` in scenario files
  double gain = 1.0;               ///< illumination: I' = gain * I + offset
  double offset = 0.0;
  double light_angle_deg = 30.0;   ///< direction of the light across a rod (0 = facing the camera)
  double background_level = 60.0;  ///< mean background grey level
  double background_texture = 12.0;     ///< std of the background texture, grey levels
  double background_texture_scale_px = 6.0;  ///< correlation length of the texture
  unsigned long seed = 0;
  std::string validate() const;  ///< empty when valid, else "field: reason"
  /// These settings at the camera's resolution (width, height from `camera`).
  RenderSettings atResolutionOf(const CameraIntrinsics& camera) const {
    RenderSettings r = *this;
    r.width = camera.width;
    r.height = camera.height;
    return r;
  }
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
/// The most vertices a FlatPolygon may have (a disc drawn as a 256-gon has 99.99 % of the disc's
/// area).
constexpr int kMaxPolygonVertices = 256;

struct FlatPolygon {
  std::vector<Vector2d> vertices;
  double level = 200.0;
  double depth = 1.0;
};

class SceneRenderer {
 public:
  /// Builds the background texture once. Throws InvalidArgument on bad settings.
  explicit SceneRenderer(const RenderSettings& settings);
  /// The same for a camera with lens distortion (see the header comment): scenes in ideal
  /// pixels, images through the lens. Without distortion, the same as the constructor above.
  /// Throws InvalidArgument on bad settings or a bad camera.
  SceneRenderer(const RenderSettings& settings, const CameraIntrinsics& lens);

  /// Renders the rods (shaded cylinders, far to near) over the background.
  cv::Mat renderRods(const std::vector<RodSilhouette>& rods);

  /// Renders flat polygons (far to near) over the background. Throws InvalidArgument for a
  /// polygon with fewer than 3 or more than kMaxPolygonVertices vertices, or a non-finite one.
  cv::Mat renderPolygons(const std::vector<FlatPolygon>& polygons);

  /// Renders flat polygons and rods together, every shape far to near by its depth (a rod in front
  /// of a plate hides it, and the other way round). The same refusals as renderPolygons.
  cv::Mat renderScene(const std::vector<FlatPolygon>& polygons, const std::vector<RodSilhouette>& rods);

  const RenderSettings& settings() const { return settings_; }
  /// Whether images go through a lens distortion.
  bool distorts() const { return distort_; }

 private:
  void buildBackground(int width, int height);
  static void checkPolygons(const std::vector<FlatPolygon>& polygons);
  cv::Mat finish(cv::Mat& canvas);  // blur, illumination, noise, 8-bit
  void drawPolygon(cv::Mat& canvas, const std::vector<Vector2d>& poly, double level,
                   const RodSilhouette* shading);

  RenderSettings settings_;
  cv::Mat background_;  // CV_32F (with distortion: the ideal canvas' size)
  std::mt19937_64 rng_;
  bool distort_ = false;
  Vector2d offset_ = Vector2d::Zero();  // canvas pixel = ideal pixel + offset_
  cv::Mat map_x_, map_y_;               // CV_32F, image size: canvas position of each image pixel
};

/// The silhouette polygon of a rod: its band cut by the lines through the axis end points
/// perpendicular to the axis. Empty when the band is degenerate.
std::vector<Vector2d> rodPolygon(const RodSilhouette& rod);

}  // namespace vservo
