// python/src/bind_real_images.cpp - real cameras and real images from Python: the image, video and
// V4L2 sources (vision/image_sources.hpp), camera calibration from pattern images
// (vision/calibration.hpp), hand-eye calibration (vision/hand_eye.hpp), and the line, dot, corner
// and AprilTag trackers (vision/trackers.hpp).
//
// Frames and units as in the C++ headers: image pixels (u right, v down, distorted: where the
// camera sees them) for every measured point, lines in ideal (undistorted) pixels, poses aMb as
// 4x4 matrices in metres. Images are numpy uint8 (H, W) grey arrays, C-contiguous, read without a
// copy during the call (the trackers copy what they keep).
#include <string>
#include <vector>

#include "common.hpp"
#include "images.hpp"
#include "enums.hpp"
#include "vservo/core/format.hpp"
#include "vservo/vision/calibration.hpp"
#include "vservo/vision/hand_eye.hpp"
#include "vservo/vision/image_sources.hpp"
#include "vservo/vision/threaded_camera.hpp"
#include "vservo/vision/trackers.hpp"

namespace vservo::python {

namespace {

/// A list of 4x4 poses, each checked (the message names the list and the index).
std::vector<Pose> readPoses(py::handle obj, const char* name) {
  if (py::isinstance<py::array>(obj)) {
    py::array a = py::reinterpret_borrow<py::array>(obj);
    if (a.ndim() != 3 || a.shape(1) != 4 || a.shape(2) != 4)
      throwValue(std::string(name) + ": expected a list of 4x4 poses or an array (N, 4, 4), got " + shapeText(a));
  } else if (!py::isinstance<py::sequence>(obj) || py::isinstance<py::str>(obj)) {
    throwType(std::string(name) + ": expected a list of 4x4 poses");
  }
  std::vector<Pose> out;
  const py::sequence seq = py::reinterpret_borrow<py::sequence>(obj);
  for (std::size_t i = 0; i < seq.size(); ++i) {
    const std::string item = std::string(name) + "[" + std::to_string(i) + "]";
    out.push_back(readPose(seq[i], item.c_str()));
  }
  return out;
}

Eigen::MatrixXd pointsMatrix(const std::vector<Vector2d>& uv) {
  Eigen::MatrixXd out(2, static_cast<Eigen::Index>(uv.size()));
  for (std::size_t i = 0; i < uv.size(); ++i) out.col(static_cast<Eigen::Index>(i)) = uv[i];
  return out;
}

/// One frame from a source: (FrameStatus, Frame). A Frame is filled only when New.
py::tuple grabNext(CameraSource& src) {
  Frame frame;
  FrameStatus st;
  {
    py::gil_scoped_release release;
    st = src.grab(FrameRequest{}, frame);
  }
  return py::make_tuple(st, frame);
}

}  // namespace

void bindRealImages(py::module_& m) {
  // ---------------------------------------------------------------- image sources
  py::enum_<ImageColour>(m, "ImageColour", "Colour of the frames an image source delivers: Grey (1 channel) or Bgr (3).")
      .value("Grey", ImageColour::Grey)
      .value("Bgr", ImageColour::Bgr);
  py::class_<ImageSourceSettings>(m, "ImageSourceSettings", "How an image source reads and stamps its frames (vision/image_sources.hpp).")
      .def(py::init<>())
      .def_readwrite("colour", &ImageSourceSettings::colour, "ImageColour.Grey or ImageColour.Bgr")
      .def_readwrite("fps", &ImageSourceSettings::fps, "> 0: frame k at k / fps s; 0: the source's own time stamps")
      .def_readwrite("width", &ImageSourceSettings::width, "expected frame width, px (0: the first good frame's)")
      .def_readwrite("height", &ImageSourceSettings::height, "expected frame height, px (0: the first good frame's)")
      .def_readwrite("first", &ImageSourceSettings::first, "printf pattern: the first index")
      .def_readwrite("step", &ImageSourceSettings::step, "deliver every step-th frame (>= 1)")
      .def_readwrite("max_frames", &ImageSourceSettings::max_frames, "stop after this many delivered frames (0: all)")
      .def("validate", &ImageSourceSettings::validate, "'' when valid, else 'field: reason'");

  auto sourceDoc = "grab_next() -> (FrameStatus, Frame): New (the frame's image, index and capture_time_s set), Failed\n"
                   "(a missing, unreadable or wrong-size frame: last_error says why; the source goes on) or Ended.\n"
                   "Also a CameraSource for the ServoLoop. vservo.frames(source) iterates over the New frames.";
  py::class_<ImageFileSource, CameraSource>(m, "ImageFileSource",
                                            (std::string("Image files in order: a printf pattern ('image.%04d.pgm') or a folder (natural order).\n") +
                                             sourceDoc).c_str())
      .def(py::init<const std::string&, const ImageSourceSettings&>(), py::arg("pattern_or_folder"),
           py::arg("settings") = ImageSourceSettings{},
           "ValueError naming the path when the pattern matches no file, the folder holds no image, or the settings are bad.")
      .def("grab_next", [](ImageFileSource& s) { return grabNext(s); }, "(FrameStatus, Frame) of the next file")
      .def_property_readonly("files", &ImageFileSource::files, "the files in order")
      .def_property_readonly("last_error", &ImageFileSource::lastError, "why the last Failed frame failed")
      .def_property_readonly("current_file", &ImageFileSource::currentFile, "the file of the last delivered or failed frame");
  py::class_<VideoFileSource, CameraSource>(m, "VideoFileSource",
                                            (std::string("A video file (OpenCV VideoCapture, FFmpeg back end).\n") + sourceDoc).c_str())
      .def(py::init<const std::string&, const ImageSourceSettings&>(), py::arg("path"), py::arg("settings") = ImageSourceSettings{},
           "ValueError naming the file when it cannot be opened as a video.")
      .def("grab_next", [](VideoFileSource& s) { return grabNext(s); }, "(FrameStatus, Frame) of the next decoded frame")
      .def_property_readonly("file_fps", &VideoFileSource::fileFps, "the container's frame rate, frames/s")
      .def_property_readonly("frame_count", &VideoFileSource::frameCount, "as the container says (-1: unknown)")
      .def_property_readonly("last_error", &VideoFileSource::lastError, "why the last Failed frame failed");
  py::class_<LiveCameraSource, CameraSource>(m, "LiveCameraSource",
                                             (std::string("A live V4L2 camera ('/dev/video0' or its number); frames stamped with the\n"
                                                          "monotonic clock. grab_next() waits for the driver's next frame.\n") +
                                              sourceDoc).c_str())
      .def(py::init<const std::string&, const ImageSourceSettings&>(), py::arg("device"), py::arg("settings") = ImageSourceSettings{},
           "ValueError with the reason when there is no such device or it cannot be opened.")
      .def("grab_next", [](LiveCameraSource& s) { return grabNext(s); }, "(FrameStatus, Frame) of the driver's next frame")
      .def_property_readonly("last_error", &LiveCameraSource::lastError, "why the last Failed frame failed");
  py::class_<ThreadedCamera, CameraSource>(m, "ThreadedCamera",
                                            "A source read on its own thread at fps (frames/s): grab() never waits, it returns the newest\n"
                                            "frame the loop has not taken (New), NoFrame when none is new, Failed once after a failed\n"
                                            "capture; never Ended. For a LiveCameraSource in the wall-clock ServoLoop.")
      .def(py::init([](py::object obj, double fps, double delay_s) {
             // The capture thread must never need the GIL: ~ThreadedCamera joins it, and Python
             // destroys the object holding the GIL. So only vservo's own (C++) sources.
             const py::detail::type_info* ti = py::detail::get_type_info(Py_TYPE(obj.ptr()));
             if (!py::isinstance<CameraSource>(obj) || ti == nullptr || ti->type != Py_TYPE(obj.ptr()))
               throwType("source: expected one of vservo's sources (ImageFileSource, VideoFileSource, LiveCameraSource, "
                         "PointCamera), got " + std::string(py::str(py::type::of(obj).attr("__name__"))) +
                         " (a CameraSource written in Python runs in the ServoLoop directly)");
             CameraSource* src = obj.cast<CameraSource*>();
             CameraSource& source = *src;
             return std::make_unique<ThreadedCamera>(
                 [src](Frame& frame) { return src->grab(FrameRequest{}, frame) == FrameStatus::New; }, fps, delay_s,
                 std::string(source.name()));
           }),
           py::arg("source"), py::arg("fps"), py::arg("delay_s") = 0.0, py::keep_alive<1, 2>(),
           "Captures from `source` (any CameraSource; a New frame is a capture, anything else a failed one)\n"
           "every 1/fps s, each frame published delay_s after its capture. ValueError unless fps > 0, delay_s >= 0.")
      .def("start", &ThreadedCamera::start, "starts the capture thread (idempotent)")
      .def("stop", &ThreadedCamera::stop, py::call_guard<py::gil_scoped_release>(), "stops and joins it (idempotent)")
      .def("grab_next", [](ThreadedCamera& s) { return grabNext(s); }, "(FrameStatus, Frame): the newest frame not taken yet")
      .def_property_readonly("captured", &ThreadedCamera::captured, "frames captured so far")
      .def_property_readonly("dropped", &ThreadedCamera::dropped, "frames replaced by a newer one before they were taken");
  m.def("open_image_source", &openImageSource, py::arg("what"), py::arg("settings") = ImageSourceSettings{},
        "The source for a name: a folder or a printf pattern (image files), '/dev/video*' or 'v4l2:N' (a live\n"
        "camera), else a video file. ValueError as the constructors.");
  m.def("natural_sort", [](std::vector<std::string> names) {
          naturalSort(names);
          return names;
        },
        py::arg("names"), "The names in natural order (digit runs compared as numbers: 'img2' before 'img10').");

  // ---------------------------------------------------------------- camera calibration
  bindEnum<CalibrationPattern>(m, "CalibrationPattern", "The planar calibration pattern.",
                               {{"Chessboard", CalibrationPattern::Chessboard},
                                {"SymmetricCircles", CalibrationPattern::SymmetricCircles},
                                {"AsymmetricCircles", CalibrationPattern::AsymmetricCircles}});
  py::class_<CalibrationSettings>(m, "CalibrationSettings",
                                  "The pattern and what is estimated (vision/calibration.hpp). Pattern frame o: its plane z = 0,\n"
                                  "x along its columns, y along its rows, metres.")
      .def(py::init<>())
      .def_readwrite("pattern", &CalibrationSettings::pattern, "CalibrationPattern")
      .def_readwrite("columns", &CalibrationSettings::columns, "inner corners (chessboard) or circles per row")
      .def_readwrite("rows", &CalibrationSettings::rows, "inner corners or circles per column")
      .def_readwrite("spacing_m", &CalibrationSettings::spacing_m, "square side, or circle spacing centre to centre, m")
      .def_readwrite("radial_terms", &CalibrationSettings::radial_terms, "1 (k1), 2 (+ k2) or 3 (+ k3)")
      .def_readwrite("tangential", &CalibrationSettings::tangential, "estimate p1, p2")
      .def_readwrite("fix_aspect_ratio", &CalibrationSettings::fix_aspect_ratio, "fx = fy")
      .def_readwrite("min_views", &CalibrationSettings::min_views, "fewer usable views: refused")
      .def_readwrite("skip_unusable", &CalibrationSettings::skip_unusable,
                     "list images without the pattern as unused instead of refusing them")
      .def_readwrite("max_focal_std_fraction", &CalibrationSettings::max_focal_std_fraction,
                     "refused when the focal length's 1-sigma exceeds this fraction of it")
      .def_readwrite("subpix_half_window", &CalibrationSettings::subpix_half_window, "chessboard cornerSubPix half window, px")
      .def("validate", &CalibrationSettings::validate, "'' when valid, else 'field: reason'");
  py::class_<CalibrationView>(m, "CalibrationView", "One view of the pattern: its detected points and pose.")
      .def(py::init([](const std::string& file, Arr uv) {
             CalibrationView v;
             v.file = file;
             const Eigen::MatrixXd p = readMatrix(uv, "uv", 2, -1);
             for (Eigen::Index i = 0; i < p.cols(); ++i) v.uv.push_back(p.col(i));
             return v;
           }),
           py::arg("file"), py::arg("uv"), "A view for calibrate_from_points: a name for messages, the points (2 x n image px).")
      .def_readonly("file", &CalibrationView::file, "the image (or the name given)")
      .def_readonly("used", &CalibrationView::used, "part of the calibration")
      .def_readonly("reason", &CalibrationView::reason, "why it was not used")
      .def_property_readonly("uv", [](const CalibrationView& v) { return pointsMatrix(v.uv); },
                             "the detected points, 2 x n image px, in the pattern's order")
      .def_property_readonly("cMo", [](const CalibrationView& v) { return poseMatrix(v.cMo); }, "the pattern in the camera, 4x4 (m)")
      .def_readonly("rms_px", &CalibrationView::rms_px, "this view's reprojection RMS, px")
      .def_readonly("max_px", &CalibrationView::max_px, "this view's largest reprojection error, px");
  py::class_<CalibrationResult>(m, "CalibrationResult", "Intrinsics with distortion, reprojection errors, 1-sigma of each parameter.")
      .def_readonly("camera", &CalibrationResult::camera, "CameraIntrinsics with its LensDistortion")
      .def_readonly("rms_px", &CalibrationResult::rms_px, "RMS over every point of every used view, px")
      .def_readonly("views", &CalibrationResult::views, "CalibrationView per image, in the given order")
      .def_readonly("used_views", &CalibrationResult::used_views, "how many views were used")
      .def_property_readonly("std_dev",
                             [](const CalibrationResult& r) {
                               py::dict d;
                               for (std::size_t i = 0; i < r.std_dev.size(); ++i) d[CalibrationResult::kParameterNames[i]] = r.std_dev[i];
                               return d;
                             },
                             "1-sigma of each parameter: {'fx_px', 'fy_px', 'u0_px', 'v0_px', 'k1', 'k2', 'p1', 'p2', 'k3'} (0: fixed)");
  m.def("detect_pattern",
        [](Arr image, const CalibrationSettings& s) {
          const cv::Mat grey = matView(image, "image");
          std::vector<Vector2d> uv;
          bool found;
          {
            py::gil_scoped_release release;
            found = detectPattern(grey, s, uv);
          }
          return py::make_tuple(found, pointsMatrix(uv));
        },
        py::arg("image"), py::arg("settings"),
        "Detects the pattern in a grey uint8 image: (found, uv 2 x n image px in the pattern's order).");
  m.def("pattern_points",
        [](const CalibrationSettings& s) {
          const std::vector<Vector3d> P = patternPoints(s);
          Eigen::MatrixXd out(3, static_cast<Eigen::Index>(P.size()));
          for (std::size_t i = 0; i < P.size(); ++i) out.col(static_cast<Eigen::Index>(i)) = P[i];
          return out;
        },
        py::arg("settings"), "The pattern's points in its own frame o (3 x n, m), in detection order.");
  m.def("calibrate_from_images", &calibrateFromImages, py::arg("files"), py::arg("settings"),
        py::call_guard<py::gil_scoped_release>(),
        "Calibrates from image files (read as grey), without the GIL. ValueError naming the image for an\n"
        "unreadable image, different sizes, no pattern (unless skip_unusable), the same view twice, too few\n"
        "views, or views that cannot determine the focal length.");
  m.def("calibrate_from_points", &calibrateFromPoints, py::arg("views"), py::arg("width"), py::arg("height"), py::arg("settings"),
        py::call_guard<py::gil_scoped_release>(),
        "Calibrates from detected points (CalibrationView(file, uv) per view), image size width x height px.");

  // ---------------------------------------------------------------- hand-eye
  bindEnum<HandEyeMethod>(m, "HandEyeMethod", "OpenCV's hand-eye methods.",
                          {{"Tsai", HandEyeMethod::Tsai},
                           {"Park", HandEyeMethod::Park},
                           {"Horaud", HandEyeMethod::Horaud},
                           {"Andreff", HandEyeMethod::Andreff},
                           {"Daniilidis", HandEyeMethod::Daniilidis}});
  py::class_<HandEyeResult>(m, "HandEyeResult",
                            "eMc (camera in the flange) and the residuals: each station's estimate of the fixed target,\n"
                            "bMo_i = bMe_i eMc cMo_i, against their mean (deg, m).")
      .def_property_readonly("eMc", [](const HandEyeResult& r) { return poseMatrix(r.eMc); }, "the camera in the flange, 4x4 (m)")
      .def_property_readonly("bMo", [](const HandEyeResult& r) { return poseMatrix(r.bMo); }, "the mean estimate of the target, 4x4 (m)")
      .def_readonly("rotation_rms_deg", &HandEyeResult::rotation_rms_deg, "deg")
      .def_readonly("rotation_max_deg", &HandEyeResult::rotation_max_deg, "deg")
      .def_readonly("translation_rms_m", &HandEyeResult::translation_rms_m, "m")
      .def_readonly("translation_max_m", &HandEyeResult::translation_max_m, "m")
      .def_property_readonly("rotation_deg", [](const HandEyeResult& r) { return r.rotation_deg; }, "per station, deg")
      .def_property_readonly("translation_m", [](const HandEyeResult& r) { return r.translation_m; }, "per station, m");
  m.def("calibrate_hand_eye",
        [](Arr bMe, Arr cMo, HandEyeMethod method) {
          const std::vector<Pose> b = readPoses(bMe, "bMe"), c = readPoses(cMo, "cMo");
          py::gil_scoped_release release;
          return calibrateHandEye(b, c, method);
        },
        py::arg("bMe"), py::arg("cMo"), py::arg("method") = HandEyeMethod::Tsai,
        "eMc of an eye-in-hand camera from stations: bMe[i] (flange in the base, from forward kinematics) and\n"
        "cMo[i] (target in the camera), lists of 4x4 poses (m). ValueError with fewer than 3 stations, different\n"
        "counts, a bad pose (naming its index), or rotations all about one axis.");
  m.def("hand_eye_residuals",
        [](Arr bMe, Arr cMo, Arr eMc) {
          return handEyeResiduals(readPoses(bMe, "bMe"), readPoses(cMo, "cMo"), readPose(eMc, "eMc"));
        },
        py::arg("bMe"), py::arg("cMo"), py::arg("eMc"), "The residuals of a given eMc on the stations (HandEyeResult).");

  // ---------------------------------------------------------------- trackers
  py::class_<LineTrackerSettings>(m, "LineTrackerSettings", "The straight-edge tracker (vision/trackers.hpp).")
      .def(py::init<>())
      .def_readwrite("edge", &LineTrackerSettings::edge, "MovingEdgeSettings: the moving-edge search and fit")
      .def_readwrite("wide_search_factor", &LineTrackerSettings::wide_search_factor, "the search range of the second try (after a miss)")
      .def_readwrite("reinit_distance_px", &LineTrackerSettings::reinit_distance_px, "LSD segments this close to the last line re-initialise it")
      .def_readwrite("reinit_angle_deg", &LineTrackerSettings::reinit_angle_deg, "and this close in direction, deg")
      .def_readwrite("min_inlier_fraction", &LineTrackerSettings::min_inlier_fraction,
                     "a found line needs inliers at this fraction of its sample positions inside the image")
      .def("validate", &LineTrackerSettings::validate, "'' when valid, else 'field: reason'");
  py::class_<LineTracker>(m, "LineTracker",
                          "A straight edge between two pixels given in the first frame. The line is in ideal pixels\n"
                          "a u + b v + c = 0, (a, b) unit, the brighter side negative; a lost frame is NotFound, never a guess.")
      .def(py::init<const LineTrackerSettings&, const CameraIntrinsics&>(), py::arg("settings"), py::arg("camera"),
           "ValueError on bad settings or an invalid camera.")
      .def("initialise",
           [](LineTracker& t, Arr image, Arr a, Arr b) {
             const cv::Mat g = matView(image, "image");
             const Vector2d pa = readFixed<2, 1>(a, "a"), pb = readFixed<2, 1>(b, "b");
             py::gil_scoped_release release;
             return t.initialise(g, pa, pb);
           },
           py::arg("image"), py::arg("a"), py::arg("b"), "a, b: two image pixels on the edge (the extent). False: no edge found.")
      .def("track",
           [](LineTracker& t, Arr image) {
             const cv::Mat g = matView(image, "image");
             py::gil_scoped_release release;
             return t.track(g);
           },
           py::arg("image"), "The next frame. False when the edge is lost in this frame (status NotFound).")
      .def_property_readonly("status", &LineTracker::status, "FeatureStatus")
      .def_property_readonly("edge", &LineTracker::edge, "TrackedEdge (ideal pixels; a copy)")
      .def("end_image", &LineTracker::endImage, py::arg("k"), "end k (0 or 1) of the extent, image px (2,)")
      .def_property_readonly("reinitialisations", &LineTracker::reinitialisations, "how many times the detector path found it again")
      .def_property_readonly("lost_frames", &LineTracker::lostFrames, "frames where it was not found");

  py::class_<DotTrackerSettings>(m, "DotTrackerSettings", "The dot (blob) tracker (vision/trackers.hpp).")
      .def(py::init<>())
      .def_readwrite("init_window_px", &DotTrackerSettings::init_window_px, "window searched at initialisation, px")
      .def_readwrite("min_area_px", &DotTrackerSettings::min_area_px, "smaller blobs are noise, px^2")
      .def_readwrite("max_area_px", &DotTrackerSettings::max_area_px, "px^2")
      .def_readwrite("size_precision", &DotTrackerSettings::size_precision, "area ratio to the last frame within [p, 1/p]")
      .def_readwrite("reinit_window_factor", &DotTrackerSettings::reinit_window_factor, "re-initialisation window, in dot sizes")
      .def_readwrite("min_contrast_grey", &DotTrackerSettings::min_contrast_grey, "inside vs surrounding ring, grey levels")
      .def("validate", &DotTrackerSettings::validate, "'' when valid, else 'field: reason'");
  py::class_<DotTracker>(m, "DotTracker",
                         "One dot: centroid (image px) and second-order central moments (px^2), its 1-sigma centroid\n"
                         "uncertainty sqrt(P / 24) r / A. A lost frame is NotFound.")
      .def(py::init<const DotTrackerSettings&, const CameraIntrinsics&>(), py::arg("settings"), py::arg("camera"),
           "ValueError on bad settings or an invalid camera.")
      .def("initialise",
           [](DotTracker& t, Arr image, Arr seed) {
             const cv::Mat g = matView(image, "image");
             const Vector2d p = readFixed<2, 1>(seed, "seed");
             py::gil_scoped_release release;
             return t.initialise(g, p);
           },
           py::arg("image"), py::arg("seed"), "seed: a pixel inside the dot. False: no dot there.")
      .def("track",
           [](DotTracker& t, Arr image) {
             const cv::Mat g = matView(image, "image");
             py::gil_scoped_release release;
             return t.track(g);
           },
           py::arg("image"), "The next frame. False when the dot is lost in this frame.")
      .def_property_readonly("status", &DotTracker::status, "FeatureStatus")
      .def_property_readonly("centroid", &DotTracker::centroid, "image px (2,)")
      .def_property_readonly("normalized", &DotTracker::normalized, "undistorted normalised (2,) through the camera's lens")
      .def_property_readonly("area", &DotTracker::area, "m00, px^2")
      .def_property_readonly("mu20", &DotTracker::mu20, "central moment, px^2")
      .def_property_readonly("mu11", &DotTracker::mu11, "central moment, px^2")
      .def_property_readonly("mu02", &DotTracker::mu02, "central moment, px^2")
      .def_property_readonly("sigma_px", &DotTracker::sigmaPx, "1-sigma of the centroid, px")
      .def_property_readonly("bright", &DotTracker::bright, "brighter than its surroundings")
      .def_property_readonly("box", [](const DotTracker& t) {
        const cv::Rect b = t.box();
        return py::make_tuple(b.x, b.y, b.width, b.height);
      }, "bounding box (x, y, width, height), px")
      .def_property_readonly("reinitialisations", &DotTracker::reinitialisations, "re-initialisations")
      .def_property_readonly("lost_frames", &DotTracker::lostFrames, "frames where it was not found");

  py::class_<CornerPointTrackerSettings>(m, "CornerPointTrackerSettings", "The image-corner tracker (vision/trackers.hpp).")
      .def(py::init<>())
      .def_readwrite("subpix_half_window", &CornerPointTrackerSettings::subpix_half_window, "cornerSubPix, px")
      .def_readwrite("flow_window", &CornerPointTrackerSettings::flow_window, "optical-flow window, px")
      .def_readwrite("pyramid_levels", &CornerPointTrackerSettings::pyramid_levels, "optical-flow pyramid levels")
      .def_readwrite("max_flow_error", &CornerPointTrackerSettings::max_flow_error, "calcOpticalFlowPyrLK error bound, grey")
      .def_readwrite("init_radius_px", &CornerPointTrackerSettings::init_radius_px, "the strongest corner this close to the given pixel")
      .def_readwrite("reinit_radius_px", &CornerPointTrackerSettings::reinit_radius_px, "re-initialisation radius, px")
      .def_readwrite("min_quality", &CornerPointTrackerSettings::min_quality, "goodFeaturesToTrack quality level")
      .def("validate", &CornerPointTrackerSettings::validate, "'' when valid, else 'field: reason'");
  py::class_<CornerPointTracker>(m, "CornerPointTracker",
                                 "One image corner: Shi-Tomasi + cornerSubPix, then pyramidal Lucas-Kanade flow. Position in\n"
                                 "image px; sigma_px is a sharpness measure (floored at 0.05 px), not a noise model.")
      .def(py::init<const CornerPointTrackerSettings&, const CameraIntrinsics&>(), py::arg("settings"), py::arg("camera"),
           "ValueError on bad settings or an invalid camera.")
      .def("initialise",
           [](CornerPointTracker& t, Arr image, Arr near) {
             const cv::Mat g = matView(image, "image");
             const Vector2d p = readFixed<2, 1>(near, "near");
             py::gil_scoped_release release;
             return t.initialise(g, p);
           },
           py::arg("image"), py::arg("near"), "near: a pixel close to the corner. False: no corner there.")
      .def("track",
           [](CornerPointTracker& t, Arr image) {
             const cv::Mat g = matView(image, "image");
             py::gil_scoped_release release;
             return t.track(g);
           },
           py::arg("image"), "The next frame. False when the corner is lost in this frame.")
      .def_property_readonly("status", &CornerPointTracker::status, "FeatureStatus")
      .def_property_readonly("position", &CornerPointTracker::position, "image px (2,)")
      .def_property_readonly("sigma_px", &CornerPointTracker::sigmaPx, "px")
      .def_property_readonly("reinitialisations", &CornerPointTracker::reinitialisations, "re-initialisations")
      .def_property_readonly("lost_frames", &CornerPointTracker::lostFrames, "frames where it was not found");

  py::class_<AprilTagSettings>(m, "AprilTagSettings", "libapriltag's detector settings.")
      .def(py::init<>())
      .def_readwrite("family", &AprilTagSettings::family,
                     "16h5, 25h9, 36h10, 36h11, Circle21h7, Circle49h12, Standard41h12, Standard52h13, Custom48h12")
      .def_readwrite("decimate", &AprilTagSettings::decimate, "quad_decimate (1: full resolution, best corners)")
      .def_readwrite("blur", &AprilTagSettings::blur, "quad_sigma")
      .def_readwrite("threads", &AprilTagSettings::threads, "detector threads")
      .def_readwrite("refine_edges", &AprilTagSettings::refine_edges, "refine the quads' edges")
      .def_readwrite("max_hamming", &AprilTagSettings::max_hamming, "detections with more corrected bits are dropped")
      .def("validate", &AprilTagSettings::validate, "'' when valid, else 'field: reason'");
  py::class_<AprilTagDetection>(m, "AprilTagDetection",
                                "One tag: id, four corners (image px, libapriltag's order: counter-clockwise in the image from\n"
                                "the tag's bottom-left), and with a tag size its pose cMo (tag frame: origin at the centre, z into\n"
                                "the tag, corner k at (-s/2,-s/2), (s/2,-s/2), (s/2,s/2), (-s/2,s/2)).")
      .def_readonly("id", &AprilTagDetection::id, "the tag's id")
      .def_property_readonly("corners", [](const AprilTagDetection& d) {
        Eigen::Matrix<double, 2, 4> c;
        for (int k = 0; k < 4; ++k) c.col(k) = d.corners[k];
        return c;
      }, "2 x 4 image px")
      .def_readonly("centre", &AprilTagDetection::centre, "image px (2,)")
      .def_readonly("decision_margin", &AprilTagDetection::decision_margin, "libapriltag's decision margin")
      .def_readonly("hamming", &AprilTagDetection::hamming, "corrected bits")
      .def_readonly("has_pose", &AprilTagDetection::has_pose, "a tag size was given")
      .def_property_readonly("cMo", [](const AprilTagDetection& d) { return poseMatrix(d.cMo); }, "the tag in the camera, 4x4 (m)")
      .def_readonly("pose_rms_px", &AprilTagDetection::pose_rms_px, "reprojection RMS of the pose, px");
  py::class_<AprilTagDetector>(m, "AprilTagDetector", "libapriltag's detector; poses by PnP through the camera's lens.")
      .def(py::init<const AprilTagSettings&, const CameraIntrinsics&>(), py::arg("settings"), py::arg("camera"),
           "ValueError on an unknown family or bad settings.")
      .def("detect",
           [](AprilTagDetector& d, Arr image, double tag_size_m) {
             if (!(tag_size_m >= 0.0)) throwValue("tag_size_m: expected >= 0 (0: no pose), got " + formatNumber(tag_size_m));
             const cv::Mat g = matView(image, "image");
             py::gil_scoped_release release;
             return d.detect(g, tag_size_m);
           },
           py::arg("image"), py::arg("tag_size_m") = 0.0,
           "Every tag in the grey uint8 image (list of AprilTagDetection); with tag_size_m > 0 (the black\n"
           "square's side, m) their poses.");
}

}  // namespace vservo::python
