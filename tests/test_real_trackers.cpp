// The trackers on real images nobody here made (Debian's visp-images-data, ViSP's test data):
// AprilTags against the data set's ground truth, the line against an independent edge fit, the
// dots and corners of the cube target against each other through the target plane's homography,
// and fast motion (every n-th frame) against the every-frame tracks. Subsets of the sequences
// keep it to a few seconds.
#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "real_data.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/vision/edge_set_tracker.hpp"
#include "vservo/vision/image_sources.hpp"
#include "vservo/vision/opencv_image.hpp"
#include "vservo/vision/trackers.hpp"
#include "vservo/core/units.hpp"

using namespace vservo;
using vservo::testing::vispImages;

namespace {
double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? kNaN : v[v.size() / 2];
}
double maxOf(const std::vector<double>& v) { return v.empty() ? kNaN : *std::max_element(v.begin(), v.end()); }

cv::Mat grey(const std::string& file) { return cv::imread(file, cv::IMREAD_GRAYSCALE); }

CameraIntrinsics nominal(int w, int h) { return CameraIntrinsics{600, 600, w / 2.0, h / 2.0, w, h}; }

/// Ground truth of AprilTag/: "36h11_id:_N" then four lines "v u" (row, column) per tag.
std::map<int, std::array<Vector2d, 4>> groundTruthCorners(const std::string& file) {
  std::map<int, std::array<Vector2d, 4>> gt;
  std::ifstream in(file);
  std::string tag;
  while (in >> tag) {
    const int id = std::stoi(tag.substr(tag.rfind('_') + 1));
    std::array<Vector2d, 4> c;
    for (auto& p : c) {
      double v, u;
      in >> v >> u;
      p = Vector2d(u, v);
    }
    gt[id] = c;
  }
  return gt;
}

/// "36h11_id:_N" then "tx ty tz tux tuy tuz" per tag.
std::map<int, Pose> groundTruthPoses(const std::string& file) {
  std::map<int, Pose> gt;
  std::ifstream in(file);
  std::string tag;
  while (in >> tag) {
    const int id = std::stoi(tag.substr(tag.rfind('_') + 1));
    Vector3d t, tu;
    in >> t.x() >> t.y() >> t.z() >> tu.x() >> tu.y() >> tu.z();
    gt[id] = poseFromTranslationRotationVector(t, tu);
  }
  return gt;
}
}  // namespace

// ---------------------------------------------------------------------------------------------
// AprilTag against the ground truth.

TEST(RealAprilTag, TheTwelveTagsOfVispsImageMatchTheGroundTruthCornersAndPoses) {
  VSERVO_REQUIRE_REAL_DATA(vispImages());
  const std::string dir = vispImages() + "/AprilTag";
  const cv::Mat g = grey(dir + "/AprilTag.pgm");
  // The camera and tag size of ViSP's own test of this image.
  const CameraIntrinsics cam{615.1674805, 615.1675415, 312.1889954, 243.4373779, g.cols, g.rows};
  AprilTagDetector det({}, cam);
  const auto tags = det.detect(g, 0.053);
  const auto gt = groundTruthCorners(dir + "/ground_truth_detection.txt");
  const auto gt_pose = groundTruthPoses(dir + "/ground_truth_pose.txt");
  ASSERT_EQ(gt.size(), 12u);
  ASSERT_EQ(tags.size(), gt.size());
  std::vector<double> corner_err, t_err, r_err;
  for (const auto& t : tags) {
    ASSERT_TRUE(gt.count(t.id)) << t.id;
    for (int k = 0; k < 4; ++k) corner_err.push_back((t.corners[k] - gt.at(t.id)[k]).norm());  // same order
    ASSERT_TRUE(t.has_pose);
    const Pose& truth = gt_pose.at(t.id);
    t_err.push_back((t.cMo.translation() - truth.translation()).norm());
    r_err.push_back(logSO3(t.cMo.linear().transpose() * truth.linear()).norm() * kDegPerRad);
  }
  EXPECT_LT(median(corner_err), 0.05);
  EXPECT_LT(maxOf(corner_err), 0.2);
  EXPECT_LT(maxOf(t_err), 2e-3);   // metres
  EXPECT_LT(maxOf(r_err), 2.0);    // degrees (a fronto-parallel tag's rotation is the weakest)
  EXPECT_LT(median(r_err), 0.5);
}

TEST(RealAprilTag, BenchmarkImagesOfFourFamiliesMatchTheirCorners) {
  VSERVO_REQUIRE_REAL_DATA(vispImages());
  const std::string dir = vispImages() + "/AprilTag/benchmark/640x480";
  const CameraIntrinsics cam = nominal(640, 480);
  for (const auto& [family, file] : std::vector<std::pair<std::string, std::string>>{
           {"36h11", "36_11"}, {"25h9", "25_09"}, {"16h5", "16_05"}, {"Standard41h12", "41_12"}}) {
    AprilTagSettings s;
    s.family = family;
    AprilTagDetector det(s, cam);
    std::string name = "tag" + file + "_640x480.png";
    const auto tags = det.detect(grey(dir + "/" + name));
    std::ifstream in(dir + "/corners_tag" + file + ".txt");
    std::map<int, std::array<Vector2d, 4>> truth;
    int id;
    while (in >> id)
      for (auto& p : truth[id]) in >> p.x() >> p.y();
    ASSERT_FALSE(truth.empty()) << family;
    std::vector<double> err;
    int matched = 0;
    for (const auto& t : tags) {
      if (!truth.count(t.id)) continue;
      ++matched;
      for (int k = 0; k < 4; ++k) {
        double best = 1e9;  // the data set's corner order: compare with the nearest
        for (const auto& q : truth[t.id]) best = std::min(best, (t.corners[k] - q).norm());
        err.push_back(best);
      }
    }
    EXPECT_EQ(matched, static_cast<int>(truth.size())) << family;
    EXPECT_LT(median(err), 0.5) << family;
    EXPECT_LT(maxOf(err), 1.5) << family;
  }
}

// ---------------------------------------------------------------------------------------------
// The line against an independent fit, and every n-th frame.

namespace {
struct LineTrack {
  std::map<long, Vector3d> lines;  ///< frame -> line (pixels; no distortion: ideal = image)
  std::map<long, std::pair<Vector2d, Vector2d>> ends;
  long lost = 0, reinit = 0;
};

LineTrack trackLine(long step) {
  ImageSourceSettings s;
  s.first = 1;
  s.step = step;
  ImageFileSource src(vispImages() + "/line/image.%04d.pgm", s);
  Frame f;
  EXPECT_EQ(src.grab({}, f), FrameStatus::New);
  LineTracker lt({}, nominal(f.image.width, f.image.height));
  LineTrack out;
  EXPECT_TRUE(lt.initialise(toMat(f.image), {140, 30}, {290, 220}));
  do {
    if (f.index > 0 && !lt.track(toMat(f.image))) ++out.lost;
    if (lt.status() == FeatureStatus::Ok) {
      out.lines[f.index] = lt.edge().line;
      out.ends[f.index] = {lt.edge().p0, lt.edge().p1};
    }
  } while (src.grab({}, f) == FrameStatus::New);
  out.reinit = lt.reinitialisations();
  return out;
}

/// The largest distance of line b from line a over the segment p0..p1 (pixels).
double distanceOver(const Vector3d& a, const Vector3d& b, const Vector2d& p0, const Vector2d& p1) {
  auto d = [&](const Vector2d& p) {
    // the point of a at p's projection, its distance to b
    const Vector2d n = a.head<2>();
    const Vector2d q = p - (n.dot(p) + a.z()) * n;
    return std::abs(b.head<2>().normalized().dot(q) + b.z() / b.head<2>().norm());
  };
  return std::max(d(p0), d(p1));
}
}  // namespace

TEST(RealLine, VispsEdgeIsFollowedThroughItsThirtyThreeFramesAndAgreesWithAnIndependentFit) {
  VSERVO_REQUIRE_REAL_DATA(vispImages());
  const LineTrack t = trackLine(1);
  EXPECT_EQ(t.lost, 0);
  ASSERT_EQ(t.lines.size(), 33u);
  // Independent reference: Canny edge pixels within 3 px of the tracked line, OpenCV's fitLine.
  std::vector<double> dist;
  for (long k : {0L, 8L, 16L, 24L, 32L}) {
    const cv::Mat g = grey(cv::format("%s/line/image.%04ld.pgm", vispImages().c_str(), k + 1));
    cv::Mat edges;
    cv::Canny(g, edges, 40, 120);
    const Vector3d& l = t.lines.at(k);
    std::vector<cv::Point2f> pts;
    for (int r = 2; r < edges.rows - 2; ++r)
      for (int c = 2; c < edges.cols - 2; ++c)
        if (edges.at<unsigned char>(r, c) && std::abs(l.x() * c + l.y() * r + l.z()) < 3.0) pts.emplace_back(c, r);
    ASSERT_GT(pts.size(), 20u) << k;
    cv::Vec4f fit;
    cv::fitLine(pts, fit, cv::DIST_HUBER, 0, 0.01, 0.01);
    const Vector3d ref(-fit[1], fit[0], fit[1] * fit[2] - fit[0] * fit[3]);
    const auto& [p0, p1] = t.ends.at(k);
    dist.push_back(distanceOver(l, ref, p0, p1));
  }
  // Canny's pixel-level edges are within about half a pixel; the tracker is sub-pixel.
  EXPECT_LT(maxOf(dist), 0.8);
  EXPECT_LT(median(dist), 0.5);
}

TEST(RealLine, EveryThirdAndEveryEighthFrameTheEdgeMovesTwentyToSixtyPixelsAndIsStillFollowed) {
  VSERVO_REQUIRE_REAL_DATA(vispImages());
  const LineTrack all = trackLine(1);
  for (long step : {3L, 8L}) {
    const LineTrack t = trackLine(step);
    EXPECT_EQ(t.lost, 0) << "step " << step;
    double largest_motion = 0.0, worst = 0.0;
    long prev = -1;
    for (const auto& [k, l] : t.lines) {
      ASSERT_TRUE(all.lines.count(k));
      const auto& [p0, p1] = all.ends.at(k);
      worst = std::max(worst, distanceOver(all.lines.at(k), l, p0, p1));
      if (prev >= 0) largest_motion = std::max(largest_motion, std::abs(l.z() - t.lines.at(prev).z()));
      prev = k;
    }
    EXPECT_GT(largest_motion, step == 3 ? 20.0 : 60.0) << "the test must move the edge that far";
    // The camera moves the edge 7 to 28 px per frame: the frames are motion-blurred, and two
    // tracks of one blurred edge from different predictions differ by up to half a pixel.
    EXPECT_LT(worst, 0.6) << "step " << step;
  }
}

// ---------------------------------------------------------------------------------------------
// The real tube of ViSP's mbt/ sequence (218 frames, 640x480, a hand-held camera) followed by the
// rod-edge trackers' loop (vision/edge_set_tracker.hpp, as RodEdgeExtractor runs it): its two
// limbs, every frame and every n-th frame.

namespace {
struct TubeRun {
  std::map<long, std::array<Vector3d, 2>> lines;  ///< kept frame -> both limbs (pixels)
  std::map<long, std::array<std::pair<Vector2d, Vector2d>, 2>> ends;
  long lost = 0, reinit = 0, wide = 0;
  double largest_motion_px = 0.0;  ///< the largest motion of a limb between two kept frames
  double median_motion_px = 0.0;
};

TubeRun trackTube(long step, const FastMotionSettings& fast = {}) {
  EdgeSetTracker t(2, {}, fast);
  const ImageLens identity;
  TubeRun out;
  std::vector<double> motions;
  for (long k = 0; k < 218; k += step) {
    const cv::Mat g = grey(cv::format("%s/mbt/cube/image%04ld.pgm", vispImages().c_str(), k));
    EXPECT_FALSE(g.empty()) << k;
    t.beginFrame(g, identity);
    for (int e = 0; e < 2; ++e) {
      if (k > 0) {
        t.track(e);
        continue;
      }
      // The limbs of frame 0, read off the image: left (177, 40)-(192, 120), right (277, 40)-(281, 120),
      // the tube inside (on the negative side), from the top of the image to above its foot.
      const Vector2d a = e == 0 ? Vector2d(177, 40) : Vector2d(277, 40), b = e == 0 ? Vector2d(192, 120) : Vector2d(281, 120);
      const Vector2d d = (b - a).normalized();
      Vector2d n(-d.y(), d.x());
      if (e == 0) n = -n;  // outward: left of the left limb, right of the right one
      TrackedEdge coarse;
      coarse.line = Vector3d(n.x(), n.y(), -n.dot(a));
      coarse.p0 = a - 30.0 * d;
      coarse.p1 = a + 200.0 * d;
      EXPECT_EQ(t.initialise(e, coarse), EdgeStatus::Ok) << "limb " << e;
    }
    t.separatePair(0);
    for (int e = 0; e < 2; ++e) {
      if (!t.tracking(e)) {
        ++out.lost;
        continue;
      }
      const TrackedEdge& te = t.edge(e);
      if (!out.lines.empty() && out.lines.rbegin()->first == k - step) {
        // The motion: the distance of this frame's line from the last kept frame's, at its ends.
        const Vector3d& l0 = out.lines.rbegin()->second[static_cast<std::size_t>(e)];
        for (const Vector2d& p : {te.p0, te.p1}) motions.push_back(std::abs(l0.head<2>().dot(p) + l0.z()));
      }
    }
    std::array<Vector3d, 2> l;
    std::array<std::pair<Vector2d, Vector2d>, 2> en;
    for (int e = 0; e < 2; ++e) {
      l[static_cast<std::size_t>(e)] = t.edge(e).line;
      en[static_cast<std::size_t>(e)] = {t.edge(e).p0, t.edge(e).p1};
    }
    if (t.tracking(0) && t.tracking(1)) {
      out.lines[k] = l;
      out.ends[k] = en;
    }
  }
  out.reinit = t.reinitialisations();
  out.wide = t.wideSearches();
  out.largest_motion_px = maxOf(motions);
  out.median_motion_px = median(motions);
  return out;
}
}  // namespace

TEST(RealTube, EveryFrameBothLimbsOfTheTubeAreFollowedWithoutLossOrRedetection) {
  VSERVO_REQUIRE_REAL_DATA(vispImages());
  const TubeRun all = trackTube(1);
  EXPECT_EQ(all.lost, 0);
  EXPECT_EQ(all.reinit, 0);
  EXPECT_EQ(all.lines.size(), 218u);
  EXPECT_LT(all.largest_motion_px, 4.0) << "every frame: small motions";
}

TEST(RealTube, OneFrameInTwelveTwentyAndTwentySevenTheLimbsMoveUpToSixteenPixelsAndAreNeitherLostNorRedetected) {
  VSERVO_REQUIRE_REAL_DATA(vispImages());
  const TubeRun all = trackTube(1);
  // The limbs' largest motion between kept frames (on the every-frame track): about 11, 13.5 and
  // 16 px. The previous rod-edge loop (no prediction, no wide search) loses 13, 14 and 11
  // limb-frames there (each found again by LSD the next frame).
  const std::map<long, double> kLeastMotion = {{12L, 9.0}, {20L, 12.0}, {27L, 15.0}};
  FastMotionSettings previous_loop;
  previous_loop.predict = false;
  previous_loop.wide_search_factor = 1.0;
  for (const auto& [step, least_motion] : kLeastMotion) {
    const TubeRun t = trackTube(step);
    EXPECT_EQ(t.lost, 0) << "step " << step;
    EXPECT_EQ(t.reinit, 0) << "step " << step;
    EXPECT_GT(t.wide, 0) << "step " << step << ": the wide search must have been needed";
    const TubeRun old = trackTube(step, previous_loop);
    EXPECT_GT(old.lost, 5) << "step " << step << ": the test must be one the previous loop fails";
    // The motion, and the skipped track against the every-frame one at each kept frame. The hand
    // touches the left limb in frames 70-120 (both tracks then follow the hand's boundary for a
    // part of the limb, differently): the left limb is compared outside them.
    std::vector<double> motion, dist;
    for (const auto& [k, l] : t.lines) {
      ASSERT_TRUE(all.lines.count(k));
      for (std::size_t e = 0; e < 2; ++e) {
        const auto& [p0, p1] = all.ends.at(k)[e];
        if (k >= step) motion.push_back(distanceOver(all.lines.at(k)[e], all.lines.at(k - step)[e], p0, p1));
        if (e == 0 && k >= 70 && k <= 120) continue;
        dist.push_back(distanceOver(all.lines.at(k)[e], l[e], p0, p1));
      }
    }
    EXPECT_GT(maxOf(motion), least_motion) << "step " << step << ": the test must move the limbs that far";
    EXPECT_LT(median(dist), 0.1) << "step " << step;
    EXPECT_LT(maxOf(dist), 3.0) << "step " << step;
  }
}

// ---------------------------------------------------------------------------------------------
// Dots and corners of the cube sequence's target, through the plane's homography.

namespace {
const std::vector<Vector2d> kCubeDots = {{193, 87},  {209, 86},    {225, 84.5}, {240, 83},  {241.5, 98.5}, {242.5, 114},
                                         {243.5, 129}, {228, 130}, {212.5, 131}, {197, 132}, {195.5, 117},  {194.5, 102}};
const std::vector<Vector2d> kCubeCorners = {{183, 80}, {246, 77.5}, {249.5, 137.5}, {184, 140}};

struct CubeRun {
  std::map<long, std::vector<Vector2d>> dots, corners;
  long lost = 0, reinit = 0;
};

CubeRun trackCube(long step, long frames) {
  ImageSourceSettings s;
  s.step = step;
  s.max_frames = frames;
  ImageFileSource src(vispImages() + "/cube/image.%04d.pgm", s);
  Frame f;
  EXPECT_EQ(src.grab({}, f), FrameStatus::New);
  const CameraIntrinsics cam = nominal(f.image.width, f.image.height);
  std::vector<DotTracker> dots;
  std::vector<CornerPointTracker> corners;
  CubeRun out;
  for (const auto& p : kCubeDots) {
    dots.emplace_back(DotTrackerSettings{}, cam);
    EXPECT_TRUE(dots.back().initialise(toMat(f.image), p)) << p.transpose();
  }
  for (const auto& p : kCubeCorners) {
    corners.emplace_back(CornerPointTrackerSettings{}, cam);
    EXPECT_TRUE(corners.back().initialise(toMat(f.image), p)) << p.transpose();
  }
  do {
    const cv::Mat g = toMat(f.image);
    std::vector<Vector2d> d, c;
    bool all = true;
    for (auto& t : dots) {
      if (f.index > 0 && !t.track(g)) ++out.lost;
      all = all && t.status() == FeatureStatus::Ok;
      d.push_back(t.centroid());
    }
    for (auto& t : corners) {
      if (f.index > 0 && !t.track(g)) ++out.lost;
      all = all && t.status() == FeatureStatus::Ok;
      c.push_back(t.position());
    }
    if (all) out.dots[f.index] = d, out.corners[f.index] = c;
  } while (src.grab({}, f) == FrameStatus::New);
  for (auto& t : dots) out.reinit += t.reinitialisations();
  for (auto& t : corners) out.reinit += t.reinitialisations();
  return out;
}
}  // namespace

TEST(RealDotsAndCorners, TheCubeTargetsCornersFollowTheHomographyOfItsTwelveDots) {
  VSERVO_REQUIRE_REAL_DATA(vispImages());
  // The first 19 frames: afterwards the bottom-right corner, an L-corner of the target against
  // the moving background, drifts along its edge (docs/real-images.md).
  const CubeRun r = trackCube(1, 19);
  EXPECT_EQ(r.lost, 0);
  ASSERT_EQ(r.dots.size(), 19u);
  std::vector<cv::Point2f> d0, c0;
  for (const auto& p : r.dots.at(0)) d0.emplace_back(p.x(), p.y());
  for (const auto& p : r.corners.at(0)) c0.emplace_back(p.x(), p.y());
  std::vector<double> dot_residual, corner_err;
  double motion = 0.0;
  for (const auto& [k, d] : r.dots) {
    std::vector<cv::Point2f> dk;
    for (const auto& p : d) dk.emplace_back(p.x(), p.y());
    const cv::Mat H = cv::findHomography(d0, dk, 0);
    std::vector<cv::Point2f> dp, cp;
    cv::perspectiveTransform(d0, dp, H);
    cv::perspectiveTransform(c0, cp, H);
    for (std::size_t i = 0; i < dk.size(); ++i) dot_residual.push_back(std::hypot(dp[i].x - dk[i].x, dp[i].y - dk[i].y));
    for (std::size_t i = 0; i < cp.size(); ++i) {
      const Vector2d& c = r.corners.at(k)[i];
      corner_err.push_back(std::hypot(cp[i].x - c.x(), cp[i].y - c.y()));
      motion = std::max(motion, (c - r.corners.at(0)[i]).norm());
    }
  }
  EXPECT_GT(motion, 2.0) << "the target must move";
  // Twelve dots, eight parameters: the residual measures the dots' consistency (pixels).
  EXPECT_LT(median(dot_residual), 0.15);
  EXPECT_LT(maxOf(dot_residual), 0.6);
  // The corners, by a different tracker, where the dots' plane puts them.
  EXPECT_LT(median(corner_err), 0.5);
  EXPECT_LT(maxOf(corner_err), 1.5);
}

TEST(RealDots, EveryFifthAndTenthFrameOfTheMovingTargetGivesTheEveryFrameCentroids) {
  // mire-2: four well-separated dots (the cube's twelve are 15 px apart: a single-dot tracker
  // cannot tell them apart at 10 px per frame). Frames 0-250.
  VSERVO_REQUIRE_REAL_DATA(vispImages());
  const std::vector<Vector2d> seeds = {{85, 179}, {215, 166}, {242, 247}, {93, 265}};
  auto run = [&](long step) {
    ImageSourceSettings s;
    s.first = 1;
    s.step = step;
    s.max_frames = 250 / step + 1;
    ImageFileSource src(vispImages() + "/mire-2/image.%04d.pgm", s);
    Frame f;
    EXPECT_EQ(src.grab({}, f), FrameStatus::New);
    std::vector<DotTracker> dots;
    for (const auto& p : seeds) {
      dots.emplace_back(DotTrackerSettings{}, nominal(f.image.width, f.image.height));
      EXPECT_TRUE(dots.back().initialise(toMat(f.image), p));
    }
    std::map<long, std::vector<Vector2d>> out;
    do {
      std::vector<Vector2d> c;
      for (auto& d : dots) {
        if (f.index > 0) d.track(toMat(f.image));
        c.push_back(d.status() == FeatureStatus::Ok ? d.centroid() : Vector2d::Constant(kNaN));
      }
      out[f.index] = c;
    } while (src.grab({}, f) == FrameStatus::New);
    return out;
  };
  const auto all = run(1);
  for (long step : {5L, 10L}) {
    const auto fast = run(step);
    double worst = 0.0, largest_step = 0.0;
    int lost = 0;
    long prev = -1;
    for (const auto& [k, c] : fast) {
      for (std::size_t i = 0; i < c.size(); ++i) {
        if (!c[i].allFinite()) {
          ++lost;
          continue;
        }
        worst = std::max(worst, (c[i] - all.at(k)[i]).norm());
        if (prev >= 0 && fast.at(prev)[i].allFinite()) largest_step = std::max(largest_step, (c[i] - fast.at(prev)[i]).norm());
      }
      prev = k;
    }
    EXPECT_EQ(lost, 0) << "step " << step;
    EXPECT_GT(largest_step, step == 5 ? 10.0 : 20.0) << "step " << step;
    // The same blob; the threshold follows the contrast frame by frame, so two histories differ
    // by a few grey levels, which moves the blob's boundary pixels: a fifth of a pixel.
    EXPECT_LT(worst, 0.3) << "step " << step;
  }
}

TEST(RealLine, APartialOcclusionCostsEdgePointsNotTheLine) {
  // A grey occluder over 40 % of the edge's visible length, 30 px on each side of it (wider than
  // the widest search, 12 px), in every frame of the first 16. (A thin strip along the edge
  // fails instead: docs/real-images.md, "What fails".)
  VSERVO_REQUIRE_REAL_DATA(vispImages());
  const double kHalfWidth = 30.0;
  const LineTrack clear = trackLine(1);
  LineTracker lt({}, nominal(365, 256));
  long lost = 0;
  double worst = 0.0;
  int fewer = 0;
  for (long k = 0; k < 16; ++k) {
    cv::Mat g = grey(cv::format("%s/line/image.%04ld.pgm", vispImages().c_str(), k + 1));
    const auto& [p0, p1] = clear.ends.at(k);
    const Vector2d a = p0 + 0.3 * (p1 - p0), b = p0 + 0.7 * (p1 - p0);
    const Vector2d n = Vector2d(p0.y() - p1.y(), p1.x() - p0.x()).normalized() * kHalfWidth;
    const std::vector<cv::Point> block = {cv::Point(cvRound(a.x() + n.x()), cvRound(a.y() + n.y())),
                                          cv::Point(cvRound(b.x() + n.x()), cvRound(b.y() + n.y())),
                                          cv::Point(cvRound(b.x() - n.x()), cvRound(b.y() - n.y())),
                                          cv::Point(cvRound(a.x() - n.x()), cvRound(a.y() - n.y()))};
    cv::fillConvexPoly(g, block, cv::Scalar(128));
    const bool ok = k == 0 ? lt.initialise(g, {140, 30}, {290, 220}) : lt.track(g);
    if (!ok) {
      ++lost;
      continue;
    }
    worst = std::max(worst, distanceOver(clear.lines.at(k), lt.edge().line, p0, p1));
    if (lt.edge().inliers < 85) ++fewer;  // about 104 without the block
  }
  EXPECT_EQ(lost, 0);
  EXPECT_EQ(fewer, 16);
  EXPECT_LT(worst, 0.5);
}

// ---------------------------------------------------------------------------------------------
// A feature lost in one frame (the frame blanked: a dropped or black frame) is NotFound there,
// never a guess, and is re-initialised through the detector path in the next real frame,
// counted, at the place the uninterrupted track has it.

namespace {
cv::Mat blank(const cv::Mat& like) { return cv::Mat(like.size(), CV_8UC1, cv::Scalar(cv::mean(like)[0])); }
}  // namespace

TEST(RealReinitialisation, DotsLostInABlankFrameAreFoundAgainByTheDetectorAndCounted) {
  VSERVO_REQUIRE_REAL_DATA(vispImages());
  const std::vector<Vector2d> seeds = {{85, 179}, {215, 166}, {242, 247}, {93, 265}};
  const long kBlank = 12, kFrames = 24;
  auto run = [&](bool with_blank, std::vector<std::vector<Vector2d>>& c, std::vector<std::vector<FeatureStatus>>& st) {
    std::vector<DotTracker> dots;
    for (long k = 0; k < kFrames; ++k) {
      cv::Mat g = grey(cv::format("%s/mire-2/image.%04ld.pgm", vispImages().c_str(), k + 1));
      if (with_blank && k == kBlank) g = blank(g);
      if (k == 0)
        for (const auto& p : seeds) {
          dots.emplace_back(DotTrackerSettings{}, nominal(g.cols, g.rows));
          EXPECT_TRUE(dots.back().initialise(g, p));
        }
      std::vector<Vector2d> ck;
      std::vector<FeatureStatus> sk;
      for (auto& d : dots) {
        if (k > 0) d.track(g);
        ck.push_back(d.centroid());
        sk.push_back(d.status());
      }
      c.push_back(ck);
      st.push_back(sk);
    }
    long reinit = 0;
    for (auto& d : dots) reinit += d.reinitialisations();
    return reinit;
  };
  std::vector<std::vector<Vector2d>> clear, cut;
  std::vector<std::vector<FeatureStatus>> clear_st, cut_st;
  const long clear_reinit = run(false, clear, clear_st);
  const long cut_reinit = run(true, cut, cut_st);
  EXPECT_EQ(cut_reinit, clear_reinit + 4) << "each of the four dots re-initialised once";
  for (std::size_t i = 0; i < seeds.size(); ++i) {
    EXPECT_EQ(cut_st[kBlank][i], FeatureStatus::NotFound) << "dot " << i;
    for (long k = kBlank + 1; k < kFrames; ++k) {
      ASSERT_EQ(cut_st[k][i], FeatureStatus::Ok) << "dot " << i << " frame " << k;
      EXPECT_LT((cut[k][i] - clear[k][i]).norm(), 0.3) << "dot " << i << " frame " << k;
    }
  }
}

TEST(RealReinitialisation, TheLineLostInABlankFrameIsFoundAgainByLsdAndCounted) {
  VSERVO_REQUIRE_REAL_DATA(vispImages());
  const LineTrack clear = trackLine(1);
  LineTracker lt({}, nominal(365, 256));
  const long kBlank = 8, kFrames = 16;
  long lost = 0;
  double worst = 0.0;
  for (long k = 0; k < kFrames; ++k) {
    cv::Mat g = grey(cv::format("%s/line/image.%04ld.pgm", vispImages().c_str(), k + 1));
    if (k == kBlank) g = blank(g);
    const bool ok = k == 0 ? lt.initialise(g, {140, 30}, {290, 220}) : lt.track(g);
    if (!ok) ++lost;
    if (k == kBlank) EXPECT_EQ(lt.status(), FeatureStatus::NotFound);
    if (k > kBlank) {
      ASSERT_TRUE(ok) << "frame " << k;
      const auto& [p0, p1] = clear.ends.at(k);
      worst = std::max(worst, distanceOver(clear.lines.at(k), lt.edge().line, p0, p1));
    }
  }
  EXPECT_EQ(lost, 1);
  EXPECT_GE(lt.reinitialisations(), 1);
  EXPECT_LT(worst, 0.6);
}

TEST(RealReinitialisation, CornersLostInABlankFrameAreFoundAgainByTheCornerDetectorAndCounted) {
  VSERVO_REQUIRE_REAL_DATA(vispImages());
  const long kBlank = 6, kFrames = 12;
  std::vector<CornerPointTracker> clear, cut;
  double worst = 0.0;
  long cut_lost = 0;
  for (long k = 0; k < kFrames; ++k) {
    const cv::Mat g = grey(cv::format("%s/cube/image.%04ld.pgm", vispImages().c_str(), k));
    const cv::Mat b = k == kBlank ? blank(g) : g;
    if (k == 0)
      for (const auto& p : kCubeCorners) {
        clear.emplace_back(CornerPointTrackerSettings{}, nominal(g.cols, g.rows));
        cut.emplace_back(CornerPointTrackerSettings{}, nominal(g.cols, g.rows));
        ASSERT_TRUE(clear.back().initialise(g, p));
        ASSERT_TRUE(cut.back().initialise(g, p));
      }
    for (std::size_t i = 0; i < kCubeCorners.size(); ++i) {
      if (k == 0) continue;
      clear[i].track(g);
      if (!cut[i].track(b)) ++cut_lost;
      if (k == kBlank) EXPECT_EQ(cut[i].status(), FeatureStatus::NotFound) << "corner " << i;
      if (k > kBlank) {
        ASSERT_EQ(cut[i].status(), FeatureStatus::Ok) << "corner " << i << " frame " << k;
        worst = std::max(worst, (cut[i].position() - clear[i].position()).norm());
      }
    }
  }
  EXPECT_EQ(cut_lost, 4);
  long reinit = 0, clear_reinit = 0;
  for (std::size_t i = 0; i < cut.size(); ++i) reinit += cut[i].reinitialisations(), clear_reinit += clear[i].reinitialisations();
  EXPECT_EQ(reinit, clear_reinit + 4);
  // The detector finds three of the corners where the flow had them (0.21 px at most); the
  // bottom-right one, an L-corner against the moving background (docs/real-images.md, "What
  // fails"), 0.87 px away, and the flow brings it back onto the uninterrupted track within four
  // frames.
  EXPECT_LT(worst, 1.0);
  double last = 0.0;
  for (std::size_t i = 0; i < cut.size(); ++i) last = std::max(last, (cut[i].position() - clear[i].position()).norm());
  EXPECT_LT(last, 0.05) << "frame " << kFrames - 1;
}
