// vision/image_files.hpp: image and video files through the codec plugin. PNG is lossless: what
// encodePng writes readImageFile reads back bit for bit; a corrupt or truncated file is an empty
// image, never a crash; a video written frame by frame is read back with its size, rate and count.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include <opencv2/core.hpp>

#include "vservo/core/error.hpp"
#include "vservo/vision/image_files.hpp"

namespace fs = std::filesystem;
using namespace vservo;

namespace {

fs::path freshDir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("vservo_image_files_" + std::to_string(::getpid())) / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

void writeBytes(const fs::path& p, const std::vector<unsigned char>& bytes) {
  std::ofstream out(p, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

cv::Mat noiseImage(int w, int h, int type, unsigned seed) {
  cv::Mat m(h, w, type);
  cv::RNG rng(seed);
  rng.fill(m, cv::RNG::UNIFORM, 0, 256);
  return m;
}

}  // namespace

TEST(ImageFiles, PngRoundTripIsBitExactInGreyAndColour) {
  const fs::path dir = freshDir("png");
  const cv::Mat grey = noiseImage(37, 23, CV_8UC1, 1);
  const cv::Mat bgr = noiseImage(31, 17, CV_8UC3, 2);
  writeBytes(dir / "grey.png", encodePng(grey));
  writeBytes(dir / "bgr.png", encodePng(bgr));
  EXPECT_TRUE(imageCodecsLoaded());
  const cv::Mat g = readImageFile((dir / "grey.png").string(), true);
  ASSERT_EQ(g.type(), CV_8UC1);
  EXPECT_EQ(cv::norm(g, grey, cv::NORM_INF), 0.0);
  const cv::Mat c = readImageFile((dir / "bgr.png").string(), false);
  ASSERT_EQ(c.type(), CV_8UC3);
  EXPECT_EQ(cv::norm(c, bgr, cv::NORM_INF), 0.0);
  // Colour read as grey: one channel of the same size.
  const cv::Mat cg = readImageFile((dir / "bgr.png").string(), true);
  EXPECT_EQ(cg.type(), CV_8UC1);
  EXPECT_EQ(cg.size(), bgr.size());
  fs::remove_all(dir.parent_path());
}

TEST(ImageFiles, CorruptTruncatedMissingOrNonImageFilesGiveAnEmptyImage) {
  const fs::path dir = freshDir("bad");
  std::vector<unsigned char> png = encodePng(noiseImage(64, 48, CV_8UC1, 3));
  std::vector<unsigned char> truncated(png.begin(), png.begin() + static_cast<long>(png.size() / 2));
  writeBytes(dir / "truncated.png", truncated);
  std::vector<unsigned char> flipped = png;
  for (std::size_t i = 40; i < flipped.size(); i += 7) flipped[i] ^= 0x5A;
  writeBytes(dir / "corrupt.png", flipped);
  writeBytes(dir / "text.png", {'h', 'e', 'l', 'l', 'o'});
  writeBytes(dir / "empty.png", {});
  for (const char* name : {"truncated.png", "corrupt.png", "text.png", "empty.png", "missing.png"})
    EXPECT_TRUE(readImageFile((dir / name).string(), true).empty()) << name;
  fs::remove_all(dir.parent_path());
}

TEST(ImageFiles, EncodePngRefusesWhatPngCannotHold) {
  EXPECT_THROW(encodePng(cv::Mat()), InvalidArgument);
  EXPECT_THROW(encodePng(cv::Mat(4, 4, CV_32FC1, cv::Scalar(0.5))), InvalidArgument);
  EXPECT_THROW(encodePng(cv::Mat(4, 4, CV_8UC2, cv::Scalar(1, 2))), InvalidArgument);
  EXPECT_FALSE(encodePng(cv::Mat(4, 4, CV_16UC1, cv::Scalar(40000))).empty());
  EXPECT_FALSE(encodePng(cv::Mat(4, 4, CV_8UC4, cv::Scalar(1, 2, 3, 4))).empty());
}

TEST(ImageFiles, MjpgVideoIsReadBackWithItsSizeRateAndFrameCount) {
  const fs::path dir = freshDir("video");
  const fs::path avi = dir / "clip.avi";
  {
    VideoWriter w;
    EXPECT_FALSE(w.isOpened());
    ASSERT_TRUE(w.openMjpg(avi.string(), 25.0, 160, 120, false));
    for (int k = 0; k < 12; ++k) {
      cv::Mat frame(120, 160, CV_8UC1, cv::Scalar(20 * k));
      w.write(frame);
    }
    w.release();
  }
  VideoReader r;
  EXPECT_FALSE(r.isOpened());
  EXPECT_FALSE(r.grab()) << "nothing before a successful open";
  ASSERT_TRUE(r.openFile(avi.string()));
  EXPECT_EQ(r.get(VideoProperty::FrameWidth), 160.0);
  EXPECT_EQ(r.get(VideoProperty::FrameHeight), 120.0);
  EXPECT_NEAR(r.get(VideoProperty::Fps), 25.0, 1e-6);
  cv::Mat img;
  int frames = 0;
  double last_mean = -1.0;
  while (r.read(img)) {
    const double mean = cv::mean(img)[0];
    EXPECT_GT(mean, last_mean) << "frame " << frames << " out of order";  // brightness grows by 20 a frame
    last_mean = mean;
    ++frames;
  }
  EXPECT_EQ(frames, 12);
  VideoReader missing;
  EXPECT_FALSE(missing.openFile((dir / "no_such.avi").string()));
  fs::remove_all(dir.parent_path());
}
