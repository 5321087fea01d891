#include "vservo/control/pbvs.hpp"

#include "vservo/core/error.hpp"

namespace vservo {

namespace {
TaskSettings pbvsTask(const PbvsSettings& s) {
  TaskSettings t;
  t.features = {s.error == PbvsError::CdMc ? TaskFeatureKind::TranslationCdMc : TaskFeatureKind::TranslationCMo,
                TaskFeatureKind::ThetaUCdRc};
  t.gain = s.gain;
  t.interaction = s.interaction;
  t.inverse = s.inverse;
  return t;
}
}  // namespace

bool isRotation(const Matrix3d& R) {
  if (!R.allFinite()) return false;
  const double orth = (R.transpose() * R - Matrix3d::Identity()).cwiseAbs().maxCoeff();
  return orth <= 1e-6 && R.determinant() > 0.0;
}

std::string PbvsSettings::validate() const {
  if (std::string why = gain.validate(); !why.empty()) return "gain." + why;
  if (std::string why = inverse.validate(); !why.empty()) return "inverse." + why;
  return {};
}

Pbvs::Pbvs(const PbvsSettings& settings)
    : settings_(settings), task_(pbvsTask(settings)), current_(task_.makeFeatures()) {
  if (const std::string why = settings.validate(); !why.empty()) throw InvalidArgument("Pbvs settings: " + why);
}

void Pbvs::setDesired(const Pose& cdMo) {
  if (!cdMo.matrix().allFinite()) throw InvalidArgument("Pbvs::setDesired: cdMo must be finite");
  if (!isRotation(cdMo.linear()))
    throw InvalidArgument("Pbvs::setDesired: the rotation of cdMo is not a rotation (R^T R != I or det R < 0, to 1e-6)");
  cdMo_ = cdMo;
  TaskFeatures d = task_.makeFeatures();
  if (settings_.error == PbvsError::CMo) d.setTranslationCMo(0, cdMo.translation());
  task_.setDesired(d);
}

StepStatus Pbvs::step(const Pose& cMo, Twist& cV) {
  cV.setZero();
  if (!task_.hasDesired()) return status_ = StepStatus::InvalidInput;
  if (!cMo.matrix().allFinite()) return status_ = StepStatus::NotFinite;
  if (!isRotation(cMo.linear())) return status_ = StepStatus::InvalidInput;
  // c*Rc = c*Ro cRo^T, c*t_c = c*t_o - c*Rc c t_o
  Pose cdMc;
  cdMc.linear() = cdMo_.linear() * cMo.linear().transpose();
  cdMc.translation() = cdMo_.translation() - cdMc.linear() * cMo.translation();
  if (settings_.error == PbvsError::CdMc)
    current_.setTranslationCdMc(0, cdMc);
  else
    current_.setTranslationCMo(0, cMo.translation());
  current_.setThetaU(1, cdMc.linear());
  return status_ = task_.step(current_, cV);
}

}  // namespace vservo
