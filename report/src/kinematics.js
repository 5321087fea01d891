// Geometry of the report: small 3-vector / 3x3 helpers, the I4R model (src/robots/i4r.cpp),
// standard-DH forward kinematics (src/robots/serial_arm.cpp), the pinhole projection and the
// segment clipping of the simulators. Plain arrays, SI units (m, rad), no dependencies, so the
// Node tests (report/test/kinematics.test.mjs) check them against the C++ numbers in summary.json.

export const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
export const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
export const scale = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
export const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
export const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
export const norm = (a) => Math.sqrt(dot(a, a));

/** R (rows) times v. */
export const matVec = (R, v) => [dot(R[0], v), dot(R[1], v), dot(R[2], v)];
export const transpose = (R) => [0, 1, 2].map((i) => [R[0][i], R[1][i], R[2][i]]);
export const matMul = (A, B) => {
  const Bt = transpose(B);
  return A.map((row) => Bt.map((col) => dot(row, col)));
};

/** A pose {R, t_m}: x_a = R x_b + t. */
export const applyPose = (M, x) => add(matVec(M.R, x), M.t_m);
export const inversePose = (M) => {
  const Rt = transpose(M.R);
  return { R: Rt, t_m: scale(matVec(Rt, M.t_m), -1) };
};
export const composePose = (A, B) => ({ R: matMul(A.R, B.R), t_m: applyPose(A, B.t_m) });

/** Rotation matrix of the rotation vector r = theta u (Rodrigues). */
export function rotvecToMatrix(r) {
  const th = norm(r);
  if (!(th > 1e-12)) return [[1, 0, 0], [0, 1, 0], [0, 0, 1]];
  const [x, y, z] = scale(r, 1 / th);
  const c = Math.cos(th), s = Math.sin(th), C = 1 - c;
  return [
    [c + x * x * C, x * y * C - z * s, x * z * C + y * s],
    [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
    [z * x * C - y * s, z * y * C + x * s, c + z * z * C],
  ];
}

// ------------------------------------------------------------------------------------- I4R

/** x_pi(q) = cos q e1 + sin q (z_p x e1). */
export function i4rArmDirection(leg, q) {
  return add(scale(leg.x0, Math.cos(q)), scale(cross(leg.z_p, leg.x0), Math.sin(q)));
}

/** Everything drawn of the I4R at joint angles q[4] and plate pose (E, theta), base frame:
 *  motors P_i, arm tips A_i, plate attachments B_i and the 8 rods {leg, rod, A, B}. */
export function i4rConfiguration(g, q, E, theta) {
  const legs = g.legs.map((leg, i) => {
    const P = leg.P_m;
    const A = add(P, scale(i4rArmDirection(leg, q[i]), g.l_m));
    const B = sub(add(E, leg.EB_m), [leg.eps * g.K_m_per_rad * theta, 0, 0]);
    return { P, A, B };
  });
  const rods = [];
  g.legs.forEach((leg, i) => {
    for (let j = 0; j < 2; j++) {
      const off = scale(leg.z_p, (j === 0 ? -0.5 : 0.5) * g.H_m);
      rods.push({ leg: i + 1, rod: j + 1, A: add(legs[i].A, off), B: add(legs[i].B, off) });
    }
  });
  return { legs, rods, E, theta };
}

// ------------------------------------------------------------------------- serial arm (DH)

/** Origins and rotations of frames 0..N of a standard-DH arm:
 *  (i-1)M(i) = Rz(q_i + theta_offset) Tz(d) Tx(a) Rx(alpha). bM0 optional (default identity). */
export function dhFrames(dh, q, bM0) {
  let M = bM0 || { R: [[1, 0, 0], [0, 1, 0], [0, 0, 1]], t_m: [0, 0, 0] };
  const frames = [M];
  dh.forEach((j, i) => {
    const th = q[i] + (j.theta_offset_rad || 0);
    const ct = Math.cos(th), st = Math.sin(th), ca = Math.cos(j.alpha_rad), sa = Math.sin(j.alpha_rad);
    const T = {
      R: [[ct, -st * ca, st * sa], [st, ct * ca, -ct * sa], [0, sa, ca]],
      t_m: [j.a_m * ct, j.a_m * st, j.d_m],
    };
    M = composePose(M, T);
    frames.push(M);
  });
  return frames;
}

// ------------------------------------------------------------------------------- projection

/** Pixel of the camera-frame point X (intrinsics of summary geometry.camera). */
export function projectPixel(cam, X) {
  return [cam.u0_px + cam.fx_px * (X[0] / X[2]), cam.v0_px + cam.fy_px * (X[1] / X[2])];
}

/** Liang-Barsky clip of the 2D segment [a, b] to [0, w] x [0, h]; null when nothing is left. */
export function clipToImage(a, b, w, h) {
  let t0 = 0, t1 = 1;
  const d = [b[0] - a[0], b[1] - a[1]];
  const p = [-d[0], d[0], -d[1], d[1]];
  const qq = [a[0], w - a[0], a[1], h - a[1]];
  for (let i = 0; i < 4; i++) {
    if (p[i] === 0) {
      if (qq[i] < 0) return null;
      continue;
    }
    const t = qq[i] / p[i];
    if (p[i] < 0) t0 = Math.max(t0, t);
    else t1 = Math.min(t1, t);
    if (t0 > t1) return null;
  }
  return [[a[0] + t0 * d[0], a[1] + t0 * d[1]], [a[0] + t1 * d[0], a[1] + t1 * d[1]]];
}

/** Visible part in the image of the 3D segment [A, B] (camera frame): cut at the near plane
 *  z = 1 mm, projected, clipped to the image (as imageRod in src/simulation/i4r_sim.cpp).
 *  Null when nothing is visible. */
export function imageSegment(cam, A, B, clip = true) {
  const zn = 1e-3;
  if (A[2] < zn && B[2] < zn) return null;
  if (A[2] < zn) A = add(A, scale(sub(B, A), (zn - A[2]) / (B[2] - A[2])));
  if (B[2] < zn) B = add(B, scale(sub(A, B), (zn - B[2]) / (A[2] - B[2])));
  const a = projectPixel(cam, A), b = projectPixel(cam, B);
  return clip ? clipToImage(a, b, cam.width_px, cam.height_px) : [a, b];
}

// ------------------------------------------------------------------------------------ data

/** trajectory.csv text -> { n, names, col: {name: Float64Array}, text: {name: string[]} }.
 *  Numbers parse with parseFloat ("nan" -> NaN); a column with any other text is a text column. */
export function parseCsv(text) {
  const lines = text.split('\n').filter((l) => l.length > 0);
  const names = lines[0].split(',');
  const rows = lines.slice(1).map((l) => l.split(','));
  const col = {}, txt = {};
  names.forEach((name, j) => {
    const a = new Float64Array(rows.length);
    let numeric = true;
    for (let i = 0; i < rows.length; i++) {
      const s = rows[i][j];
      const v = s === undefined || s === 'nan' || s === '-nan' || s === '' ? NaN : Number(s);
      if (Number.isNaN(v) && s !== undefined && s !== 'nan' && s !== '-nan' && s !== '') {
        numeric = false;
        break;
      }
      a[i] = v;
    }
    if (numeric) col[name] = a;
    else txt[name] = rows.map((r) => r[j]);
  });
  return { n: rows.length, names, col, text: txt };
}

/** Columns prefix1suffix, prefix2suffix, ... that exist, in order. */
export function numbered(col, prefix, suffix) {
  const out = [];
  for (let i = 1; col[`${prefix}${i}${suffix}`]; i++) out.push(`${prefix}${i}${suffix}`);
  return out;
}

/** For each row i, the last row <= i for which ok(row) holds (the first such row before any);
 *  rows after a fault hold NaN, and the views keep showing the last finite state. */
export function lastGoodRows(n, ok) {
  const idx = new Int32Array(n);
  let first = 0;
  while (first < n && !ok(first)) first++;
  let last = first < n ? first : 0;
  for (let i = 0; i < n; i++) {
    if (ok(i)) last = i;
    idx[i] = last;
  }
  return idx;
}

/** True for at least 3 finite points [x, y, z] on one plane: the smallest eigenvalue of their
 *  scatter matrix is at most rel_tol^2 times the largest (as tools/plots/vservo_plots.py's
 *  is_planar: singular values of the centred points). A target's outline is drawn only then. */
export function isPlanar(points, relTol = 1e-6) {
  if (!Array.isArray(points) || points.length < 3 || !points.every((p) => p.length === 3 && p.every(Number.isFinite))) return false;
  const n = points.length;
  const c = [0, 1, 2].map((k) => points.reduce((a, p) => a + p[k], 0) / n);
  const S = [0, 1, 2].map((i) => [0, 1, 2].map((j) => points.reduce((a, p) => a + (p[i] - c[i]) * (p[j] - c[j]), 0)));
  // eigenvalues of the symmetric 3x3 S (closed form, trigonometric)
  const q = (S[0][0] + S[1][1] + S[2][2]) / 3;
  const p1 = S[0][1] ** 2 + S[0][2] ** 2 + S[1][2] ** 2;
  const p2 = (S[0][0] - q) ** 2 + (S[1][1] - q) ** 2 + (S[2][2] - q) ** 2 + 2 * p1;
  const p = Math.sqrt(p2 / 6);
  if (!(p > 0)) return true;  // all points equal (or isotropic zero): degenerate, nothing to outline wrongly
  const B = S.map((row, i) => row.map((v, j) => (v - (i === j ? q : 0)) / p));
  const detB = B[0][0] * (B[1][1] * B[2][2] - B[1][2] * B[2][1]) - B[0][1] * (B[1][0] * B[2][2] - B[1][2] * B[2][0])
    + B[0][2] * (B[1][0] * B[2][1] - B[1][1] * B[2][0]);
  const phi = Math.acos(Math.min(1, Math.max(-1, detB / 2))) / 3;
  const largest = q + 2 * p * Math.cos(phi);
  const smallest = q + 2 * p * Math.cos(phi + (2 * Math.PI) / 3);
  return Math.max(0, smallest) <= relTol * relTol * largest;
}
