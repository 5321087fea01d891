// Built as C++17 (ViSP 3.5's headers are not valid C++20). See visp_tasks.hpp.
#include <visp3/core/vpColVector.h>
#include <visp3/visual_features/vpFeaturePoint.h>
#include <visp3/vs/vpServo.h>

#include <vector>

#include "visp_servo.hpp"

namespace vservo::bench {

struct VispPointServo::Impl {
  vpServo task;
  std::vector<vpFeaturePoint> p, pd;
};

VispPointServo::VispPointServo(int n, const double* x_star, const double* y_star, const double* Z_star,
                               double lambda)
    : impl_(new Impl) {
  impl_->p.resize(n);
  impl_->pd.resize(n);
  impl_->task.setServo(vpServo::EYEINHAND_CAMERA);
  impl_->task.setInteractionMatrixType(vpServo::CURRENT, vpServo::PSEUDO_INVERSE);
  impl_->task.setLambda(lambda);
  for (int i = 0; i < n; ++i) {
    impl_->pd[i].buildFrom(x_star[i], y_star[i], Z_star[i]);
    impl_->p[i].buildFrom(x_star[i], y_star[i], Z_star[i]);
    impl_->task.addFeature(impl_->p[i], impl_->pd[i]);
  }
}

VispPointServo::~VispPointServo() { impl_->task.kill(); }

void VispPointServo::setCurrent(const double* x, const double* y, const double* Z) {
  for (std::size_t i = 0; i < impl_->p.size(); ++i) impl_->p[i].buildFrom(x[i], y[i], Z[i]);
}

void VispPointServo::computeControlLaw(double* v6) {
  const vpColVector v = impl_->task.computeControlLaw();
  for (int k = 0; k < 6; ++k) v6[k] = v[k];
}

}  // namespace vservo::bench
