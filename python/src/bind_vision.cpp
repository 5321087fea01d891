// python/src/bind_vision.cpp - the renderer and the trackers on numpy uint8 images.
//
// Images are numpy uint8 arrays (H, W) grey (or (H, W, 3) BGR where said), pixel (row r, column c)
// centred on (u, v) = (c, r): OpenCV's convention and that of CameraIntrinsics. Inputs must be
// C-contiguous uint8 (refused with a message otherwise) and are read without a copy; images
// returned share the cv::Mat's buffer (no copy).
#include <cstring>

#include "common.hpp"
#include "images.hpp"
#include "long_call.hpp"
#include "vservo/vision/corner_extractor.hpp"
#include "vservo/vision/corner_tracker.hpp"
#include "vservo/vision/edge_tracker.hpp"
#include "vservo/vision/render.hpp"

namespace vservo::python {

/// A cv::Mat view of a numpy uint8 image (no copy; valid while the array lives).
cv::Mat matView(py::handle obj, const char* name, bool grey_only) {
  if (!py::isinstance<py::array>(obj)) throwType(std::string(name) + ": expected a numpy uint8 array (H, W)");
  py::array a = py::reinterpret_borrow<py::array>(obj);
  if (!a.dtype().is(py::dtype::of<std::uint8_t>()))
    throwType(std::string(name) + ": expected dtype uint8, got " + std::string(py::str(a.dtype())));
  if (!(a.ndim() == 2 || (!grey_only && a.ndim() == 3 && a.shape(2) == 3)))
    throwValue(std::string(name) + (grey_only ? ": expected a grey image of shape (H, W), got " : ": expected shape (H, W) or (H, W, 3), got ") +
               shapeText(a));
  if (!(a.flags() & py::array::c_style)) throwValue(std::string(name) + ": expected a C-contiguous array (use numpy.ascontiguousarray)");
  if (a.shape(0) < 1 || a.shape(1) < 1) throwValue(std::string(name) + ": empty image " + shapeText(a));
  return cv::Mat(static_cast<int>(a.shape(0)), static_cast<int>(a.shape(1)), a.ndim() == 2 ? CV_8UC1 : CV_8UC3,
                 const_cast<void*>(a.data()));
}

/// numpy array sharing a cv::Mat's buffer (8-bit, 1 or 3 channels).
py::array matArray(const cv::Mat& mat) {
  cv::Mat* owned = new cv::Mat(mat.isContinuous() ? mat : mat.clone());
  py::capsule base(owned, [](void* p) { delete static_cast<cv::Mat*>(p); });
  std::vector<py::ssize_t> shape{owned->rows, owned->cols};
  if (owned->channels() > 1) shape.push_back(owned->channels());
  return py::array_t<std::uint8_t>(shape, owned->data, base);
}

namespace {

std::array<Vector2d, 4> corners(py::handle obj, const char* name) {
  const Eigen::Matrix<double, 2, 4> P = readFixed<2, 4>(obj, name);
  std::array<Vector2d, 4> out;
  for (int i = 0; i < 4; ++i) out[i] = P.col(i);
  return out;
}

py::tuple measurementTuple(const CornerMeasurement& m) {
  Eigen::Matrix<double, 2, 4> uv;
  std::vector<CornerStatus> st;
  for (int i = 0; i < 4; ++i) {
    uv.col(i) = m.uv[i];
    st.push_back(m.status[i]);
  }
  return py::make_tuple(uv, st);
}

}  // namespace

void bindVision(py::module_& m) {
  py::class_<RenderSettings>(m, "RenderSettings", "Synthetic grey images: size (px), blur, noise, light, background.")
      .def(py::init<>())
      .def_readwrite("width", &RenderSettings::width, "image width, px")
      .def_readwrite("height", &RenderSettings::height, "image height, px")
      .def_readwrite("blur_sigma_px", &RenderSettings::blur_sigma_px, "optical blur (Gaussian std), 0 = none")
      .def_readwrite("noise_std", &RenderSettings::noise_std, "grey levels")
      .def_readwrite("gain", &RenderSettings::gain, "illumination: I' = gain * I + offset")
      .def_readwrite("offset", &RenderSettings::offset, "illumination offset, grey levels (I' = gain I + offset)")
      .def_readwrite("light_angle_deg", &RenderSettings::light_angle_deg, "direction of the light across a rod (0 = facing the camera)")
      .def_readwrite("background_level", &RenderSettings::background_level, "mean background grey level")
      .def_readwrite("background_texture", &RenderSettings::background_texture, "std of the background texture, grey levels")
      .def_readwrite("background_texture_scale_px", &RenderSettings::background_texture_scale_px, "correlation length of the texture")
      .def_readwrite("seed", &RenderSettings::seed, "seed of the background texture and the noise")
      .def("validate", &RenderSettings::validate, "\'\' when valid, else \'field: reason\' (the reason setup raises as ValueError)");
  py::class_<FlatPolygon>(m, "FlatPolygon", "A convex planar polygon in the image (vertices in px) with one grey level.")
      .def(py::init([](Arr vertices, double level, double depth) {
             const Eigen::MatrixXd V = readMatrix(vertices, "vertices", 2, -1);
             FlatPolygon p;
             for (Eigen::Index i = 0; i < V.cols(); ++i) p.vertices.push_back(V.col(i));
             p.level = level;
             p.depth = depth;
             return p;
           }),
           py::arg("vertices"), py::arg("level") = 200.0, py::arg("depth") = 1.0,
           "vertices: 2 x n pixels, 3 <= n <= 256 (more is refused when rendered); level: grey level; depth: for the\n"
           "far-to-near order");
  py::class_<RodSilhouette>(m, "RodSilhouette", "A rod for the renderer: two edge lines (px), its axis end points, depth.")
      .def(py::init([](Arr line0, Arr line1, Arr a_px, Arr b_px, double depth, double albedo) {
             RodSilhouette r;
             r.line[0] = readFixed<3, 1>(line0, "line0");
             r.line[1] = readFixed<3, 1>(line1, "line1");
             r.a_px = readFixed<2, 1>(a_px, "a_px");
             r.b_px = readFixed<2, 1>(b_px, "b_px");
             r.depth = depth;
             r.albedo = albedo;
             return r;
           }),
           py::arg("line0"), py::arg("line1"), py::arg("a_px"), py::arg("b_px"), py::arg("depth") = 1.0, py::arg("albedo") = 210.0);
  py::class_<SceneRenderer>(m, "SceneRenderer", "Renders area-exact silhouettes, then blur, illumination, noise, 8 bits.")
      .def(py::init<const RenderSettings&>(), py::arg("settings"))
      .def("render_polygons", [](SceneRenderer& r, const std::vector<FlatPolygon>& p) { return matArray(r.renderPolygons(p)); },
           py::arg("polygons"), "uint8 (height, width) image of the polygons (far to near) over the background")
      .def("render_rods", [](SceneRenderer& r, const std::vector<RodSilhouette>& rods) { return matArray(r.renderRods(rods)); },
           py::arg("rods"), "uint8 image of shaded rods");
  m.def("corner_target_polygons",
        [](const CameraIntrinsics& cam, Arr cMo, double side_m) { return cornerTargetPolygons(cam, readPose(cMo, "cMo"), side_m); },
        py::arg("camera"), py::arg("cMo"), py::arg("side_m"),
        "The planning target (a square face of side side_m with four corner marks) seen from cMo, as polygons.");

  py::class_<CornerTrackerSettings>(m, "CornerTrackerSettings", "Harris + cornerSubPix tracking of the four target corners.")
      .def(py::init<>())
      .def_readwrite("search_radius_px", &CornerTrackerSettings::search_radius_px, "around the prediction when tracking")
      .def_readwrite("init_radius_px", &CornerTrackerSettings::init_radius_px, "around the prediction at initialisation")
      .def_readwrite("refine_by_edges", &CornerTrackerSettings::refine_by_edges, "Refine the four corners by intersecting the fitted face edges (when all four are found); otherwise cornerSubPix alone.")
      .def("validate", &CornerTrackerSettings::validate, "\'\' when valid, else \'field: reason\' (the reason setup raises as ValueError)");
  py::class_<CornerTracker>(m, "CornerTracker",
                            "Tracks the four ordered corners of the planning target from frame to frame (grey uint8 images).\n"
                            "Results: (uv (2x4) px, [CornerStatus] x 4); a lost corner is reported, never guessed.")
      .def(py::init<const CornerTrackerSettings&>(), py::arg("settings") = CornerTrackerSettings{})
      .def("initialise",
           [](CornerTracker& t, Arr image, Arr predicted) {
             const cv::Mat img = matView(image, "image");
             const auto p = corners(predicted, "predicted");
             return measurementTuple(t.initialise(img, p));
           },
           py::arg("image"), py::arg("predicted"), "Searches around the predicted pixels (2x4).")
      .def("track", [](CornerTracker& t, Arr image) { return measurementTuple(t.track(matView(image, "image"))); },
           py::arg("image"), "Tracks into the next frame.")
      .def("track_sequence",
           [](CornerTracker& t, Arr images, Arr predicted) {
             if (!py::isinstance<py::array>(images)) throwType("images: expected a uint8 array (N, H, W)");
             py::array a = py::reinterpret_borrow<py::array>(images);
             if (!a.dtype().is(py::dtype::of<std::uint8_t>())) throwType("images: expected dtype uint8, got " + std::string(py::str(a.dtype())));
             if (a.ndim() != 3 || a.shape(0) < 1) throwValue("images: expected shape (N, H, W), got " + shapeText(a));
             if (!(a.flags() & py::array::c_style)) throwValue("images: expected a C-contiguous array");
             const auto p = corners(predicted, "predicted");
             const int n = static_cast<int>(a.shape(0)), h = static_cast<int>(a.shape(1)), w = static_cast<int>(a.shape(2));
             const auto* data = static_cast<const std::uint8_t*>(a.data());
             struct Out {
               std::vector<Eigen::Matrix<double, 2, 4>> uv;
               std::vector<std::array<int, 4>> status;
             };
             auto r = runLongCall<Out>([&](const std::atomic<bool>* interrupt) {
               Out o;
               for (int k = 0; k < n && !interrupt->load(); ++k) {
                 const cv::Mat img(h, w, CV_8UC1, const_cast<std::uint8_t*>(data + static_cast<std::size_t>(k) * h * w));
                 const CornerMeasurement& cm = k == 0 ? t.initialise(img, p) : t.track(img);
                 Eigen::Matrix<double, 2, 4> uv;
                 std::array<int, 4> st{};
                 for (int i = 0; i < 4; ++i) {
                   uv.col(i) = cm.uv[i];
                   st[i] = static_cast<int>(cm.status[i]);
                 }
                 o.uv.push_back(uv);
                 o.status.push_back(st);
               }
               return o;
             });
             const py::ssize_t done = static_cast<py::ssize_t>(r.value.uv.size());
             py::array_t<double> uv({done, py::ssize_t(2), py::ssize_t(4)});
             py::array_t<std::int32_t> st({done, py::ssize_t(4)});
             auto wuv = uv.mutable_unchecked<3>();
             auto wst = st.mutable_unchecked<2>();
             for (py::ssize_t k = 0; k < done; ++k)
               for (int i = 0; i < 4; ++i) {
                 wuv(k, 0, i) = r.value.uv[k](0, i);
                 wuv(k, 1, i) = r.value.uv[k](1, i);
                 wst(k, i) = r.value.status[k][i];
               }
             py::tuple res = py::make_tuple(uv, st);
             if (r.interrupted) raiseInterrupted(*r.signal_error, res);
             return res;
           },
           py::arg("images"), py::arg("predicted"),
           "Initialises on images[0] around `predicted` (2x4 px) and tracks through the sequence (N, H, W) uint8,\n"
           "without the GIL: (uv (N, 2, 4) px, status (N, 4) int, CornerStatus values). Ctrl-C stops between\n"
           "frames and raises vservo.Interrupted (.result: the frames done).");

  py::class_<CornerExtractor, FeatureExtractor>(m, "CornerExtractor",
                                                "The corner tracker as the loop's FeatureExtractor (4 points, normalised with `model`).")
      .def(py::init<const CornerTrackerSettings&, const CameraIntrinsics&>(), py::arg("settings"), py::arg("model"))
      .def("reinitialise", [](CornerExtractor& e, Arr uv) { e.reinitialise(readMatrix(uv, "predicted_uv", 2, 4)); },
           py::arg("predicted_uv"), "the next extract() searches again around these pixels (2x4, px)");

  py::class_<MovingEdgeSettings>(m, "MovingEdgeSettings", "Moving-edge tracking of straight edges (vision/edge_tracker.hpp).")
      .def(py::init<>())
      .def_readwrite("sample_step_px", &MovingEdgeSettings::sample_step_px, "spacing of the search points along the edge")
      .def_readwrite("search_range_px", &MovingEdgeSettings::search_range_px, "half-length of the search along the normal")
      .def_readwrite("min_points", &MovingEdgeSettings::min_points, "fewer inliers: the edge is lost")
      .def("validate", &MovingEdgeSettings::validate, "\'\' when valid, else \'field: reason\' (the reason setup raises as ValueError)");
  py::class_<TrackedEdge>(m, "TrackedEdge", "A straight edge: line (a, b, c) with (a, b) unit, object on the negative side.")
      .def(py::init([](Arr line, Arr p0, Arr p1, double polarity) {
             TrackedEdge e;
             e.line = readFixed<3, 1>(line, "line");
             e.p0 = readFixed<2, 1>(p0, "p0");
             e.p1 = readFixed<2, 1>(p1, "p1");
             e.polarity = polarity;
             return e;
           }),
           py::arg("line"), py::arg("p0"), py::arg("p1"), py::arg("polarity") = -1.0)
      .def_readonly("line", &TrackedEdge::line, "(a, b, c), (a, b) unit, object on the negative side")
      .def_readonly("p0", &TrackedEdge::p0, "extent of the edge along the line (pixels)")
      .def_readonly("p1", &TrackedEdge::p1, "other end of the edge's extent along the line, px")
      .def_readonly("polarity", &TrackedEdge::polarity, "sign of dI/dt along +normal at the edge")
      .def_readonly("inliers", &TrackedEdge::inliers, "edge points kept by the robust fit")
      .def_readonly("rms_px", &TrackedEdge::rms_px, "RMS distance of the inliers to the line")
      .def_readonly("angle_std_rad", &TrackedEdge::angle_std_rad, "1-sigma uncertainty of the direction")
      .def_readonly("offset_std_px", &TrackedEdge::offset_std_px, "1-sigma uncertainty of the position at the centre")
      .def_readonly("status", &TrackedEdge::status, "EdgeStatus: Ok or Lost");
  m.def("track_edge",
        [](Arr image, const TrackedEdge& predicted, const MovingEdgeSettings& s) {
          const EdgeImage img(matView(image, "image"));
          TrackedEdge out;
          trackEdge(img, predicted, s, out);
          return out;
        },
        py::arg("image"), py::arg("predicted"), py::arg("settings") = MovingEdgeSettings{},
        "Tracks one edge from its prediction (line, extent, polarity) in the grey uint8 image.");
  m.def("initialise_edge",
        [](Arr image, const TrackedEdge& coarse, const MovingEdgeSettings& s) {
          const cv::Mat mat = matView(image, "image");
          const EdgeImage img(mat);
          TrackedEdge out;
          initialiseEdge(img, detectSegments(mat), coarse, s, out);
          return out;
        },
        py::arg("image"), py::arg("coarse"), py::arg("settings") = MovingEdgeSettings{},
        "Initialises an edge near a coarse prediction (OpenCV's LSD, then moving-edge refinement).");
}

}  // namespace vservo::python
