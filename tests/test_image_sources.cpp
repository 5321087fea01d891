// Camera sources of real images (vision/image_sources.hpp): numbered files, folders in natural
// order, video files, the live camera's refusal, time stamps, and the per-frame failures
// (missing, corrupt, wrong size, truncated video) that must never throw.
#include <cmath>
#include <filesystem>
#include <fstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "real_data.hpp"
#include "vservo/core/error.hpp"
#include "vservo/vision/image_sources.hpp"
#include "vservo/vision/opencv_image.hpp"

namespace fs = std::filesystem;
using namespace vservo;
using vservo::testing::vispImages;

namespace {
fs::path scratch(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("vservo_sources_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

cv::Mat pattern(int w, int h, int k) {
  cv::Mat m(h, w, CV_8UC1, cv::Scalar(40));
  cv::circle(m, cv::Point(10 + 3 * k, h / 2), 6, cv::Scalar(220), cv::FILLED);
  return m;
}

struct Counts {
  int added = 0, failed = 0;
  std::vector<long> indices;
  std::vector<double> times;
  std::vector<std::string> errors;
};

template <typename Source>
Counts drain(Source& src, int limit = 10000) {
  Counts c;
  Frame f;
  for (int i = 0; i < limit; ++i) {
    const FrameStatus st = src.grab({}, f);
    if (st == FrameStatus::Ended) break;
    if (st == FrameStatus::New) {
      ++c.added;
      c.indices.push_back(f.index);
      c.times.push_back(f.capture_time_s);
      EXPECT_TRUE(f.has_image);
    } else if (st == FrameStatus::Failed) {
      ++c.failed;
      c.errors.push_back(src.lastError());
    }
  }
  return c;
}
}  // namespace

TEST(ImageFileSource, ReadsTheThirtyThreeFramesOfVispsLineSequenceWithAGivenRate) {
  VSERVO_REQUIRE_REAL_DATA(vispImages());
  ImageSourceSettings s;
  s.first = 1;
  s.fps = 30.0;
  ImageFileSource src(vispImages() + "/line/image.%04d.pgm", s);
  EXPECT_EQ(src.files().size(), 33u);
  Frame f;
  ASSERT_EQ(src.grab({}, f), FrameStatus::New);
  EXPECT_EQ(f.image.channels, 1);
  const int w = f.image.width, h = f.image.height;
  EXPECT_GT(w, 100);
  const Counts c = drain(src);
  EXPECT_EQ(c.added, 32);
  EXPECT_EQ(c.failed, 0);
  EXPECT_EQ(c.indices.back(), 32);
  EXPECT_DOUBLE_EQ(c.times.back(), 32.0 / 30.0);
  (void)h;
}

TEST(ImageFileSource, EveryThirdFrameKeepsTheSequencesIndicesAndTimes) {
  VSERVO_REQUIRE_REAL_DATA(vispImages());
  ImageSourceSettings s;
  s.first = 1;
  s.fps = 25.0;
  s.step = 3;
  ImageFileSource src(vispImages() + "/line/image.%04d.pgm", s);
  const Counts c = drain(src);
  ASSERT_EQ(c.added, 11);  // 0, 3, ..., 30
  EXPECT_EQ(c.indices[1], 3);
  EXPECT_DOUBLE_EQ(c.times[10], 30.0 / 25.0);
}

TEST(ImageFileSource, AFolderIsReadInNaturalOrder) {
  const fs::path dir = scratch("natural");
  for (int k : {10, 2, 1, 33}) cv::imwrite((dir / ("img" + std::to_string(k) + ".png")).string(), pattern(64, 48, k));
  std::ofstream(dir / "notes.txt") << "not an image";
  ImageFileSource src(dir.string());
  ASSERT_EQ(src.files().size(), 4u);
  EXPECT_EQ(fs::path(src.files()[0]).filename(), "img1.png");
  EXPECT_EQ(fs::path(src.files()[1]).filename(), "img2.png");
  EXPECT_EQ(fs::path(src.files()[2]).filename(), "img10.png");
  EXPECT_EQ(fs::path(src.files()[3]).filename(), "img33.png");
  std::vector<std::string> names = {"a10b2", "a2b10", "a2b9", "a01b1", "a1b1"};
  naturalSort(names);
  EXPECT_EQ(names, (std::vector<std::string>{"a1b1", "a01b1", "a2b9", "a2b10", "a10b2"}));
  // Time stamps from the files' modification times (no rate given): relative to the first.
  const Counts c = drain(src);
  EXPECT_EQ(c.added, 4);
  EXPECT_DOUBLE_EQ(c.times[0], 0.0);
  fs::remove_all(dir);
}

TEST(ImageFileSource, MissingCorruptAndWrongSizeFramesFailAloneAndTheSequenceGoesOn) {
  const fs::path dir = scratch("faults");
  for (int k : {0, 1, 4, 5}) cv::imwrite((dir / cv::format("f_%03d.pgm", k)).string(), pattern(64, 48, k));
  std::ofstream(dir / "f_002.pgm") << "P5\n64 48\n255\n" << std::string(100, 'x');  // truncated
  cv::imwrite((dir / "f_003.pgm").string(), pattern(80, 48, 3));                    // wrong size
  cv::imwrite((dir / "f_007.pgm").string(), pattern(64, 48, 7));                    // 6 missing
  ImageSourceSettings s;
  s.fps = 10.0;
  ImageFileSource src((dir / "f_%03d.pgm").string(), s);
  EXPECT_EQ(src.files().size(), 8u);
  const Counts c = drain(src);
  EXPECT_EQ(c.added, 5);
  ASSERT_EQ(c.failed, 3);
  EXPECT_NE(c.errors[0].find("f_002.pgm: cannot be read as an image"), std::string::npos) << c.errors[0];
  EXPECT_NE(c.errors[1].find("f_003.pgm: is 80 x 48 px, the sequence's frames are 64 x 48"), std::string::npos)
      << c.errors[1];
  EXPECT_NE(c.errors[2].find("f_006.pgm: missing"), std::string::npos) << c.errors[2];
  EXPECT_EQ(c.indices, (std::vector<long>{0, 1, 4, 5, 7}));
  fs::remove_all(dir);
}

TEST(ImageFileSource, RefusesPatternsAndFoldersWithoutImagesByName) {
  const fs::path dir = scratch("empty");
  try {
    ImageFileSource src((dir / "image.%04d.pgm").string());
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("no file matches the pattern"), std::string::npos) << e.what();
  }
  try {
    ImageFileSource src(dir.string());
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("holds no image file"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ImageFileSource((dir / "image.%d_%d.pgm").string()), InvalidArgument);
  EXPECT_EQ(formatFramePattern("image.%04d.pgm", 7), "image.0007.pgm");
  EXPECT_EQ(formatFramePattern("100%%_%d.png", 12), "100%_12.png");
  fs::remove_all(dir);
}

TEST(VideoFileSource, ReadsAWrittenVideoWithTheFilesTimeStamps) {
  const fs::path dir = scratch("video");
  const std::string file = (dir / "clip.avi").string();
  {
    cv::VideoWriter w(file, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25.0, cv::Size(64, 48), false);
    ASSERT_TRUE(w.isOpened()) << "this OpenCV cannot write MJPG AVI";
    for (int k = 0; k < 20; ++k) w.write(pattern(64, 48, k));
  }
  VideoFileSource src(file);
  EXPECT_NEAR(src.fileFps(), 25.0, 1e-6);
  EXPECT_EQ(src.frameCount(), 20);
  const Counts c = drain(src);
  EXPECT_EQ(c.added, 20);
  EXPECT_EQ(c.failed, 0);
  for (int k = 0; k < c.added; ++k) EXPECT_NEAR(c.times[k], k / 25.0, 1e-3) << k;
  // Every other frame.
  ImageSourceSettings s;
  s.step = 2;
  VideoFileSource half(file, s);
  const Counts h = drain(half);
  EXPECT_EQ(h.added, 10);
  EXPECT_EQ(h.indices[3], 6);
  fs::remove_all(dir);
}

TEST(VideoFileSource, ATruncatedVideoEndsOrFailsPerFrameNeverThrows) {
  const fs::path dir = scratch("truncated");
  const std::string file = (dir / "clip.avi").string();
  {
    cv::VideoWriter w(file, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25.0, cv::Size(64, 48), false);
    ASSERT_TRUE(w.isOpened());
    for (int k = 0; k < 40; ++k) w.write(pattern(64, 48, k));
  }
  fs::resize_file(file, fs::file_size(file) / 2);
  try {
    VideoFileSource src(file);
    const Counts c = drain(src);
    EXPECT_LT(c.added, 40);  // the second half is gone
    for (const std::string& e : c.errors) EXPECT_NE(e.find("clip.avi: frame"), std::string::npos) << e;
  } catch (const InvalidArgument& e) {
    // A container whose index was cut off may not open at all: a clear error naming the file.
    EXPECT_NE(std::string(e.what()).find("clip.avi"), std::string::npos);
  }
  std::ofstream(dir / "garbage.mp4") << std::string(5000, 'g');
  try {
    VideoFileSource src((dir / "garbage.mp4").string());
    FAIL() << "opened garbage as a video";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("garbage.mp4: cannot be opened as a video"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

TEST(LiveCameraSource, AMissingDeviceIsAClearError) {
  const std::string dev = "/dev/video57";
  ASSERT_FALSE(fs::exists(dev));
  try {
    LiveCameraSource cam(dev);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("no camera at /dev/video57"), std::string::npos) << e.what();
  }
  EXPECT_THROW(LiveCameraSource("/dev/null"), InvalidArgument);
  EXPECT_THROW(openImageSource("v4l2:57"), InvalidArgument);
}
