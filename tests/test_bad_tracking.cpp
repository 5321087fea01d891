// Bad input for `vservo track` and `vservo calibrate` (docs/robustness.md): the corpus of bad
// tracking files tests/data/bad_tracking/*.yaml (each starts with "# expect: <fragment>" and
// "# expect-line: <line>", as the scenario corpus), features not in the first frame, a corrupt
// first frame, and calibration inputs (bad pattern size, unreadable or mixed-size images, no
// pattern): a clear message naming the file and the field, exit status 2, nothing written.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include <opencv2/imgcodecs.hpp>

#include "cli_helpers.hpp"
#include "real_data.hpp"
#include "vservo/core/error.hpp"
#include "vservo/io/tracking_file.hpp"
#include "vservo/vision/image_sources.hpp"

#include <sys/wait.h>

namespace fs = std::filesystem;
using vservo::testing::runCli;
using namespace vservo;

namespace {
const fs::path kCorpus = fs::path(VSERVO_SOURCE_DIR) / "tests" / "data" / "bad_tracking";

struct BadCase {
  std::string name;
  fs::path path;
  std::string expect;
  int line = -1;
  std::string file;  ///< "# expect-file: NAME": the message names this file of the corpus instead
};
std::ostream& operator<<(std::ostream& os, const BadCase& c) { return os << c.path.string(); }

std::vector<BadCase> corpus() {
  std::vector<BadCase> out;
  for (const auto& e : fs::directory_iterator(kCorpus)) {
    if (e.path().extension() != ".yaml") continue;
    BadCase c{e.path().stem().string(), e.path(), "", -1, ""};
    std::ifstream in(e.path());
    std::string l;
    while (std::getline(in, l) && l.rfind("# expect", 0) == 0) {
      if (l.rfind("# expect: ", 0) == 0) c.expect = l.substr(10);
      if (l.rfind("# expect-line: ", 0) == 0) c.line = std::stoi(l.substr(15));
      if (l.rfind("# expect-file: ", 0) == 0) c.file = (kCorpus / l.substr(15)).string();
    }
    out.push_back(c);
  }
  std::sort(out.begin(), out.end(), [](const BadCase& a, const BadCase& b) { return a.name < b.name; });
  return out;
}

std::string location(const BadCase& c) {
  const std::string f = c.file.empty() ? c.path.string() : c.file;
  return c.line > 0 ? f + ":" + std::to_string(c.line) + ":" : f + ": ";
}

fs::path scratch(const std::string& name) { return vservo::testing::scratchPath("vservo_bad_track", name); }

/// A tracking file on ViSP's line sequence with `features` (YAML list items).
std::string lineTrackingFile(const std::string& source, const std::string& features) {
  return "source:\n  path: " + source +
         "\n  first: 1\ncamera:\n  fx_px: 600\n  fy_px: 600\n  u0_px: 182\n  v0_px: 128\n  width_px: 365\n"
         "  height_px: 256\nfeatures:\n" +
         features + "output:\n  overlay: none\n";
}
}  // namespace

class BadTrackingFile : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadTrackingFile, TheParserNamesTheFileTheLineTheFieldAndTheReason) {
  const BadCase& c = GetParam();
  ASSERT_GE(c.line, 0) << c.path << ": no '# expect-line: N'";
  try {
    loadTrackingFile(c.path);
    FAIL() << c.path << " was accepted";
  } catch (const ScenarioError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(e.line(), c.line) << msg;
    EXPECT_EQ(msg.rfind(location(c), 0), 0u) << msg;
    EXPECT_NE(msg.find(c.expect), std::string::npos) << "message: " << msg << "\nexpected: " << c.expect;
  }
}

// The command line's refusal is one code path for every parser error (the message, exit status
// 2, no folder): it is run on a representative few of the corpus (a YAML syntax error, an
// unknown field, the wrong top level, an impossible lens, a bad camera file), every file's
// message being checked in-process above. Each run starts the whole CLI (1.5 s under a loaded
// CI machine), so the subset keeps the suite fast.
class BadTrackingCli : public ::testing::TestWithParam<BadCase> {};

std::vector<BadCase> cliSubset() {
  std::vector<BadCase> out;
  for (const BadCase& c : corpus())
    for (const char* n : {"yaml_unclosed_bracket", "unknown_top_level_field", "top_level_list",
                          "camera_impossible_distortion", "camera_file_bad_content"})
      if (c.name == n) out.push_back(c);
  return out;
}

TEST(BadTrackingCliSubset, HoldsTheFiveChosenFiles) { EXPECT_EQ(cliSubset().size(), 5u); }

TEST_P(BadTrackingCli, TrackExitsWithTwoAndWritesNothing) {
  const BadCase& c = GetParam();
  const fs::path out = scratch(c.name);
  const auto o = runCli("track '" + c.path.string() + "' --out '" + out.string() + "'");
  EXPECT_EQ(o.status, 2) << o.text;
  EXPECT_EQ(o.text.rfind("vservo: " + location(c), 0), 0u) << o.text;
  EXPECT_FALSE(fs::exists(out));
}

INSTANTIATE_TEST_SUITE_P(Corpus, BadTrackingFile, ::testing::ValuesIn(corpus()),
                         [](const ::testing::TestParamInfo<BadCase>& info) { return info.param.name; });
INSTANTIATE_TEST_SUITE_P(Corpus, BadTrackingCli, ::testing::ValuesIn(cliSubset()),
                         [](const ::testing::TestParamInfo<BadCase>& info) { return info.param.name; });

TEST(BadTrackingRun, AFeatureNotInTheFirstFrameIsRefusedByNameAndNothingIsWritten) {
  VSERVO_REQUIRE_REAL_DATA(vservo::testing::vispImages());
  const fs::path dir = scratch("not_in_first_frame");
  fs::create_directories(dir);
  const std::string src = vservo::testing::vispImages() + "/line/image.%04d.pgm";
  // A dot in the flat bright half of the line sequence, and a line across no edge.
  std::ofstream(dir / "dot.yaml") << lineTrackingFile(src, "  - {name: ghost, type: dot, at_px: [40, 200]}\n");
  std::ofstream(dir / "line.yaml") << lineTrackingFile(src, "  - {name: flat, type: line, points_px: [[10, 150], [80, 240]]}\n");
  for (const char* f : {"dot.yaml", "line.yaml"}) {
    const fs::path out = dir / (std::string(f) + ".out");
    const auto o = runCli("track '" + (dir / f).string() + "' --out '" + out.string() + "'");
    EXPECT_EQ(o.status, 2) << o.text;
    EXPECT_NE(o.text.find("not found in the first frame (image.0001.pgm)"), std::string::npos) << o.text;
    EXPECT_NE(o.text.find(std::string(f) == "dot.yaml" ? "features[0] (dot 'ghost')" : "features[0] (line 'flat')"),
              std::string::npos)
        << o.text;
    EXPECT_FALSE(fs::exists(out)) << "output written";
  }
  // A corrupt first frame: the source's message names the file.
  fs::create_directories(dir / "frames");
  std::ofstream(dir / "frames" / "f_0001.pgm") << "P5\n365 256\n255\n" << std::string(64, 'x');
  std::ofstream(dir / "corrupt.yaml") << lineTrackingFile((dir / "frames" / "f_%04d.pgm").string(),
                                                          "  - {name: d, type: dot, at_px: [40, 200]}\n");
  const auto o = runCli("track '" + (dir / "corrupt.yaml").string() + "' --out '" + (dir / "c.out").string() + "'");
  EXPECT_EQ(o.status, 2) << o.text;
  EXPECT_NE(o.text.find("f_0001.pgm: cannot be read as an image"), std::string::npos) << o.text;
  EXPECT_FALSE(fs::exists(dir / "c.out"));
  fs::remove_all(dir);
}

TEST(BadTrackingRun, AMissingFrameLaterIsAFailedFrameAndTheRunGoesOn) {
  VSERVO_REQUIRE_REAL_DATA(vservo::testing::vispImages());
  const fs::path dir = scratch("gap");
  fs::create_directories(dir / "frames");
  for (int k : {1, 2, 4, 5})
    fs::copy_file(cv::format("%s/mire-2/image.%04d.pgm", vservo::testing::vispImages().c_str(), k),
                  dir / "frames" / cv::format("image.%04d.pgm", k));
  std::ofstream(dir / "frames" / "image.0003.pgm") << "garbage";
  std::ofstream(dir / "t.yaml") << "source:\n  path: frames/image.%04d.pgm\n  first: 1\ncamera:\n  fx_px: 600\n  fy_px: 600\n"
                                   "  u0_px: 192\n  v0_px: 144\n  width_px: 384\n  height_px: 288\nfeatures:\n"
                                   "  - {name: dot1, type: dot, at_px: [85, 179]}\noutput:\n  overlay: none\n";
  const auto o = runCli("track '" + (dir / "t.yaml").string() + "' --out '" + (dir / "out").string() + "' --no-progress");
  EXPECT_EQ(o.status, 1) << o.text;  // ran, one failed frame
  EXPECT_NE(o.text.find("5 frames (1 failed)"), std::string::npos) << o.text;
  const std::string csv = vservo::testing::slurp(dir / "out" / "features.csv");
  EXPECT_NE(csv.find(",dot1,dot,0,nan,nan,nan,nan,nan,nan,nan,not_found"), std::string::npos) << csv;
  EXPECT_NE(csv.find("\n2,"), std::string::npos) << csv;
  EXPECT_NE(csv.find("\n4,"), std::string::npos);  // tracked after the failed frame
  fs::remove_all(dir);
}

TEST(BadCalibrationInput, RefusalsNameTheImageAndWriteNothing) {
  VSERVO_REQUIRE_REAL_DATA(vservo::testing::opencvSamples());
  const fs::path dir = scratch("calibrate");
  fs::create_directories(dir);
  const std::string d = vservo::testing::opencvSamples();
  const std::string views = d + "/left01.jpg " + d + "/left02.jpg " + d + "/left03.jpg";
  std::ofstream(dir / "broken.png") << "\x89PNG\r\n\x1a\n broken";
  struct Case {
    std::string args, expect;
  } cases[] = {
      {views + " --size 9by6 --spacing-mm 25", "--size: '9by6' is not COLSxROWS"},
      {views + " --size 1x6 --spacing-mm 25", "pattern size: columns and rows must be in [2, 200]"},
      {views + " --size 9x6", "--spacing-mm is required"},
      {d + "/left01.jpg " + (dir / "broken.png").string() + " --size 9x6 --spacing-mm 25", "broken.png: cannot be read as an image"},
      {views + " --size 8x6 --spacing-mm 25", "left01.jpg: pattern not found"},
      {d + "/left01.jpg " + d + "/left02.jpg --size 9x6 --spacing-mm 25", "2 usable view(s), at least 3 needed"},
      {(dir / "none_%03d.png").string() + " --size 9x6 --spacing-mm 25", "no file matches the pattern"},
  };
  int k = 0;
  for (const Case& c : cases) {
    const fs::path out = dir / ("out" + std::to_string(k++));
    const auto o = runCli("calibrate " + c.args + " --out '" + out.string() + "'");
    EXPECT_EQ(o.status, 2) << c.args << "\n" << o.text;
    EXPECT_NE(o.text.find(c.expect), std::string::npos) << c.args << "\n" << o.text;
    EXPECT_FALSE(fs::exists(out / "camera.yaml")) << c.args;
  }
  fs::remove_all(dir);
}

TEST(CalibrateCommand, WritesTheCameraBlockThatATrackingFileReads) {
  VSERVO_REQUIRE_REAL_DATA(vservo::testing::vispImages());
  const fs::path dir = scratch("calibrate_ok");
  const auto o = runCli("calibrate '" + vservo::testing::vispImages() +
                        "/calibration/grid36-%02d.pgm' --pattern circles --size 6x6 --spacing-mm 30 --radial 2 "
                        "--no-tangential --out '" + (dir / "cal").string() + "'");
  ASSERT_EQ(o.status, 0) << o.text;
  EXPECT_NE(o.text.find("calibrated from 4 views"), std::string::npos) << o.text;
  const nlohmann::json j = nlohmann::json::parse(vservo::testing::slurp(dir / "cal" / "calibration.json"));
  EXPECT_EQ(j["views"].size(), 4u);
  EXPECT_LT(j["rms_px"].get<double>(), 0.35);
  EXPECT_GT(j["parameters"]["fx_px"]["std"].get<double>(), 0.0);
  // A tracking file takes it as camera_file (relative to the tracking file).
  std::ofstream(dir / "t.yaml") << "source:\n  path: " << vservo::testing::vispImages()
                                << "/calibration/grid36-%02d.pgm\n  first: 1\ncamera_file: cal/camera.yaml\nfeatures:\n"
                                   "  - {name: dot, type: dot, at_px: [140, 72]}\noutput:\n  overlay: none\n";
  const TrackingConfig cfg = loadTrackingFile(dir / "t.yaml");
  EXPECT_NEAR(cfg.camera.fx, j["parameters"]["fx_px"]["value"].get<double>(), 1e-6);
  // Again into the same folder: refused without --overwrite.
  const auto again = runCli("calibrate '" + vservo::testing::vispImages() +
                            "/calibration/grid36-%02d.pgm' --pattern circles --size 6x6 --spacing-mm 30 --out '" +
                            (dir / "cal").string() + "'");
  EXPECT_EQ(again.status, 2);
  EXPECT_NE(again.text.find("already holds results (camera.yaml)"), std::string::npos) << again.text;
  fs::remove_all(dir);
}

TEST(TrackCommand, TracksVispsFourDotsWritesTheOutputsAndExitsZero) {
  VSERVO_REQUIRE_REAL_DATA(vservo::testing::vispImages());
  const fs::path out = scratch("track_ok");
  const fs::path cfg = fs::path(VSERVO_SOURCE_DIR) / "examples" / "tracking" / "visp_mire2_dots.yaml";
  // The first 60 frames (source.max_frames via a copy of the example).
  std::string text = vservo::testing::slurp(cfg);
  text.replace(text.find("  fps: 25\n"), 10, "  fps: 25\n  max_frames: 60\n");
  fs::create_directories(out);
  std::ofstream(out / "t.yaml") << text;
  const auto o = runCli("track '" + (out / "t.yaml").string() + "' --out '" + (out / "r").string() + "' --no-progress");
  ASSERT_EQ(o.status, 0) << o.text;
  const nlohmann::json s = nlohmann::json::parse(vservo::testing::slurp(out / "r" / "summary.json"));
  EXPECT_EQ(s["frames"].get<long>(), 60);
  EXPECT_EQ(s["losses"].get<long>(), 0);
  EXPECT_GT(s["time_per_frame_ms"]["p50"].get<double>(), 0.0);
  const std::string csv = vservo::testing::slurp(out / "r" / "features.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 60 * 4);
  EXPECT_TRUE(fs::exists(out / "r" / "overlay" / "frame_000050.png"));
  fs::remove_all(out);
}

TEST(TrackCommand, WritesAnOverlayVideoOfEveryFrame) {
  VSERVO_REQUIRE_REAL_DATA(vservo::testing::vispImages());
  const fs::path out = scratch("track_video");
  fs::create_directories(out);
  std::string text = vservo::testing::slurp(fs::path(VSERVO_SOURCE_DIR) / "examples" / "tracking" / "visp_line.yaml");
  text.replace(text.find("  overlay: png\n  overlay_every: 8\n"), 34, "  overlay: video\n");
  std::ofstream(out / "t.yaml") << text;
  const auto o = runCli("track '" + (out / "t.yaml").string() + "' --out '" + (out / "r").string() + "' --no-progress");
  ASSERT_EQ(o.status, 0) << o.text;
  ASSERT_TRUE(fs::exists(out / "r" / "overlay.avi"));
  EXPECT_FALSE(fs::exists(out / "r" / ".overlay.part.avi"));
  VideoFileSource video((out / "r" / "overlay.avi").string());
  Frame f;
  int frames = 0;
  while (video.grab({}, f) == FrameStatus::New) ++frames;
  EXPECT_EQ(frames, 33);
  fs::remove_all(out);
}

TEST(TrackCommand, SigintEndsTheRunAndWritesTheFramesSoFar) {
  VSERVO_REQUIRE_REAL_DATA(vservo::testing::vispImages());
  const fs::path out = scratch("track_sigint");
  fs::create_directories(out);
  std::string text = vservo::testing::slurp(fs::path(VSERVO_SOURCE_DIR) / "examples" / "tracking" / "visp_mire2_dots.yaml");
  text.replace(text.find("  overlay_every: 50\n"), 20, "  overlay_every: 1\n");  // slow enough to interrupt
  std::ofstream(out / "t.yaml") << text;
  // SIGINT once the run is under way (its third overlay frame is written), whatever the load of
  // the machine; the shell's status is the command's.
  const std::string r = (out / "r").string();
  const std::string cmd = "bash -c '" + std::string(VSERVO_CLI) + " track \"" + (out / "t.yaml").string() +
                          "\" --out \"" + r + "\" --no-progress > /dev/null 2>&1 & pid=$!; for i in $(seq 600); do "
                          "[ -e \"" + r + "/overlay/frame_000002.png\" ] && break; kill -0 $pid 2>/dev/null || break; "
                          "sleep 0.05; done; kill -INT $pid 2>/dev/null; wait $pid'";
  const int rc = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(rc));
  const nlohmann::json s = nlohmann::json::parse(vservo::testing::slurp(out / "r" / "summary.json"));
  // Interrupted within 50 ms of its third frame, a frame (with its PNG) taking milliseconds.
  EXPECT_LT(s["frames"].get<long>(), 501);
  EXPECT_GE(s["frames"].get<long>(), 3);
  EXPECT_EQ(WEXITSTATUS(rc), 1);
  EXPECT_TRUE(s["interrupted"].get<bool>());
  const std::string csv = vservo::testing::slurp(out / "r" / "features.csv");
  EXPECT_EQ(static_cast<long>(std::count(csv.begin(), csv.end(), '\n')), 1 + 4 * s["frames"].get<long>());
  fs::remove_all(out);
}

// The image codecs (vision/image_files.hpp) are a plugin loaded the first time an image file is
// read: a command that reads none never loads them, and with VSERVO_IMAGE_CODECS=off the first
// read fails with a message naming the switch (what scripts/test-memcheck.sh relies on).
TEST(ImageCodecs, LoadedOnlyWhenAnImageFileIsReadAndASwitchedOffCodecIsNamed) {
  const fs::path dir = scratch("codecs");
  fs::create_directories(dir);
  std::ofstream(dir / "a.png") << "\x89PNG\r\n\x1a\n not an image";
  const std::string images = (dir / "a.png").string() + " " + (dir / "a.png").string() + " " + (dir / "a.png").string();
  const auto help = vservo::testing::runShell("LD_DEBUG=libs " + std::string(VSERVO_CLI) + " --help");
  EXPECT_EQ(help.status, 0) << help.text;
  EXPECT_NE(help.text.find("libvservo_vision"), std::string::npos) << "LD_DEBUG printed nothing?\n" << help.text;
  EXPECT_EQ(help.text.find("libvservo_image_codecs"), std::string::npos) << help.text;
  EXPECT_EQ(help.text.find("libopencv_imgcodecs"), std::string::npos) << help.text;
  const auto run = vservo::testing::runShell("LD_DEBUG=libs " + std::string(VSERVO_CLI) + " run '" +
                          vservo::testing::shippedScenario("ibvs_4pts.yaml") + "' --out '" + (dir / "run").string() + "'");
  EXPECT_EQ(run.status, 0) << run.text;
  EXPECT_EQ(run.text.find("libvservo_image_codecs"), std::string::npos);
  const auto read = vservo::testing::runShell("LD_DEBUG=libs " + std::string(VSERVO_CLI) + " calibrate " + images +
                           " --size 9x6 --spacing-mm 25 --out '" + (dir / "cal").string() + "'");
  EXPECT_EQ(read.status, 2) << read.text;
  EXPECT_NE(read.text.find("libvservo_image_codecs"), std::string::npos) << read.text;
  EXPECT_NE(read.text.find("a.png: cannot be read as an image"), std::string::npos) << read.text;
  const auto off = vservo::testing::runShell("VSERVO_IMAGE_CODECS=off " + std::string(VSERVO_CLI) + " calibrate " + images +
                          " --size 9x6 --spacing-mm 25 --out '" + (dir / "cal_off").string() + "'");
  EXPECT_EQ(off.status, 3) << off.text;
  EXPECT_NE(off.text.find("VSERVO_IMAGE_CODECS=off"), std::string::npos) << off.text;
  EXPECT_FALSE(fs::exists(dir / "cal_off" / "camera.yaml"));
  // vservo track: the same message, exit 3 (not bad input: an installation problem), no output.
  VSERVO_REQUIRE_REAL_DATA(vservo::testing::vispImages());
  const auto track = vservo::testing::runShell("VSERVO_IMAGE_CODECS=off " + std::string(VSERVO_CLI) + " track '" +
                                               std::string(VSERVO_SOURCE_DIR) + "/examples/tracking/visp_line.yaml' --out '" +
                                               (dir / "track_off").string() + "'");
  EXPECT_EQ(track.status, 3) << track.text;
  EXPECT_NE(track.text.find("VSERVO_IMAGE_CODECS=off"), std::string::npos) << track.text;
  EXPECT_FALSE(fs::exists(dir / "track_off"));
  fs::remove_all(dir);
}

// Issue 25, L8: the track overlay had no feature names and no frame number. Synthetic images (a
// dark disc on grey, whose every pixel has equal channels): the overlay's label colour (yellow)
// must appear where the frame label and the feature's name are written.
TEST(TrackOverlay, NamesEachFeatureAndTheFrame) {
  const fs::path dir = scratch("overlay_labels");
  fs::create_directories(dir / "img");
  for (int k = 0; k < 2; ++k) {
    cv::Mat m(120, 160, CV_8UC1, cv::Scalar(200));
    for (int y = 62; y <= 78; ++y)
      for (int x = 92; x <= 108; ++x)
        if ((x - 100) * (x - 100) + (y - 70) * (y - 70) <= 64) m.at<unsigned char>(y, x) = 20;
    ASSERT_TRUE(cv::imwrite((dir / "img" / ("f_" + std::to_string(k) + ".png")).string(), m));
  }
  std::ofstream(dir / "track.yaml") << "source:\n  path: img/f_%d.png\ncamera:\n  fx_px: 200\n  fy_px: 200\n  u0_px: 80\n"
                                       "  v0_px: 60\n  width_px: 160\n  height_px: 120\nfeatures:\n"
                                       "  - {name: spot, type: dot, at_px: [100, 70]}\n";
  const auto o = runCli("track " + (dir / "track.yaml").string() + " --out " + (dir / "out").string() + " --quiet");
  ASSERT_EQ(o.status, 0) << o.text;
  const cv::Mat ov = cv::imread((dir / "out" / "overlay" / "frame_000000.png").string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(ov.empty());
  auto labelled = [&](cv::Rect r) {
    int n = 0;
    for (int y = r.y; y < r.y + r.height; ++y)
      for (int x = r.x; x < r.x + r.width; ++x) {
        const cv::Vec3b p = ov.at<cv::Vec3b>(y, x);
        n += p[2] > 180 && p[1] > 180 && p[0] < 120;  // yellow (BGR 40, 220, 240)
      }
    return n;
  };
  EXPECT_GT(labelled(cv::Rect(0, 0, 100, 20)), 10) << "no frame label at the top left";
  EXPECT_GT(labelled(cv::Rect(104, 52, 50, 16)), 5) << "no feature name beside the dot";
  fs::remove_all(dir);
}
