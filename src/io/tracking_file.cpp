#include "vservo/io/tracking_file.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "scenario_common.hpp"
#include "vservo/core/error.hpp"
#include "vservo/core/files.hpp"
#include "vservo/vision/image_files.hpp"
#include "vservo/vision/pnp.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/io/atomic_file.hpp"
#include "vservo/io/camera_files.hpp"
#include "vservo/vision/opencv_image.hpp"
#include "vservo/core/units.hpp"
#include "vservo/core/format.hpp"
#include "yaml_field.hpp"

namespace fs = std::filesystem;

namespace vservo {

namespace {

Vector2d pixel(const yaml::Field& f) {
  const Vector2d p = f.vec2();
  if (!(std::abs(p.x()) < 1e6 && std::abs(p.y()) < 1e6)) f.fail("a pixel must be within 1e6 px");
  return p;
}

void checkInImage(const yaml::Field& f, const Vector2d& p, const CameraIntrinsics& c) {
  if (p.x() < 0.0 || p.y() < 0.0 || p.x() > c.width - 1 || p.y() > c.height - 1)
    f.fail("(" + yaml::formatNumber(p.x()) + ", " + yaml::formatNumber(p.y()) + ") is outside the " +
           std::to_string(c.width) + " x " + std::to_string(c.height) + " image");
}

}  // namespace

TrackingConfig parseTrackingFile(const std::string& text, const std::string& file) {
  const yaml::Field root = yaml::parseDocument(&file, text);
  if (!root.isMap()) root.fail("a tracking file is a mapping (source, camera, features, ...)");
  root.expectKeys({"source", "camera", "camera_file", "features", "line", "dot", "corner", "apriltag", "output"});
  TrackingConfig c;
  c.file = file;
  // Source.
  {
    const yaml::Field s = root.at("source");
    s.expectKeys({"path", "first", "fps", "step", "max_frames"});
    c.source = s.at("path").text();
    if (c.source.empty()) s.at("path").fail("must not be empty");
    const bool live = c.source.rfind("/dev/video", 0) == 0 || c.source.rfind("v4l2:", 0) == 0;
    if (!live && fs::path(c.source).is_relative()) c.source = (fs::path(file).parent_path() / c.source).string();
    c.source_settings.first = yaml::integerOr(s, "first", 0, 0, 100000000);
    if (const auto f = s.find("fps")) c.source_settings.fps = f->inRange(0.0, 100000.0);
    c.source_settings.step = yaml::integerOr(s, "step", 1, 1, 100000);
    c.source_settings.max_frames = yaml::integerOr(s, "max_frames", 0, 0, 100000000);
  }
  // Camera.
  const bool has_cam = root.has("camera"), has_file = root.has("camera_file");
  if (has_cam == has_file) root.fail("give the camera as a camera: block or as camera_file:, exactly one");
  if (has_cam) {
    const yaml::Field cam = root.at("camera");
    c.camera = yaml::parseCamera(cam);
    const YAML::Mark m = cam.node().Mark();
    c.camera_where = file + ":" + std::to_string(m.line + 1) + ":" + std::to_string(m.column + 1) + ": camera";
  } else {
    const yaml::Field cf = root.at("camera_file");
    fs::path p = cf.text();
    if (p.is_relative()) p = fs::path(file).parent_path() / p;
    // A FIFO would block the reader; a folder or a symbolic link loop is not "missing".
    if (const std::string why = whyNotARegularFile(p); !why.empty())
      cf.fail("'" + p.string() + "': " + (why == "no such file" ? std::string("no such camera file") : why));
    c.camera = loadCameraFile(p, c.camera_where);
    c.camera_where += ": camera (camera_file)";
  }
  // Tracker settings.
  if (const auto l = root.find("line")) {
    l->expectKeys({"search_range_px", "sample_step_px", "min_gradient_grey_per_px", "min_points", "wide_search_factor",
                   "reinit_distance_px"});
    MovingEdgeSettings& m = c.line.edge;
    m.search_range_px = yaml::positiveOr(*l, "search_range_px", m.search_range_px);
    m.sample_step_px = yaml::positiveOr(*l, "sample_step_px", m.sample_step_px);
    m.min_gradient = yaml::positiveOr(*l, "min_gradient_grey_per_px", m.min_gradient);
    m.min_points = static_cast<int>(yaml::integerOr(*l, "min_points", m.min_points, 3, 100000));
    c.line.wide_search_factor = yaml::positiveOr(*l, "wide_search_factor", c.line.wide_search_factor);
    c.line.reinit_distance_px = yaml::positiveOr(*l, "reinit_distance_px", c.line.reinit_distance_px);
    if (const std::string why = c.line.validate(); !why.empty()) yaml::failAtPath(*l, why);
  }
  if (const auto d = root.find("dot")) {
    d->expectKeys({"init_window_px", "min_area_px", "max_area_px", "size_precision", "reinit_window_factor"});
    c.dot.init_window_px = yaml::positiveOr(*d, "init_window_px", c.dot.init_window_px);
    c.dot.min_area_px = yaml::positiveOr(*d, "min_area_px", c.dot.min_area_px);
    c.dot.max_area_px = yaml::positiveOr(*d, "max_area_px", c.dot.max_area_px);
    c.dot.size_precision = yaml::positiveOr(*d, "size_precision", c.dot.size_precision);
    c.dot.reinit_window_factor = yaml::positiveOr(*d, "reinit_window_factor", c.dot.reinit_window_factor);
    if (const std::string why = c.dot.validate(); !why.empty()) yaml::failAtPath(*d, why);
  }
  if (const auto k = root.find("corner")) {
    k->expectKeys({"subpix_half_window_px", "flow_window_px", "pyramid_levels", "init_radius_px", "reinit_radius_px"});
    c.corner.subpix_half_window = static_cast<int>(yaml::integerOr(*k, "subpix_half_window_px", c.corner.subpix_half_window, 2, 30));
    c.corner.flow_window = static_cast<int>(yaml::integerOr(*k, "flow_window_px", c.corner.flow_window, 5, 101));
    c.corner.pyramid_levels = static_cast<int>(yaml::integerOr(*k, "pyramid_levels", c.corner.pyramid_levels, 0, 6));
    c.corner.init_radius_px = yaml::positiveOr(*k, "init_radius_px", c.corner.init_radius_px);
    c.corner.reinit_radius_px = yaml::positiveOr(*k, "reinit_radius_px", c.corner.reinit_radius_px);
    if (const std::string why = c.corner.validate(); !why.empty()) yaml::failAtPath(*k, why);
  }
  if (const auto a = root.find("apriltag")) {
    a->expectKeys({"family", "decimate", "threads", "max_hamming"});
    if (const auto f = a->find("family")) c.apriltag.family = f->text();
    if (const auto f = a->find("decimate")) c.apriltag.decimate = static_cast<float>(f->inRange(1.0, 8.0));
    c.apriltag.threads = static_cast<int>(yaml::integerOr(*a, "threads", c.apriltag.threads, 1, 64));
    c.apriltag.max_hamming = static_cast<int>(yaml::integerOr(*a, "max_hamming", c.apriltag.max_hamming, 0, 2));
    if (const std::string why = c.apriltag.validate(); !why.empty()) yaml::failAtPath(*a, why);
  }
  if (const auto o = root.find("output")) {
    o->expectKeys({"overlay", "overlay_every"});
    if (const auto ov = o->find("overlay")) {
      const std::string v = ov->oneOf({"png", "video", "none"});
      c.overlay = v == "png" ? OverlayKind::Png : v == "video" ? OverlayKind::Video : OverlayKind::None;
    }
    c.overlay_every = yaml::integerOr(*o, "overlay_every", 1, 1, 1000000);
  }
  // Features.
  const yaml::Field fs_ = root.at("features");
  if (!fs_.isSequence() || fs_.size() == 0) fs_.fail("a non-empty list of features");
  if (fs_.size() > 1000) fs_.fail("at most 1000 features");
  for (std::size_t i = 0; i < fs_.size(); ++i) {
    const yaml::Field f = fs_[i];
    if (!f.isMap()) f.fail("a feature is a mapping {name, type, ...}");
    TrackedFeatureSpec t;
    t.path = f.path();
    const std::string type = f.at("type").oneOf({"line", "rod", "dot", "corner", "tag"});
    t.name = f.has("name") ? f.at("name").text() : type + std::to_string(i + 1);
    if (t.name.empty() || t.name.find_first_of(",\"\n\r") != std::string::npos)
      f.at("name").fail("a name without commas, quotes or line breaks, not empty");
    for (const auto& other : c.features)
      if (other.name == t.name) f.at("name").fail("'" + t.name + "' names two features");
    if (type == "line") {
      f.expectKeys({"name", "type", "points_px"});
      t.kind = TrackedKind::Line;
      const yaml::Field p = f.at("points_px");
      if (!p.isSequence() || p.size() != 2) p.fail("two pixels [[u, v], [u, v]] on the edge");
      for (std::size_t k = 0; k < 2; ++k) {
        t.points.push_back(pixel(p[k]));
        checkInImage(p[k], t.points.back(), c.camera);
      }
      if ((t.points[1] - t.points[0]).norm() < 30.0) p.fail("the two points must be at least 30 px apart");
    } else if (type == "rod") {
      f.expectKeys({"name", "type", "edges_px"});
      t.kind = TrackedKind::Rod;
      const yaml::Field e = f.at("edges_px");
      if (!e.isSequence() || e.size() != 2) e.fail("two edges, each two pixels: [[[u, v], [u, v]], [[u, v], [u, v]]]");
      for (std::size_t j = 0; j < 2; ++j) {
        const yaml::Field ej = e[j];
        if (!ej.isSequence() || ej.size() != 2) ej.fail("two pixels [[u, v], [u, v]] on the edge");
        for (std::size_t k = 0; k < 2; ++k) {
          t.points.push_back(pixel(ej[k]));
          checkInImage(ej[k], t.points.back(), c.camera);
        }
        if ((t.points[2 * j + 1] - t.points[2 * j]).norm() < 30.0) ej.fail("the two points must be at least 30 px apart");
      }
    } else if (type == "dot" || type == "corner") {
      f.expectKeys({"name", "type", "at_px"});
      t.kind = type == "dot" ? TrackedKind::Dot : TrackedKind::Corner;
      t.points.push_back(pixel(f.at("at_px")));
      checkInImage(f.at("at_px"), t.points.back(), c.camera);
    } else {
      f.expectKeys({"name", "type", "id", "size_mm"});
      t.kind = TrackedKind::Tag;
      t.tag_id = static_cast<int>(f.at("id").integerInRange(0, 100000));
      if (const auto s = f.find("size_mm")) t.tag_size_m = s->positiveAtMost(10000.0) * 1e-3;
      for (const auto& other : c.features)
        if (other.kind == TrackedKind::Tag && other.tag_id == t.tag_id) f.at("id").fail("tag " + std::to_string(t.tag_id) + " is listed twice");
    }
    c.features.push_back(std::move(t));
  }
  if (const std::string why = c.source_settings.validate(); !why.empty()) yaml::failAtPath(root.at("source"), why);
  return c;
}

TrackingConfig loadTrackingFile(const fs::path& file) {
  std::error_code ec;
  if (!fs::exists(file, ec)) throw ScenarioError(file.string(), 0, 0, "", "no such file");
  if (!fs::is_regular_file(file, ec)) throw ScenarioError(file.string(), 0, 0, "", "is not a regular file");
  if (fs::file_size(file, ec) > (4u << 20))
    throw ScenarioError(file.string(), 0, 0, "", "is too large for a tracking file (at most 4 MiB)");
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ScenarioError(file.string(), 0, 0, "", "cannot be opened for reading");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parseTrackingFile(ss.str(), file.string());
}

// ------------------------------------------------------------------ the run

namespace {

std::string kindName(TrackedKind k) {
  switch (k) {
    case TrackedKind::Line: return "line";
    case TrackedKind::Rod: return "rod";
    case TrackedKind::Dot: return "dot";
    case TrackedKind::Corner: return "corner";
    case TrackedKind::Tag: return "tag";
  }
  return "dot";
}

struct Live {
  const TrackedFeatureSpec* spec = nullptr;
  std::vector<LineTracker> lines;
  std::optional<DotTracker> dot;
  std::optional<CornerPointTracker> corner;
  std::optional<AprilTagDetection> tag;
  bool tag_seen = false;
  long measured = 0, losses = 0, reinit = 0;
  bool was_ok = true;
};

std::string csvNumber(double v) { return std::isfinite(v) ? formatNumber(v, 10) : "nan"; }

struct Row {
  std::string* csv;
  long frame;
  double t;
  void add(const std::string& feature, const std::string& type, int part, const Vector2d& uv, const Vector2d& xy,
           const Vector3d& line, FeatureStatus st, double sigma, const double* moments = nullptr,
           const Pose* cMo = nullptr) {
    std::string& s = *csv;
    s += std::to_string(frame) + "," + csvNumber(t) + "," + feature + "," + type + "," + std::to_string(part) + ",";
    s += csvNumber(uv.x()) + "," + csvNumber(uv.y()) + "," + csvNumber(xy.x()) + "," + csvNumber(xy.y()) + ",";
    s += csvNumber(line.x()) + "," + csvNumber(line.y()) + "," + csvNumber(line.z()) + ",";
    s += std::string(toString(st)) + "," + csvNumber(sigma) + ",";
    for (int k = 0; k < 4; ++k) s += (moments ? csvNumber(moments[k]) : std::string("nan")) + ",";
    if (cMo) {
      const Vector3d tu = logSO3(cMo->linear());
      s += csvNumber(cMo->translation().x()) + "," + csvNumber(cMo->translation().y()) + "," + csvNumber(cMo->translation().z()) + ",";
      s += csvNumber(tu.x()) + "," + csvNumber(tu.y()) + "," + csvNumber(tu.z());
    } else {
      s += "nan,nan,nan,nan,nan,nan";
    }
    s += "\n";
  }
};

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(std::ceil(p * static_cast<double>(v.size())) - 1));
  return v[k];
}

}  // namespace

TrackingResult runTracking(const TrackingConfig& cfg, const fs::path& out, const std::atomic<bool>* interrupt,
                           const std::function<void(const TrackingProgress&)>& progress) {
  ImageSourceSettings ss = cfg.source_settings;
  ss.colour = ImageColour::Grey;
  // The size is fixed by the first frame and compared with the camera's below, so that a camera
  // of another size is named as the mistake (not "the sequence's frames").
  ss.width = 0;
  ss.height = 0;
  std::unique_ptr<CameraSource> source = openImageSource(cfg.source, ss);
  long total = -1;
  if (auto* files = dynamic_cast<ImageFileSource*>(source.get()))
    total = static_cast<long>((files->files().size() + static_cast<std::size_t>(ss.step) - 1) / static_cast<std::size_t>(ss.step));
  else if (auto* video = dynamic_cast<VideoFileSource*>(source.get()))
    total = video->frameCount() > 0 ? (video->frameCount() + ss.step - 1) / ss.step : -1;
  if (ss.max_frames > 0 && (total < 0 || total > ss.max_frames)) total = ss.max_frames;
  auto lastError = [&]() -> std::string {
    if (auto* f = dynamic_cast<ImageFileSource*>(source.get())) return f->lastError();
    if (auto* v = dynamic_cast<VideoFileSource*>(source.get())) return v->lastError();
    if (auto* l = dynamic_cast<LiveCameraSource*>(source.get())) return l->lastError();
    return {};
  };
  auto frameName = [&](const Frame& f) -> std::string {
    if (auto* files = dynamic_cast<ImageFileSource*>(source.get())) return fs::path(files->currentFile()).filename().string();
    return "frame " + std::to_string(f.index);
  };

  // The first frame: every feature must be found in it.
  Frame frame;
  FrameStatus st = source->grab({}, frame);
  if (st != FrameStatus::New) {
    const std::string why = st == FrameStatus::Failed ? lastError() : std::string("the source has no frame");
    throw InvalidArgument(cfg.file + ": source: the first frame cannot be used: " + why);
  }
  if (frame.image.width != cfg.camera.width || frame.image.height != cfg.camera.height)
    throw InvalidArgument((cfg.camera_where.empty() ? cfg.file + ": camera" : cfg.camera_where) + ": is " +
                          std::to_string(cfg.camera.width) + " x " + std::to_string(cfg.camera.height) +
                          " px, but the images are " + std::to_string(frame.image.width) + " x " +
                          std::to_string(frame.image.height) + " px (first frame: " + frameName(frame) +
                          "): a camera calibrated at another resolution, or the wrong camera file");
  std::optional<AprilTagDetector> tags;
  for (const auto& f : cfg.features)
    if (f.kind == TrackedKind::Tag && !tags) tags.emplace(cfg.apriltag, cfg.camera);
  std::vector<Live> live(cfg.features.size());
  cv::Mat grey = toMat(frame.image).clone();
  std::vector<AprilTagDetection> detections;
  if (tags) detections = tags->detect(grey, 0.0);
  for (std::size_t i = 0; i < cfg.features.size(); ++i) {
    const TrackedFeatureSpec& f = cfg.features[i];
    Live& l = live[i];
    l.spec = &f;
    bool ok = false;
    std::string where;
    switch (f.kind) {
      case TrackedKind::Line:
      case TrackedKind::Rod: {
        const int n = f.kind == TrackedKind::Line ? 1 : 2;
        ok = true;
        for (int j = 0; j < n; ++j) {
          l.lines.emplace_back(cfg.line, cfg.camera);
          ok = l.lines.back().initialise(grey, f.points[2 * j], f.points[2 * j + 1]) && ok;
        }
        where = "along (" + csvNumber(f.points[0].x()) + ", " + csvNumber(f.points[0].y()) + ") - (" + csvNumber(f.points[1].x()) + ", " +
                csvNumber(f.points[1].y()) + ")";
        break;
      }
      case TrackedKind::Dot:
        l.dot.emplace(cfg.dot, cfg.camera);
        ok = l.dot->initialise(grey, f.points[0]);
        where = "near (" + csvNumber(f.points[0].x()) + ", " + csvNumber(f.points[0].y()) + ")";
        break;
      case TrackedKind::Corner:
        l.corner.emplace(cfg.corner, cfg.camera);
        ok = l.corner->initialise(grey, f.points[0]);
        where = "near (" + csvNumber(f.points[0].x()) + ", " + csvNumber(f.points[0].y()) + ")";
        break;
      case TrackedKind::Tag:
        for (const auto& d : detections) ok = ok || d.id == f.tag_id;
        where = "(tag " + std::to_string(f.tag_id) + " of family " + cfg.apriltag.family + ")";
        break;
    }
    if (!ok)
      throw InvalidArgument(cfg.file + ": " + f.path + " (" + kindName(f.kind) + " '" + f.name + "'): not found in the first frame (" +
                            frameName(frame) + ") " + where);
  }

  std::string csv =
      "frame,time_s,feature,type,part,u_px,v_px,x,y,line_a,line_b,line_c,status,sigma,area_px2,mu20_px2,mu11_px2,"
      "mu02_px2,tx_m,ty_m,tz_m,rx_rad,ry_rad,rz_rad\n";
  std::vector<double> times_ms;
  TrackingResult result;
  long failed = 0;
  fs::path overlay_dir = out / "overlay";
  std::unique_ptr<VideoWriter> video;  // opened at the first overlay frame
  // The writer picks its container from the extension: the temporary name keeps ".avi".
  const fs::path video_tmp = out / ".overlay.part.avi";
  std::string video_error;
  if (cfg.overlay == OverlayKind::Png) fs::create_directories(overlay_dir);
  long frames = 0;
  bool first = true;
  while (true) {
    if (!first) {
      if (interrupt && interrupt->load()) {
        result.interrupted = true;
        break;
      }
      st = source->grab({}, frame);
      if (st == FrameStatus::Ended) break;
      if (st == FrameStatus::None) continue;
      if (st == FrameStatus::Failed) {
        ++failed;
        // Every feature is lost for this frame; a row says so.
        Row row{&csv, frame.index, frame.capture_time_s};
        for (auto& l : live) {
          const Vector2d nan2 = Vector2d::Constant(kNaN);
          row.add(l.spec->name, kindName(l.spec->kind), 0, nan2, nan2, Vector3d::Constant(kNaN),
                  FeatureStatus::NotFound, kNaN);
        }
        continue;
      }
      grey = toMat(frame.image).clone();
    }
    const auto t0 = std::chrono::steady_clock::now();
    if (tags && !first) detections = tags->detect(grey, 0.0);
    Row row{&csv, frame.index, frame.capture_time_s};
    for (auto& l : live) {
      const TrackedFeatureSpec& f = *l.spec;
      bool ok = false;
      switch (f.kind) {
        case TrackedKind::Line:
        case TrackedKind::Rod: {
          ok = true;
          long reinit = 0;
          for (std::size_t j = 0; j < l.lines.size(); ++j) {
            LineTracker& lt = l.lines[j];
            if (!first) lt.track(grey);
            ok = ok && lt.status() == FeatureStatus::Ok;
            reinit += lt.reinitialisations();
            const Vector2d mid = lt.lens().toImage(0.5 * (lt.edge().p0 + lt.edge().p1));
            const bool m = lt.status() == FeatureStatus::Ok;
            const Vector2d nan2 = Vector2d::Constant(kNaN);
            row.add(f.name, kindName(f.kind), static_cast<int>(j), m ? mid : nan2,
                    m ? cfg.camera.normalizedFromImage(mid) : nan2,
                    m ? Vector3d(lt.edge().line) : Vector3d::Constant(kNaN), lt.status(),
                    m ? lt.edge().angle_std_rad : kNaN);
          }
          l.reinit = reinit;
          break;
        }
        case TrackedKind::Dot: {
          if (!first) l.dot->track(grey);
          ok = l.dot->status() == FeatureStatus::Ok;
          const double mom[4] = {l.dot->area(), l.dot->mu20(), l.dot->mu11(), l.dot->mu02()};
          const Vector2d nan2 = Vector2d::Constant(kNaN);
          row.add(f.name, "dot", 0, ok ? l.dot->centroid() : nan2, ok ? l.dot->normalized() : nan2,
                  Vector3d::Constant(kNaN), l.dot->status(), ok ? l.dot->sigmaPx() : kNaN, ok ? mom : nullptr);
          l.reinit = l.dot->reinitialisations();
          break;
        }
        case TrackedKind::Corner: {
          if (!first) l.corner->track(grey);
          ok = l.corner->status() == FeatureStatus::Ok;
          const Vector2d nan2 = Vector2d::Constant(kNaN);
          row.add(f.name, "corner", 0, ok ? l.corner->position() : nan2,
                  ok ? cfg.camera.normalizedFromImage(l.corner->position()) : nan2, Vector3d::Constant(kNaN),
                  l.corner->status(), ok ? l.corner->sigmaPx() : kNaN);
          l.reinit = l.corner->reinitialisations();
          break;
        }
        case TrackedKind::Tag: {
          const AprilTagDetection* d = nullptr;
          for (const auto& e : detections)
            if (e.id == f.tag_id) d = &e;
          ok = d != nullptr;
          std::optional<AprilTagDetection> posed;
          // The corners' uncertainty: their reprojection RMS from the tag's pose, i.e. how far
          // they are from a square seen through this lens (it does not depend on the tag's size:
          // a unit square when the size is not given). NaN when no pose fits.
          double tag_sigma = kNaN;
          if (d) {
            // The pose of this tag at its size (the detector ran without one).
            Eigen::Matrix3Xd oP(3, 4);
            const double h = 0.5 * (f.tag_size_m > 0.0 ? f.tag_size_m : 1.0);
            oP << -h, h, h, -h, -h, -h, h, h, 0, 0, 0, 0;
            Eigen::Matrix2Xd uv(2, 4);
            for (int k = 0; k < 4; ++k) uv.col(k) = d->corners[k];
            if (const auto p = solvePnp(cfg.camera, oP, uv)) {
              tag_sigma = p->rms_reprojection_px;
              if (f.tag_size_m > 0.0) {
                posed = *d;
                posed->has_pose = true, posed->cMo = p->cMo, posed->pose_rms_px = p->rms_reprojection_px;
              }
            }
          }
          if (ok && !l.was_ok) ++l.reinit;  // found again through the detector
          for (int k = 0; k < 4; ++k) {
            const Vector2d nan2 = Vector2d::Constant(kNaN);
            const Pose* pose = posed && posed->has_pose ? &posed->cMo : nullptr;
            row.add(f.name, "tag", k, ok ? d->corners[k] : nan2, ok ? cfg.camera.normalizedFromImage(d->corners[k]) : nan2,
                    Vector3d::Constant(kNaN), ok ? FeatureStatus::Ok : FeatureStatus::NotFound,
                    ok ? tag_sigma : kNaN, nullptr, pose);
          }
          if (ok) l.tag = *d;
          break;
        }
      }
      if (ok) ++l.measured;
      if (!ok && l.was_ok) ++l.losses;
      l.was_ok = ok;
    }
    times_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    // Overlay.
    if (cfg.overlay != OverlayKind::None && frames % cfg.overlay_every == 0) {
      cv::Mat o;
      cv::cvtColor(grey, o, cv::COLOR_GRAY2BGR);
      const cv::Scalar ok_c(60, 220, 60), lost_c(40, 40, 240), label_c(40, 220, 240);
      // Which frame this is (the file's name for a sequence), top left; each feature's name beside it.
      const std::string frame_label = "frame " + std::to_string(frames) + ": " + frameName(frame);
      cv::putText(o, frame_label, cv::Point(4, 14), cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
      cv::putText(o, frame_label, cv::Point(4, 14), cv::FONT_HERSHEY_SIMPLEX, 0.4, label_c, 1, cv::LINE_AA);
      auto name = [&](const std::string& text, const Vector2d& at, bool ok) {
        if (!at.allFinite()) return;
        const cv::Point p(cvRound(at.x()) + 6, cvRound(at.y()) - 6);
        cv::putText(o, text, p, cv::FONT_HERSHEY_SIMPLEX, 0.35, cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
        cv::putText(o, text, p, cv::FONT_HERSHEY_SIMPLEX, 0.35, ok ? label_c : lost_c, 1, cv::LINE_AA);
      };
      for (const auto& l : live) {
        const TrackedFeatureSpec& f = *l.spec;
        if (!l.lines.empty()) {
          const auto& lt = l.lines.front();
          name(f.name, lt.lens().toImage(0.5 * (lt.edge().p0 + lt.edge().p1)), lt.status() == FeatureStatus::Ok);
        } else if (l.dot) {
          name(f.name, l.dot->centroid(), l.dot->status() == FeatureStatus::Ok);
        } else if (l.corner) {
          name(f.name, l.corner->position(), l.corner->status() == FeatureStatus::Ok);
        } else if (l.tag && l.was_ok) {
          name(f.name, l.tag->centre, true);
        }
        if (!l.lines.empty()) {
          for (const auto& lt : l.lines) {
            std::vector<cv::Point> curve;
            for (int k = 0; k <= 16; ++k) {
              const Vector2d p = lt.lens().toImage(lt.lastEdge().p0 + (lt.lastEdge().p1 - lt.lastEdge().p0) * (k / 16.0));
              if (p.allFinite()) curve.emplace_back(cvRound(p.x() * 16), cvRound(p.y() * 16));
            }
            if (curve.size() >= 2)
              cv::polylines(o, curve, false, lt.status() == FeatureStatus::Ok ? ok_c : lost_c, 1, cv::LINE_AA, 4);
          }
        } else if (l.dot) {
          const Vector2d c = l.dot->lastCentroid();
          cv::drawMarker(o, cv::Point(cvRound(c.x()), cvRound(c.y())), l.dot->status() == FeatureStatus::Ok ? ok_c : lost_c,
                         cv::MARKER_CROSS, 9, 1, cv::LINE_AA);
          cv::rectangle(o, l.dot->box(), l.dot->status() == FeatureStatus::Ok ? ok_c : lost_c, 1);
        } else if (l.corner) {
          const Vector2d c = l.corner->lastPosition();
          cv::drawMarker(o, cv::Point(cvRound(c.x()), cvRound(c.y())), l.corner->status() == FeatureStatus::Ok ? ok_c : lost_c,
                         cv::MARKER_TILTED_CROSS, 9, 1, cv::LINE_AA);
        } else if (l.tag && l.was_ok) {
          for (int k = 0; k < 4; ++k) {
            const Vector2d a = l.tag->corners[k], b = l.tag->corners[(k + 1) % 4];
            cv::line(o, cv::Point(cvRound(a.x() * 16), cvRound(a.y() * 16)), cv::Point(cvRound(b.x() * 16), cvRound(b.y() * 16)),
                     k == 0 ? cv::Scalar(240, 120, 40) : ok_c, 1, cv::LINE_AA, 4);
          }
          cv::putText(o, std::to_string(f.tag_id), cv::Point(cvRound(l.tag->centre.x()), cvRound(l.tag->centre.y())),
                      cv::FONT_HERSHEY_SIMPLEX, 0.4, ok_c, 1, cv::LINE_AA);
        }
      }
      if (cfg.overlay == OverlayKind::Png) {
        const std::vector<unsigned char> png = encodePng(o);
        char name[64];
        std::snprintf(name, sizeof name, "frame_%06ld.png", frame.index);
        writeFileAtomically(overlay_dir / name, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
      } else {
        if (!video && video_error.empty()) {
          video = std::make_unique<VideoWriter>();
          // Tried once: a writer that cannot open is reported in summary.json, not retried.
          if (!video->openMjpg(video_tmp.string(), cfg.source_settings.fps > 0.0 ? cfg.source_settings.fps : 25.0, o.cols, o.rows, true))
            video_error = "OpenCV's FFmpeg writer could not open an MJPG AVI at " + video_tmp.string();
        }
        if (video && video->isOpened()) video->write(o);
      }
    }
    ++frames;
    first = false;
    if (progress) progress({frames, total});
  }
  if (video && video->isOpened()) {
    video->release();
    std::error_code ec;
    fs::rename(video_tmp, out / "overlay.avi", ec);
  }
  result.frames = frames + failed;  // every frame the source gave, failed ones included
  result.failed_frames = failed;
  nlohmann::json s;
  s["tracking_file"] = cfg.file;
  s["source"] = cfg.source;
  s["frames"] = frames + failed;
  s["failed_frames"] = failed;
  s["interrupted"] = result.interrupted;
  s["camera"] = {{"fx_px", cfg.camera.fx}, {"fy_px", cfg.camera.fy}, {"u0_px", cfg.camera.u0}, {"v0_px", cfg.camera.v0},
                 {"width_px", cfg.camera.width}, {"height_px", cfg.camera.height},
                 {"distortion", {cfg.camera.distortion.k1, cfg.camera.distortion.k2, cfg.camera.distortion.p1,
                                 cfg.camera.distortion.p2, cfg.camera.distortion.k3}}};
  if (cfg.overlay == OverlayKind::Video) s["overlay_video"] = video_error.empty() ? "overlay.avi" : "not written: " + video_error;
  s["time_per_frame_ms"] = {{"p50", percentile(times_ms, 0.5)}, {"p99", percentile(times_ms, 0.99)},
                            {"max", times_ms.empty() ? kNaN : *std::max_element(times_ms.begin(), times_ms.end())}};
  nlohmann::json feats = nlohmann::json::array();
  long losses = 0, reinits = 0;
  for (const auto& l : live) {
    feats.push_back({{"name", l.spec->name}, {"type", kindName(l.spec->kind)}, {"frames_measured", l.measured},
                     {"losses", l.losses}, {"reinitialisations", l.reinit}});
    losses += l.losses;
    reinits += l.reinit;
  }
  s["features"] = feats;
  s["losses"] = losses;
  s["reinitialisations"] = reinits;
  writeFileAtomically(out / "features.csv", csv);
  writeFileAtomically(out / "summary.json", s.dump(1) + "\n");
  result.summary = s;
  return result;
}

}  // namespace vservo
