#include "visp_trackers.hpp"

#include <chrono>
#include <cmath>

#include <visp3/blob/vpDot2.h>
#include <visp3/core/vpCameraParameters.h>
#include <visp3/core/vpImage.h>
#include <visp3/core/vpThetaUVector.h>
#include <visp3/detection/vpDetectorAprilTag.h>
#include <visp3/io/vpImageIo.h>
#include <visp3/me/vpMe.h>
#include <visp3/me/vpMeLine.h>
#include <visp3/vision/vpCalibration.h>

namespace vispcmp {

namespace {
double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

LineRun meLine(const std::vector<std::string>& files, Pt a, Pt b) {
  LineRun r;
  vpImage<unsigned char> I;
  vpMe me;
  me.setRange(10);
  me.setThreshold(15000);
  me.setSampleStep(3);
  vpMeLine line;
  line.setMe(&me);
  line.setDisplay(vpMeSite::NONE);
  double total = 0.0;
  bool alive = true;
  for (std::size_t k = 0; k < files.size(); ++k) {
    vpImageIo::read(I, files[k]);
    bool ok = alive;
    try {
      const auto t0 = std::chrono::steady_clock::now();
      if (k == 0) line.initTracking(I, vpImagePoint(a.v, a.u), vpImagePoint(b.v, b.u));
      else if (alive) line.track(I);
      if (k > 0) total += since(t0);
    } catch (...) {
      ok = alive = false;
    }
    std::array<double, 4> e{};
    if (ok) {
      vpImagePoint p1, p2;
      line.getExtremities(p1, p2);
      e = {p1.get_u(), p1.get_v(), p2.get_u(), p2.get_v()};
    }
    r.ends.push_back(e);
    r.ok.push_back(ok);
  }
  r.ms_per_frame = files.size() > 1 ? total / static_cast<double>(files.size() - 1) : 0.0;
  return r;
}

DotRun dot2(const std::vector<std::string>& files, const std::vector<Pt>& seeds) {
  DotRun r;
  vpImage<unsigned char> I;
  std::vector<vpDot2> dots(seeds.size());
  std::vector<bool> alive(seeds.size(), true);
  double total = 0.0;
  for (std::size_t k = 0; k < files.size(); ++k) {
    vpImageIo::read(I, files[k]);
    std::vector<Pt> c(seeds.size());
    std::vector<bool> ok(seeds.size(), false);
    const auto t0 = std::chrono::steady_clock::now();
    for (std::size_t i = 0; i < seeds.size(); ++i) {
      if (!alive[i]) continue;
      try {
        if (k == 0) {
          dots[i].setGraphics(false);
          dots[i].setGrayLevelPrecision(0.8);
          dots[i].setSizePrecision(0.5);
          dots[i].initTracking(I, vpImagePoint(seeds[i].v, seeds[i].u));
        } else {
          dots[i].track(I);
        }
        c[i] = {dots[i].getCog().get_u(), dots[i].getCog().get_v()};
        ok[i] = true;
      } catch (...) {
        alive[i] = false;
      }
    }
    if (k > 0) total += since(t0);
    r.cog.push_back(c);
    r.ok.push_back(ok);
  }
  r.ms_per_frame = files.size() > 1 ? total / static_cast<double>(files.size() - 1) : 0.0;
  return r;
}

std::vector<Tag> aprilTags(const std::string& file, const std::string& family, double fx, double fy, double u0,
                           double v0, double tag_size_m, double* ms) {
  vpImage<unsigned char> I;
  vpImageIo::read(I, file);
  vpDetectorAprilTag::vpAprilTagFamily fam = vpDetectorAprilTag::TAG_36h11;
  if (family == "25h9") fam = vpDetectorAprilTag::TAG_25h9;
  if (family == "16h5") fam = vpDetectorAprilTag::TAG_16h5;
  vpDetectorAprilTag det(fam);
  det.setAprilTagQuadDecimate(1.0);
  vpCameraParameters cam;
  cam.initPersProjWithoutDistortion(fx, fy, u0, v0);
  const auto t0 = std::chrono::steady_clock::now();
  det.detect(I);
  if (ms) *ms = since(t0);
  std::vector<Tag> out;
  for (std::size_t i = 0; i < det.getNbObjects(); ++i) {
    Tag t;
    const std::string msg = det.getMessage(i);
    const std::size_t at = msg.find("id: ");
    t.id = at == std::string::npos ? -1 : std::stoi(msg.substr(at + 4));
    const std::vector<vpImagePoint> p = det.getPolygon(i);
    for (std::size_t k = 0; k < 4 && k < p.size(); ++k) t.corners[k] = {p[k].get_u(), p[k].get_v()};
    vpHomogeneousMatrix cMo;
    if (tag_size_m > 0.0 && det.getPose(i, tag_size_m, cam, cMo)) {
      const vpThetaUVector tu(cMo);
      t.pose = {cMo[0][3], cMo[1][3], cMo[2][3], tu[0], tu[1], tu[2]};
    }
    out.push_back(t);
  }
  return out;
}

CalibRun vpCalibrate(const std::vector<CalibView>& views, int width, int height) {
  CalibRun r;
  std::vector<vpCalibration> table;
  for (const CalibView& v : views) {
    vpCalibration c;
    c.clearPoint();
    for (std::size_t k = 0; k < v.oP.size(); ++k) {
      vpImagePoint ip(v.uv[k].v, v.uv[k].u);
      c.addPoint(v.oP[k][0], v.oP[k][1], v.oP[k][2], ip);
    }
    table.push_back(c);
  }
  vpCameraParameters cam;
  cam.initPersProjWithoutDistortion(600.0, 600.0, width / 2.0, height / 2.0);
  double err = 0.0;
  const auto t0 = std::chrono::steady_clock::now();
  vpCalibration::computeCalibrationMulti(vpCalibration::CALIB_VIRTUAL_VS, table, cam, err, false);
  vpCalibration::computeCalibrationMulti(vpCalibration::CALIB_VIRTUAL_VS_DIST, table, cam, err, false);
  r.ms = since(t0);
  r.px = cam.get_px();
  r.py = cam.get_py();
  r.u0 = cam.get_u0();
  r.v0 = cam.get_v0();
  r.kud = cam.get_kud();
  r.kdu = cam.get_kdu();
  double ss = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < views.size(); ++i) {
    const vpHomogeneousMatrix& M = table[i].cMo_dist;
    for (std::size_t k = 0; k < views[i].oP.size(); ++k) {
      const auto& P = views[i].oP[k];
      const double X = M[0][0] * P[0] + M[0][1] * P[1] + M[0][2] * P[2] + M[0][3];
      const double Y = M[1][0] * P[0] + M[1][1] * P[1] + M[1][2] * P[2] + M[1][3];
      const double Z = M[2][0] * P[0] + M[2][1] * P[1] + M[2][2] * P[2] + M[2][3];
      const double x = X / Z, y = Y / Z, d = 1.0 + r.kud * (x * x + y * y);
      const double du = r.u0 + r.px * x * d - views[i].uv[k].u, dv = r.v0 + r.py * y * d - views[i].uv[k].v;
      ss += du * du + dv * dv;
      ++n;
    }
  }
  r.rms_px = n ? std::sqrt(ss / static_cast<double>(n)) : 0.0;
  return r;
}

}  // namespace vispcmp
