// Time per camera frame of the vision front end (docs/vision.md): rendering, edge tracking of
// the I4R's rods (16 edges of 8 rods, or 8 edges of 4 rods), corner tracking of the planning
// target. Run: build/bench/bench_vision --benchmark_repetitions=5
#include <benchmark/benchmark.h>

#include "vservo/geometry/se3.hpp"
#include "vservo/experiments/i4r.hpp"
#include "vservo/robots/i4r_rod_image.hpp"
#include "vservo/simulation/rod_cameras.hpp"
#include "vservo/simulation/rod_cameras.hpp"
#include "vservo/simulation/hexapod_images.hpp"
#include "vservo/vision/corner_tracker.hpp"
#include "vservo/vision/hexapod_edge_extractor.hpp"
#include "vservo/vision/edge_tracker.hpp"

using namespace vservo;

namespace {
struct I4rFrame {
  I4rModel m = I4rModel::defaultGeometry();
  CameraIntrinsics cam{600, 600, 512, 384, 1024, 768};
  Pose cMb;
  I4rPose pose{Vector3d(0.05, 0.02, -0.97), 0.1};
  JointVector4 q;
  RenderSettings rs;
  I4rFrame() {
    cMb = Pose::Identity();
    cMb.linear() = Vector3d(1, -1, -1).asDiagonal();
    inverseKinematics(m, pose, q);
    rs.noise_std = 2.0;
  }
};

void BM_RenderI4rFrame1024x768(benchmark::State& state) {
  I4rFrame f;
  SceneRenderer r(f.rs);
  const auto sil = rodSilhouettes(f.m, f.cam, f.cMb, f.q, f.pose);
  for (auto _ : state) benchmark::DoNotOptimize(r.renderRods(sil));
}
BENCHMARK(BM_RenderI4rFrame1024x768)->Unit(benchmark::kMillisecond);

void trackEdges(benchmark::State& state, int rods) {
  I4rFrame f;
  SceneRenderer r(f.rs);
  const cv::Mat img = r.renderRods(rodSilhouettes(f.m, f.cam, f.cMb, f.q, f.pose));
  const EdgeImage ei0(img);
  const auto segs = detectSegments(img);
  std::vector<TrackedEdge> edges;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < rods; ++j) {
      const RodImage ri = imageRod(f.m, f.cam, f.cMb, i, j, f.q(i), f.pose);
      for (int e = 0; e < 2; ++e) {
        TrackedEdge coarse, out;
        coarse.line = ri.p[e] / ri.p[e].head<2>().norm();
        coarse.p0 = ri.a_px;
        coarse.p1 = ri.b_px;
        initialiseEdge(ei0, segs, coarse, {}, out);
        edges.push_back(out);
      }
    }
  for (auto _ : state) {
    const EdgeImage ei(img);  // the per-frame conversion is part of the cost
    for (const TrackedEdge& e : edges) {
      TrackedEdge out;
      benchmark::DoNotOptimize(trackEdge(ei, e, {}, out));
    }
  }
  state.counters["edges"] = static_cast<double>(edges.size());
}
void BM_TrackRodEdges_8Edges_OneRodPerLeg(benchmark::State& s) { trackEdges(s, 1); }
void BM_TrackRodEdges_16Edges_BothRods(benchmark::State& s) { trackEdges(s, 2); }
BENCHMARK(BM_TrackRodEdges_8Edges_OneRodPerLeg)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TrackRodEdges_16Edges_BothRods)->Unit(benchmark::kMillisecond);

/// The hexapod's frame: the legs and the plate rendered (1024 x 768), and its 12 edges tracked by
/// HexapodEdgeExtractor (the extractor's whole per-frame work: image conversion, 12 trackEdge).
struct HexapodFrame {
  HexapodModel robot;
  CameraIntrinsics cam{500, 500, 512, 384, 1024, 768};
  Pose cMb = Pose::Identity();
  RenderSettings rs;
  HexapodFrame() {
    Pose bMc = Pose::Identity();
    bMc.translation() = Vector3d(-0.2, 0.2, 0.1);
    const Vector3d z = (Vector3d(0.0, 0.0, 0.9) - bMc.translation()).normalized();
    const Vector3d x = Vector3d::UnitY().cross(z).normalized();
    bMc.linear().col(0) = x;
    bMc.linear().col(1) = z.cross(x);
    bMc.linear().col(2) = z;
    cMb = bMc.inverse();
    rs.noise_std = 2.0;
  }
};

void BM_RenderHexapodFrame1024x768(benchmark::State& state) {
  HexapodFrame f;
  KinematicHexapod robot(f.robot, f.robot.home, 1000.0);
  HexapodCameraSettings cs;
  cs.camera = f.cam;
  cs.cMb = f.cMb;
  RenderedHexapodCamera camera(cs, f.rs, robot);
  Frame frame;
  for (auto _ : state) camera.renderAt(f.robot.home, 0.0, frame);
}
BENCHMARK(BM_RenderHexapodFrame1024x768)->Unit(benchmark::kMillisecond);

void BM_TrackHexapodEdges_12Edges(benchmark::State& state) {
  HexapodFrame f;
  KinematicHexapod robot(f.robot, f.robot.home, 1000.0);
  HexapodCameraSettings cs;
  cs.camera = f.cam;
  cs.cMb = f.cMb;
  RenderedHexapodCamera camera(cs, f.rs, robot);
  Frame frame;
  camera.renderAt(f.robot.home, 0.0, frame);
  HexapodEdgeExtractor tracker(f.robot, f.cam, f.cMb, {});
  Measurements m(0, kHexapodEdges);
  tracker.initialiseAt(f.robot.home);
  tracker.extract(frame, m);  // found once by LSD; then tracked at every iteration
  for (auto _ : state) {
    tracker.extract(frame, m);
    benchmark::DoNotOptimize(m.lines.data());
  }
  state.counters["lost"] = tracker.lostEdges();
}
BENCHMARK(BM_TrackHexapodEdges_12Edges)->Unit(benchmark::kMillisecond);

void BM_DetectSegmentsLsd1024x768(benchmark::State& state) {
  I4rFrame f;
  SceneRenderer r(f.rs);
  const cv::Mat img = r.renderRods(rodSilhouettes(f.m, f.cam, f.cMb, f.q, f.pose));
  for (auto _ : state) benchmark::DoNotOptimize(detectSegments(img));
}
BENCHMARK(BM_DetectSegmentsLsd1024x768)->Unit(benchmark::kMillisecond);

void BM_TrackFourCorners320x240(benchmark::State& state) {
  const CameraIntrinsics cam = CameraIntrinsics::fromMetric(0.004, 110000, 110000, 160, 120, 320, 240);
  RenderSettings rs;
  rs.width = 320;
  rs.height = 240;
  rs.background_level = 90;
  rs.noise_std = 2.0;
  SceneRenderer r(rs);
  const Pose cMo = poseFromTranslationRotationVector({0.01, -0.005, 0.4}, {0.2, -0.15, 0.6});
  const cv::Mat img = r.renderPolygons(cornerTargetPolygons(cam, cMo, 0.04));
  std::array<Vector2d, 4> guess;
  const double h = 0.02, sx[4] = {-1, 1, 1, -1}, sy[4] = {-1, -1, 1, 1};
  for (int i = 0; i < 4; ++i) guess[i] = project(cam, cMo * Vector3d(sx[i] * h, sy[i] * h, 0)).uv;
  CornerTracker t({});
  t.initialise(img, guess);
  for (auto _ : state) {
    t.initialise(img, guess);  // one full search + refinement per frame
    benchmark::DoNotOptimize(t.track(img));
  }
}
BENCHMARK(BM_TrackFourCorners320x240)->Unit(benchmark::kMillisecond);
}  // namespace

BENCHMARK_MAIN();
