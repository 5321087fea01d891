// python/src/bind_geometry.cpp - SE(3), twist transforms, the pinhole camera, and the image
// features: points and their interaction matrix, cylinder edges, the six planning features.
#include <cmath>

#include "common.hpp"
#include "vservo/core/format.hpp"
#include "vservo/features/cylinder_edge.hpp"
#include "vservo/features/point.hpp"
#include "vservo/features/six_features.hpp"
#include "vservo/geometry/camera.hpp"
#include "vservo/geometry/se3.hpp"

namespace vservo::python {

namespace {
double finiteNumber(double x, const char* n) {
  if (!std::isfinite(x)) throwValue(std::string(n) + ": not finite (a NaN or Inf)");
  return x;
}
}  // namespace

void bindGeometry(py::module_& m) {
  // ---- SE(3) ----
  m.def("skew", [](Arr w) { return Matrix3d(skew(v3(w, "w"))); }, py::arg("w"),
        "Skew-symmetric matrix [w]x (3x3) with [w]x p = w x p.");
  m.def("exp_so3", [](Arr phi) { return Matrix3d(expSO3(finite3(phi, "phi"))); }, py::arg("phi"),
        "Rotation matrix exp([phi]x) of a rotation vector phi = theta u (rad), 3x3. ValueError if not finite.");
  m.def("log_so3", [](Arr R) { return Vector3d(logSO3(readFixed<3, 3>(R, "R"))); }, py::arg("R"),
        "Rotation vector theta u (rad, theta in [0, pi]) of the 3x3 rotation R.");
  m.def("exp_se3", [](Arr xi) { return poseMatrix(expSE3(finite6(xi, "xi"))); }, py::arg("xi"),
        "exp of the se(3) element xi = (rho, phi) (m, rad): the 4x4 motion after moving along the\n"
        "constant body twist xi for unit time (closed form).");
  m.def("log_se3", [](Arr M) { return Vector6d(logSE3(readPose(M, "M"))); }, py::arg("M"),
        "Inverse of exp_se3: xi = (rho, phi) (m, rad) of the 4x4 motion M (rotation angle < pi).");
  m.def("twist_transform", [](Arr aMb) { return Matrix6d(twistTransform(readPose(aMb, "aMb"))); },
        py::arg("aMb"),
        "Twist transform aVb (6x6) of the 4x4 pose aMb: a twist (v, w) expressed in b re-expressed in a,\n"
        "aVb = [aRb [atb]x aRb; 0 aRb].");
  m.def("integrate_body_twist",
        [](Arr wMc, Arr cV, double dt) {
          return poseMatrix(integrateBodyTwist(readPose(wMc, "wMc"), finite6(cV, "cV"), finiteNumber(dt, "dt")));
        },
        py::arg("wMc"), py::arg("cV"), py::arg("dt"),
        "wMc(t + dt) = wMc(t) exp(cV dt): the pose after dt seconds of the constant twist cV (m/s, rad/s)\n"
        "expressed in the moving frame c. Exact for any dt.");
  m.def("rotation_angle", [](Arr R) { return rotationAngle(readFixed<3, 3>(R, "R")); }, py::arg("R"),
        "Rotation angle of the 3x3 rotation R, rad, in [0, pi].");
  m.def("rotation_from_rpy",
        [](double r, double p, double y) {
          return Matrix3d(rotationFromRpy(finiteNumber(r, "roll"), finiteNumber(p, "pitch"), finiteNumber(y, "yaw")));
        },
        py::arg("roll"), py::arg("pitch"), py::arg("yaw"), "R = Rz(yaw) Ry(pitch) Rx(roll) (rad), 3x3. ValueError if not finite.");
  m.def("pose",
        [](Arr t, Arr thetau) {
          return poseMatrix(poseFromTranslationRotationVector(finite3(t, "t"), finite3(thetau, "thetau")));
        },
        py::arg("t"), py::arg("thetau") = Vector3d::Zero(),
        "4x4 pose aMb from the translation t (m) and the rotation vector theta u (rad) of b in a.\n"
        "ValueError naming t or thetau when it is not 3 finite numbers.");
  m.def("left_jacobian_so3", [](Arr phi) { return Matrix3d(leftJacobianSO3(v3(phi, "phi"))); },
        py::arg("phi"), "SO(3) left Jacobian J_l(phi) (3x3): exp(phi + d) = exp(J_l d) exp(phi) + O(|d|^2).");
  m.def("right_jacobian_se3", [](Arr xi) { return Matrix6d(rightJacobianSE3(v6(xi, "xi"))); },
        py::arg("xi"), "SE(3) right Jacobian J_r(xi) (6x6), xi = (rho, phi): exp(xi + d) = exp(xi) exp(J_r d + O(|d|^2)).");

  // ---- camera ----
  py::class_<LensDistortion>(m, "LensDistortion",
                             "OpenCV's radial-tangential lens model on normalised coordinates (geometry/camera.hpp):\n"
                             "x_d = x (1 + k1 r^2 + k2 r^4 + k3 r^6) + 2 p1 x y + p2 (r^2 + 2 x^2), y_d likewise\n"
                             "(r^2 = x^2 + y^2; x, y undistorted normalised). All zero: an ideal pinhole.")
      .def(py::init([](double k1, double k2, double p1, double p2, double k3) { return LensDistortion{k1, k2, p1, p2, k3}; }),
           py::arg("k1") = 0.0, py::arg("k2") = 0.0, py::arg("p1") = 0.0, py::arg("p2") = 0.0, py::arg("k3") = 0.0,
           "The coefficients in OpenCV's order (k1, k2, p1, p2, k3); not validated here (validate()).")
      .def_readwrite("k1", &LensDistortion::k1, "radial, r^2")
      .def_readwrite("k2", &LensDistortion::k2, "radial, r^4")
      .def_readwrite("p1", &LensDistortion::p1, "tangential")
      .def_readwrite("p2", &LensDistortion::p2, "tangential")
      .def_readwrite("k3", &LensDistortion::k3, "radial, r^6")
      .def("is_zero", &LensDistortion::isZero, "True for the ideal pinhole (every coefficient 0)")
      .def("validate", &LensDistortion::validate, "'' when every coefficient is finite, else 'k1: ...' naming the first bad one")
      .def("distort", [](const LensDistortion& d, Arr xy) { return mapPoints(xy, "xy", [&](const Vector2d& q) { return d.distort(q); }); }, py::arg("xy"), "Undistorted normalised (2 x n) -> distorted normalised (2 x n).")
      .def("undistort", [](const LensDistortion& d, Arr xd) {
             return mapPoints(xd, "xd", [&](const Vector2d& q) {
               Vector2d xy;
               d.undistort(q, xy);
               return xy;
             });
           }, py::arg("xd"),
           "Distorted normalised (2 x n) -> undistorted (2 x n), Newton's method to 1e-14; NaN columns where\n"
           "the model has no inverse (beyond the fold of a strongly negative k1).")
      .def("jacobian", [](const LensDistortion& d, Arr xy) { return Eigen::Matrix2d(d.jacobian(readFixed<2, 1>(xy, "xy"))); },
           py::arg("xy"), "d(distort)/d(xy) at one undistorted normalised point (2,): 2 x 2.")
      .def("max_radius", &LensDistortion::maxRadius, py::arg("min_slope") = 0.0,
           "The largest undistorted radius up to which the radial map increases with a slope above min_slope\n"
           "(inf when it always does); beyond it (min_slope = 0) points fold back into the image.")
      .def("__repr__", [](const LensDistortion& d) {
        return "LensDistortion(k1=" + formatNumber(d.k1) + ", k2=" + formatNumber(d.k2) + ", p1=" + formatNumber(d.p1) +
               ", p2=" + formatNumber(d.p2) + ", k3=" + formatNumber(d.k3) + ")";
      });
  py::class_<CameraIntrinsics>(m, "CameraIntrinsics",
                               "Pinhole intrinsics. Camera frame c: z along the optical axis, x right, y down.\n"
                               "Pixel frame: origin at the top-left corner, u right, v down (pixels).\n"
                               "u = u0 + fx x, v = v0 + fy y with x = X/Z, y = Y/Z.")
      .def(py::init([](double fx, double fy, double u0, double v0, int width, int height, const LensDistortion& distortion) {
             CameraIntrinsics k{fx, fy, u0, v0, width, height};
             k.distortion = distortion;
             return k;
           }),
           py::arg("fx") = 0.0, py::arg("fy") = 0.0, py::arg("u0") = 0.0, py::arg("v0") = 0.0,
           py::arg("width") = 0, py::arg("height") = 0, py::arg("distortion") = LensDistortion{},
           "fx, fy: focal lengths (px); u0, v0: principal point (px); width, height: image size (px);\n"
           "distortion: the lens (LensDistortion; default: none, an ideal pinhole).\n"
           "Not validated here: call validate() (or any vservo setup that takes a camera does).")
      .def_readwrite("fx", &CameraIntrinsics::fx, "focal length along u, px")
      .def_readwrite("fy", &CameraIntrinsics::fy, "focal length along v, px")
      .def_readwrite("u0", &CameraIntrinsics::u0, "principal point u, px")
      .def_readwrite("v0", &CameraIntrinsics::v0, "principal point v, px")
      .def_readwrite("width", &CameraIntrinsics::width, "image width, px")
      .def_readwrite("height", &CameraIntrinsics::height, "image height, px")
      .def_readwrite("distortion", &CameraIntrinsics::distortion,
                     "the lens (LensDistortion; a copy: assign camera.distortion = ... to change it)")
      .def("has_distortion", &CameraIntrinsics::hasDistortion, "False for the ideal pinhole")
      .def_static("from_metric", &CameraIntrinsics::fromMetric, py::arg("focal_m"), py::arg("px_per_m_x"),
                  py::arg("px_per_m_y"), py::arg("u0"), py::arg("v0"), py::arg("width"), py::arg("height"),
                  "fx = focal_m px_per_m_x, fy = focal_m px_per_m_y (the papers' Table I style).")
      .def("validate", &CameraIntrinsics::validate, "'' when valid, else 'field: reason'.")
      .def_property_readonly("K", &CameraIntrinsics::K, "3x3 intrinsic matrix")
      .def_property_readonly("Kinv", &CameraIntrinsics::Kinv, "its inverse")
      .def("to_normalized", [](const CameraIntrinsics& k, Arr uv) { return mapPoints(uv, "uv", [&](const Vector2d& q) { return k.toNormalized(q); }); }, py::arg("uv"), "Pixels (2 x n) -> normalised coordinates (2 x n).")
      .def("to_pixel", [](const CameraIntrinsics& k, Arr xy) { return mapPoints(xy, "xy", [&](const Vector2d& q) { return k.toPixel(q); }); }, py::arg("xy"), "Normalised coordinates (2 x n) -> pixels (2 x n).")
      .def("image_pixel", [](const CameraIntrinsics& k, Arr xy) { return mapPoints(xy, "xy", [&](const Vector2d& q) { return k.imagePixel(q); }); }, py::arg("xy"), "Undistorted normalised (2 x n) -> image pixels (2 x n), through the lens (where the camera sees them).")
      .def("normalized_from_image", [](const CameraIntrinsics& k, Arr uv) { return mapPoints(uv, "uv", [&](const Vector2d& q) { return k.normalizedFromImage(q); }); }, py::arg("uv"), "Measured image pixels (2 x n) -> undistorted normalised (2 x n); NaN where the lens has no inverse.")
      .def("ideal_from_image", [](const CameraIntrinsics& k, Arr uv) { return mapPoints(uv, "uv", [&](const Vector2d& q) { return k.idealFromImage(q); }); }, py::arg("uv"), "Image pixels (2 x n) -> ideal (undistorted) pixels (2 x n).")
      .def("image_from_ideal", [](const CameraIntrinsics& k, Arr uv) { return mapPoints(uv, "uv_ideal", [&](const Vector2d& q) { return k.imageFromIdeal(q); }); }, py::arg("uv_ideal"), "Ideal pixels (2 x n) -> image pixels (2 x n), through the lens.")
      .def("contains", [](const CameraIntrinsics& k, Arr uv, double margin) {
             return k.contains(readFixed<2, 1>(uv, "uv"), margin);
           }, py::arg("uv"), py::arg("margin") = 0.0, "True when the pixel (u, v) is inside the image shrunk by margin px.")
      .def("__repr__", [](const CameraIntrinsics& k) {
        return "CameraIntrinsics(fx=" + formatNumber(k.fx) + ", fy=" + formatNumber(k.fy) + ", u0=" +
               formatNumber(k.u0) + ", v0=" + formatNumber(k.v0) + ", width=" + std::to_string(k.width) +
               ", height=" + std::to_string(k.height) +
               (k.hasDistortion() ? ", distortion=LensDistortion(k1=" + formatNumber(k.distortion.k1) + ", k2=" +
                                        formatNumber(k.distortion.k2) + ", p1=" + formatNumber(k.distortion.p1) + ", p2=" +
                                        formatNumber(k.distortion.p2) + ", k3=" + formatNumber(k.distortion.k3) + "))"
                                  : std::string(")"));
      });

  py::class_<Projection>(m, "Projection", "Projection of one 3D point.")
      .def_readonly("xy", &Projection::xy, "normalised coordinates (2,) (NaN unless projected)")
      .def_readonly("uv", &Projection::uv, "pixel coordinates (2,)")
      .def_readonly("Z", &Projection::Z, "depth along the optical axis, m")
      .def_readonly("visibility", &Projection::visibility, "InView, OutsideImage, BehindCamera or InvalidCamera");
  m.def("project",
        [](const CameraIntrinsics& k, Arr cP, double min_depth) { return project(k, v3(cP, "cP"), min_depth); },
        py::arg("camera"), py::arg("cP"), py::arg("min_depth") = 1e-6,
        "Projects the point cP (m, camera frame). Z <= min_depth: BehindCamera; an invalid camera: InvalidCamera;\n"
        "a NaN or Inf coordinate: NotFinite (uv, xy and Z NaN). uv and xy are NaN unless projected.");
  m.def("project_points",
        [](const CameraIntrinsics& k, Arr cP) {
          const Eigen::MatrixXd P = readMatrix(cP, "cP", 3, -1);
          Eigen::MatrixXd uv(2, P.cols()), xy(2, P.cols());
          Eigen::VectorXd Z(P.cols());
          std::vector<Visibility> vis;
          for (Eigen::Index i = 0; i < P.cols(); ++i) {
            const Projection p = project(k, P.col(i));
            uv.col(i) = p.uv;
            xy.col(i) = p.xy;
            Z(i) = p.Z;
            vis.push_back(p.visibility);
          }
          return py::make_tuple(uv, xy, Z, vis);
        },
        py::arg("camera"), py::arg("cP"),
        "Projects n points cP (3 x n, m, camera frame): (uv 2 x n px, xy 2 x n normalised, Z (n,) m,\n"
        "list of Visibility). A point not projected (BehindCamera, InvalidCamera, NotFinite: a NaN or Inf\n"
        "coordinate) has NaN uv and xy (and NaN Z when NotFinite): NaN in, NaN out, never a number.");

  // ---- point features ----
  m.def("point_interaction_matrix", &pointInteractionMatrix, py::arg("x"), py::arg("y"), py::arg("Z"),
        "2x6 interaction matrix of the normalised point (x, y) at depth Z (m): s_dot = L cV,\n"
        "L = [-1/Z 0 x/Z xy -(1+x^2) y; 0 -1/Z y/Z 1+y^2 -xy -x], cV = (v, w) in the camera frame.");
  m.def("stacked_point_interaction",
        [](Arr xy, Arr Z) {
          const Eigen::Matrix2Xd p = readMatrix(xy, "xy", 2, -1);
          const Eigen::VectorXd z = readVector(Z, "Z", p.cols());
          Eigen::Matrix<double, Eigen::Dynamic, 6> L(2 * p.cols(), 6);
          for (Eigen::Index i = 0; i < p.cols(); ++i) pointInteraction(p(0, i), p(1, i), z(i), L.middleRows<2>(2 * i));
          return Eigen::MatrixXd(L);
        },
        py::arg("xy"), py::arg("Z"), "Stacked interaction matrix (2n x 6) of n points xy (2 x n) at depths Z (n,) m.");

  // ---- cylinder edges ----
  m.def("cylinder_edges",
        [](Arr B, Arr u, double R) -> py::object {
          Vector3d n1, n2;
          if (!cylinderEdges(v3(B, "B"), v3(u, "u"), R, n1, n2)) return py::none();
          return py::make_tuple(n1, n2);
        },
        py::arg("B"), py::arg("u"), py::arg("R"),
        "The two edge normals (n1, n2) (camera frame, unit) of the cylinder of axis through B (m) with unit\n"
        "direction u and radius R (m); None when the optical centre is within R of the axis.\n"
        "Convention: B.n = -R, n1 x n2 along +u (features/cylinder_edge.hpp).");
  m.def("pixel_line", [](Arr K, Arr n) { return Vector3d(pixelLine(readFixed<3, 3>(K, "K"), v3(n, "n"))); },
        py::arg("K"), py::arg("n"), "Pixel-frame line p_n = K^-T n / |K^-T n| of the camera-frame normal n.");
  m.def("camera_normal",
        [](Arr K, Arr p) { return Vector3d(cameraNormal(readFixed<3, 3>(K, "K"), v3(p, "p_n"))); },
        py::arg("K"), py::arg("p_n"), "Camera-frame normal n = K^T p_n / |K^T p_n| of the pixel line p_n.");
  m.def("pixel_line_jacobian",
        [](Arr K, Arr p) { return Matrix3d(pixelLineJacobian(readFixed<3, 3>(K, "K"), v3(p, "p_n"))); },
        py::arg("K"), py::arg("p_n"), "p_J_c (eq 31): d(p_n)/dt = p_J_c d(c_n)/dt.");
  m.def("edge_velocity_matrices",
        [](Arr n, Arr u, Arr B) {
          Matrix3d Q, R;
          edgeVelocityMatrices(v3(n, "n"), v3(u, "u"), v3(B, "B"), Q, R);
          return py::make_tuple(Q, R);
        },
        py::arg("n"), py::arg("u"), py::arg("B"), "(Q, R) of eq 33: n_dot = Q B_dot + R u_dot (camera frame).");

  // ---- six features ----
  m.def("wrap_to_pi", &wrapToPi, py::arg("angle"), "The angle wrapped to (-pi, pi].");
  m.def("six_features", [](Arr s) { return Vector6d(sixFeatures(readFixed<2, 4>(s, "s"))); }, py::arg("s"),
        "s_n = (x_c, y_c, p_z, theta_x, theta_y, theta_z) of four ordered normalised points s (2x4),\n"
        "Keshmiri & Xie eqs 5-8 (features/six_features.hpp).");
  m.def("six_feature_error",
        [](Arr sn, Arr sn_star) { return Vector6d(sixFeatureError(v6(sn, "sn"), v6(sn_star, "sn_star"))); },
        py::arg("sn"), py::arg("sn_star"), "e = s_n - s_n*, the three angle differences wrapped to (-pi, pi].");
  m.def("six_feature_jacobian",
        [](Arr s) {
          Matrix68d J;
          sixFeatureJacobian(readFixed<2, 4>(s, "s"), J);
          return J;
        },
        py::arg("s"), "Analytic d s_n / d s (6x8), s = (x1, y1, ..., x4, y4).");
  m.def("six_feature_interaction",
        [](Arr s, Arr Z) {
          Matrix6d A;
          sixFeatureInteraction(readFixed<2, 4>(s, "s"), readFixed<4, 1>(Z, "Z"), A);
          return A;
        },
        py::arg("s"), py::arg("Z"), "Interaction matrix A (6x6) of the six features: s_n_dot = A cV; Z: depths (4,), m.");
  m.def("min_edge_length", [](Arr s) { return minEdgeLength(readFixed<2, 4>(s, "s")); }, py::arg("s"),
        "Shortest of the edges 1-2, 2-3, 3-4, 4-1 (normalised units).");
  m.def("normalized_points", [](Arr cP) { return Points4(projectPoints(readFixed<3, 4>(cP, "cP"))); }, py::arg("cP"),
        "Normalised image (2x4) x = X/Z, y = Y/Z of four points cP (3x4, m, camera frame; Z > 0).");
  m.def("back_project",
        [](Arr s, Arr Z) { return Points3x4(backProject(readFixed<2, 4>(s, "s"), readFixed<4, 1>(Z, "Z"))); },
        py::arg("s"), py::arg("Z"), "cP_i = Z_i (x_i, y_i, 1): 3x4 points in the camera frame (m).");
}

}  // namespace vservo::python
