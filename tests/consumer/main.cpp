// Uses the installed library: one IBVS control step on a square, checked against a known sign,
// and a PNG written and read back through the image-codec plugin found next to the installed
// libvservo_vision.
#include <cstdio>
#include <fstream>

#include <vservo/control/ibvs.hpp>
#include <vservo/geometry/camera.hpp>
#include <vservo/version.hpp>
#include <vservo/vision/image_files.hpp>

int main() {
  using namespace vservo;
  PointIbvsSettings settings;
  settings.lambda = 1.0;
  PointIbvs ibvs(settings, 4);
  Eigen::Matrix2Xd s_star(2, 4), s(2, 4);
  s_star << -0.1, 0.1, 0.1, -0.1, -0.1, -0.1, 0.1, 0.1;
  s = s_star.array() + 0.02;  // every point shifted right and down
  ibvs.setDesired(s_star, Eigen::VectorXd::Constant(4, 1.0));
  Twist v;
  if (ibvs.step(s, Eigen::VectorXd::Constant(4, 1.0), v) != StepStatus::Ok) return 1;
  // The image must move left/up, so the camera moves right/down (+x, +y) in its own frame.
  std::printf("vservo %s consumer: v = %.4f %.4f %.4f\n", std::string(kVersion).c_str(), v(0), v(1), v(2));
  if (!(v(0) > 0 && v(1) > 0)) return 1;
  const cv::Mat grey(4, 6, CV_8UC1, cv::Scalar(7));
  const std::vector<unsigned char> png = encodePng(grey);
  std::ofstream("consumer_image.png", std::ios::binary).write(reinterpret_cast<const char*>(png.data()),
                                                              static_cast<std::streamsize>(png.size()));
  const cv::Mat back = readImageFile("consumer_image.png", true);
  std::printf("image read back through the installed codecs: %d x %d, first pixel %d\n", back.cols, back.rows,
              back.empty() ? -1 : back.at<unsigned char>(0, 0));
  return (back.cols == 6 && back.rows == 4 && back.at<unsigned char>(0, 0) == 7) ? 0 : 1;
}
