// The 3D view (three.js): builds the scene of one run from its summary geometry and its
// trajectory, and poses it at a given row. Frames and units are those of the run (I4R: base
// frame b, z up; point IBVS: object frame o; arm: base frame b), metres.
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import * as K from './kinematics.js';

const v3 = (a) => new THREE.Vector3(a[0], a[1], a[2]);
const UP = new THREE.Vector3(0, 1, 0);

/** A cylinder mesh that can be stretched between two points. */
function stick(radius, color, opacity = 1) {
  const mat = new THREE.MeshLambertMaterial({ color, transparent: opacity < 1, opacity });
  const mesh = new THREE.Mesh(new THREE.CylinderGeometry(radius, radius, 1, 12), mat);
  mesh.userData.place = (a, b) => {
    const A = v3(a), B = v3(b);
    const d = B.clone().sub(A);
    const len = d.length();
    mesh.visible = len > 1e-9 && Number.isFinite(len);
    if (!mesh.visible) return;
    mesh.position.copy(A).addScaledVector(d, 0.5);
    mesh.quaternion.setFromUnitVectors(UP, d.normalize());
    mesh.scale.set(1, len, 1);
  };
  return mesh;
}

function ball(radius, color) {
  return new THREE.Mesh(new THREE.SphereGeometry(radius, 16, 12), new THREE.MeshLambertMaterial({ color }));
}

function polyline(points, color, opacity = 1, dashed = false) {
  const geom = new THREE.BufferGeometry().setFromPoints(points.map(v3));
  const mat = dashed
    ? new THREE.LineDashedMaterial({ color, dashSize: 0.02, gapSize: 0.015, transparent: opacity < 1, opacity })
    : new THREE.LineBasicMaterial({ color, transparent: opacity < 1, opacity });
  const line = new THREE.Line(geom, mat);
  if (dashed) line.computeLineDistances();
  return line;
}

/** Camera frustum (pyramid of depth `depth` m) from the intrinsics, as a line set in the camera
 *  frame; place it with setPose(R rows, t). */
function frustum(cam, depth, color, opacity = 1) {
  const w = cam ? cam.width_px : 640, h = cam ? cam.height_px : 480;
  const corner = (u, v) => cam
    ? [((u - cam.u0_px) / cam.fx_px) * depth, ((v - cam.v0_px) / cam.fy_px) * depth, depth]
    : [((u - w / 2) / w) * depth, ((v - h / 2) / w) * depth, depth];
  const c = [corner(0, 0), corner(w, 0), corner(w, h), corner(0, h)];
  const o = [0, 0, 0];
  const segs = [o, c[0], o, c[1], o, c[2], o, c[3], c[0], c[1], c[1], c[2], c[2], c[3], c[3], c[0],
    // the image's "up" (v decreasing) marked by a small triangle on the top edge
    c[0], K.add(K.scale(K.add(c[0], c[1]), 0.5), [0, -0.25 * depth, 0]),
    K.add(K.scale(K.add(c[0], c[1]), 0.5), [0, -0.25 * depth, 0]), c[1]];
  const geom = new THREE.BufferGeometry().setFromPoints(segs.map(v3));
  const lines = new THREE.LineSegments(geom, new THREE.LineBasicMaterial({ color, transparent: opacity < 1, opacity }));
  lines.matrixAutoUpdate = false;
  lines.userData.setPose = (R, t) => {
    const m = new THREE.Matrix4();
    m.set(R[0][0], R[0][1], R[0][2], t[0], R[1][0], R[1][1], R[1][2], t[1], R[2][0], R[2][1], R[2][2], t[2], 0, 0, 0, 1);
    lines.matrix.copy(m);
    lines.matrixWorldNeedsUpdate = true;
  };
  return lines;
}

/** A solid box for the camera body, behind its optical centre (camera frame: z forward). */
function cameraBody(size, color) {
  const mesh = new THREE.Mesh(new THREE.BoxGeometry(size * 0.5, size * 0.4, size * 0.45), new THREE.MeshLambertMaterial({ color }));
  const group = new THREE.Group();
  mesh.position.set(0, 0, -size * 0.25);
  group.add(mesh);
  group.matrixAutoUpdate = false;
  group.userData.setPose = (R, t) => {
    group.matrix.set(R[0][0], R[0][1], R[0][2], t[0], R[1][0], R[1][1], R[1][2], t[1], R[2][0], R[2][1], R[2][2], t[2], 0, 0, 0, 1);
    group.matrixWorldNeedsUpdate = true;
  };
  return group;
}

function workspaceWire(ws) {
  const c = ws.centre_m, r = ws.radius_max_m;
  const el0 = ws.elevation_min_rad ?? 0, el1 = ws.elevation_max_rad ?? Math.PI / 2;
  const az0 = ws.azimuth_min_rad ?? -Math.PI, az1 = ws.azimuth_max_rad ?? Math.PI;
  const group = new THREE.Group();
  const p = (az, el) => [c[0] + r * Math.cos(el) * Math.cos(az), c[1] + r * Math.cos(el) * Math.sin(az), c[2] + r * Math.sin(el)];
  for (let i = 0; i <= 6; i++) {
    const el = el0 + ((el1 - el0) * i) / 6;
    const pts = [];
    for (let k = 0; k <= 48; k++) pts.push(p(az0 + ((az1 - az0) * k) / 48, el));
    group.add(polyline(pts, 0x888888, 0.35));
  }
  for (let k = 0; k <= 12; k++) {
    const az = az0 + ((az1 - az0) * k) / 12;
    const pts = [];
    for (let i = 0; i <= 16; i++) pts.push(p(az, el0 + ((el1 - el0) * i) / 16));
    group.add(polyline(pts, 0x888888, 0.35));
  }
  return group;
}

/** Columns of the camera pose per row (cam_x_m..cam_rz_rad), or null. */
function cameraPoses(data) {
  const c = data.col;
  const names = ['cam_x_m', 'cam_y_m', 'cam_z_m', 'cam_rx_rad', 'cam_ry_rad', 'cam_rz_rad'];
  if (!names.every((n) => c[n])) return null;
  return {
    t: (i) => [c.cam_x_m[i], c.cam_y_m[i], c.cam_z_m[i]],
    R: (i) => K.rotvecToMatrix([c.cam_rx_rad[i], c.cam_ry_rad[i], c.cam_rz_rad[i]]),
  };
}

const finite3 = (p) => p && p.every(Number.isFinite);

// ---------------------------------------------------------------------------- per kind

function buildI4r(run, data, scene) {
  const g = run.summary.geometry;
  const col = data.col;
  const q = (i) => [col.q1_rad[i], col.q2_rad[i], col.q3_rad[i], col.q4_rad[i]];
  const E = (i) => [col.E_x_m[i], col.E_y_m[i], col.E_z_m[i]];
  const pts = [];
  // Base: the motor square, motors.
  const P = g.legs.map((l) => l.P_m);
  scene.add(polyline([P[0], P[1], P[3], P[2], P[0]], 0x444444));
  P.forEach((p) => {
    const m = new THREE.Mesh(new THREE.BoxGeometry(0.08, 0.08, 0.06), new THREE.MeshLambertMaterial({ color: 0x555566 }));
    m.position.copy(v3(p));
    scene.add(m);
    pts.push(p);
  });
  const arms = g.legs.map(() => stick(0.018, 0x3b6ea5));
  const rods = Array.from({ length: 8 }, () => stick(Math.max(g.R_m, 0.006), 0xe07b22));
  const bars = [stick(0.02, 0x2a9d5c), stick(0.02, 0x2a9d5c), stick(0.008, 0x2a9d5c)];
  const eBall = ball(0.025, 0xc0392b);
  const heading = stick(0.007, 0xc0392b);
  [...arms, ...rods, ...bars, eBall, heading].forEach((m) => scene.add(m));
  // Ghost of the goal configuration.
  const goal = K.i4rConfiguration(g, g.goal.q_rad, g.goal.E_m, g.goal.theta_rad);
  goal.rods.forEach((r) => scene.add(polyline([r.A, r.B], 0x999999, 0.7, true)));
  scene.add(polyline([goal.legs[0].B, goal.legs[1].B], 0x999999, 0.7, true));
  scene.add(polyline([goal.legs[2].B, goal.legs[3].B], 0x999999, 0.7, true));
  goal.legs.forEach((l) => scene.add(polyline([l.P, l.A], 0x999999, 0.7, true)));
  // The path of E.
  const path = [];
  for (let i = 0; i < data.n; i++) if (finite3(E(i))) path.push(E(i));
  if (path.length > 1) scene.add(polyline(path, 0xc0392b, 0.8));
  // The fixed camera.
  const bMc = K.inversePose(g.cMb);
  const cam = frustum(g.camera, 0.15, 0x222222);
  cam.userData.setPose(bMc.R, bMc.t_m);
  scene.add(cam);
  pts.push(bMc.t_m, ...goal.rods.flatMap((r) => [r.A, r.B]));
  // rows after a fault hold NaN: show the last finite configuration
  const good = K.lastGoodRows(data.n, (i) => finite3(E(i)) && q(i).every(Number.isFinite) && Number.isFinite(col.theta_rad[i]));
  return {
    points: pts,
    up: [0, 0, 1],
    view: [1.0, -2.2, 0.6],
    pose(i) {
      const last = good[i];
      const c = K.i4rConfiguration(g, q(last), E(last), col.theta_rad[last]);
      c.legs.forEach((l, k) => arms[k].userData.place(l.P, l.A));
      c.rods.forEach((r, k) => rods[k].userData.place(r.A, r.B));
      bars[0].userData.place(c.legs[0].B, c.legs[1].B);
      bars[1].userData.place(c.legs[2].B, c.legs[3].B);
      const mid01 = K.scale(K.add(c.legs[0].B, c.legs[1].B), 0.5), mid23 = K.scale(K.add(c.legs[2].B, c.legs[3].B), 0.5);
      bars[2].userData.place(mid01, mid23);
      eBall.position.copy(v3(c.E));
      heading.userData.place(c.E, K.add(c.E, [0.12 * Math.cos(c.theta), 0.12 * Math.sin(c.theta), 0]));
    },
  };
}

function buildPointIbvs(run, data, scene) {
  const g = run.summary.geometry || {};
  const poses = cameraPoses(data);
  const pts = [];
  const path = [];
  if (poses) for (let i = 0; i < data.n; i++) if (finite3(poses.t(i))) path.push(poses.t(i));
  // Sizes follow the scene's extent (a camera that retreats 10 m still shows).
  const extent = new THREE.Box3();
  [...path, ...(g.points_m || g.target_points_m || [])].forEach((p) => extent.expandByPoint(v3(p)));
  const size = extent.isEmpty() ? 1 : Math.max(extent.getSize(new THREE.Vector3()).length(), 0.3);
  const target = g.points_m || g.target_points_m;
  if (target) {
    // The outline and the face only for a planar target, in its order (joining a 3D target's
    // points in order would draw edges it does not have); its points always.
    const planar = K.isPlanar(target);
    if (planar) scene.add(polyline([...target, target[0]], 0x222222));
    if (planar && target.length >= 3) {  // the target's face, filled
      const geom = new THREE.BufferGeometry().setFromPoints(target.map(v3));
      const idx = [];
      for (let k = 1; k + 1 < target.length; k++) idx.push(0, k, k + 1);
      geom.setIndex(idx);
      geom.computeVertexNormals();
      scene.add(new THREE.Mesh(geom, new THREE.MeshBasicMaterial({ color: 0xb8c4d0, side: THREE.DoubleSide, transparent: true, opacity: 0.6 })));
    }
    target.forEach((p, k) => {
      const b = ball(0.02 * size, [0x1f77b4, 0xff7f0e, 0x2ca02c, 0xd62728][k % 4]);
      b.position.copy(v3(p));
      scene.add(b);
      pts.push(p);
    });
  }
  const depth = 0.1 * size;
  const start = g.oMc_start || g.bMc_start;
  const desired = g.oMc_desired || g.bMc_desired;
  if (desired) {
    const f = frustum(g.camera, depth, 0x888888, 0.8);
    f.userData.setPose(desired.R, desired.t_m);
    scene.add(f);
    pts.push(desired.t_m);
  }
  if (start) {
    const f = frustum(g.camera, depth, 0x2ca02c, 0.6);
    f.userData.setPose(start.R, start.t_m);
    scene.add(f);
  }
  if (g.workspace) {
    scene.add(workspaceWire(g.workspace));
    const c = g.workspace.centre_m, r = g.workspace.radius_max_m;
    pts.push(K.add(c, [r, r, r]), K.sub(c, [r, r, 0]));
  }
  // Arm links from the DH table (arm kinds, when the summary has one).
  let links = null;
  const qn = K.numbered(data.col, 'q', '_rad');
  if (g.dh && qn.length === g.dh.length) {
    links = g.dh.map(() => stick(0.03, 0x3b6ea5));
    links.joints = g.dh.map(() => ball(0.045, 0x555566));
    [...links, ...links.joints].forEach((m) => scene.add(m));
  }
  const cam = frustum(g.camera, depth, 0xd62728);
  scene.add(cam);
  const body = cameraBody(depth, 0xd62728);
  scene.add(body);
  if (path.length > 1) {
    scene.add(polyline(path, 0x1f77b4));
    const curve = new THREE.CatmullRomCurve3(path.filter((p, k) => k % Math.ceil(path.length / 300) === 0 || k === path.length - 1).map(v3));
    scene.add(new THREE.Mesh(new THREE.TubeGeometry(curve, 300, 0.004 * size, 6, false),
      new THREE.MeshLambertMaterial({ color: 0x1f77b4, transparent: true, opacity: 0.8 })));
  }
  pts.push(...path);
  const good = K.lastGoodRows(data.n, (i) => !!poses && finite3(poses.t(i)));
  return {
    points: pts,
    up: g.frame && g.frame.startsWith('object') ? [0, -1, 0] : [0, 0, 1],
    view: g.frame && g.frame.startsWith('object') ? [1.6, -1.2, -1.5] : [1.6, -2.0, 1.2],
    pose(i) {
      const last = good[i];
      if (poses) {
        const R = poses.R(last), t = poses.t(last);
        cam.userData.setPose(R, t);
        body.userData.setPose(R, t);
      }
      if (links) {
        const q = qn.map((n) => data.col[n][last]);
        const F = K.dhFrames(g.dh, q, g.bM0);
        links.forEach((l, k) => l.userData.place(F[k].t_m, F[k + 1].t_m));
        links.joints.forEach((b, k) => b.position.copy(v3(F[k].t_m)));
      }
    },
  };
}

function buildHexapod(run, data, scene) {
  // The hexapod (kind hexapod): base joints, six legs, the platform, the fixed camera, the
  // platform origin's path; the goal as a grey ghost. Base frame b, z up, metres.
  const g = run.summary.geometry;
  const col = data.col;
  const base = g.base_points_m, plat = g.platform_points_m;
  const place = (R, t, p) => K.add(t, [R[0][0] * p[0] + R[0][1] * p[1] + R[0][2] * p[2],
    R[1][0] * p[0] + R[1][1] * p[1] + R[1][2] * p[2], R[2][0] * p[0] + R[2][1] * p[1] + R[2][2] * p[2]]);
  const ring = (P) => [...P, P[0]];
  scene.add(polyline(ring(base), 0x444444));
  base.forEach((p) => {
    const m = ball(Math.max(0.02, 1.2 * g.leg_radius_m), 0x555566);
    m.position.copy(v3(p));
    scene.add(m);
  });
  const goal = plat.map((p) => place(g.bMp_goal.R, g.bMp_goal.t_m, p));
  scene.add(polyline(ring(goal), 0x999999, 0.8, true));
  goal.forEach((p, i) => scene.add(polyline([base[i], p], 0x999999, 0.7, true)));
  const legs = base.map(() => stick(Math.max(g.leg_radius_m, 0.006), 0xe07b22));
  legs.forEach((l) => scene.add(l));
  const plate = new THREE.Group();
  scene.add(plate);
  const poseAt = (i) => ({
    R: K.rotvecToMatrix([col.rx_deg[i], col.ry_deg[i], col.rz_deg[i]].map((v) => (v * Math.PI) / 180)),
    t: [col.x_m[i], col.y_m[i], col.z_m[i]],
  });
  const path = [];
  for (let i = 0; i < data.n; i++) if (finite3([col.x_m[i], col.y_m[i], col.z_m[i]])) path.push([col.x_m[i], col.y_m[i], col.z_m[i]]);
  if (path.length > 1) scene.add(polyline(path, 0xc0392b, 0.8));
  const bMc = K.inversePose(g.cMb);
  const cam = frustum(g.camera, 0.15, 0x222222);
  cam.userData.setPose(bMc.R, bMc.t_m);
  scene.add(cam);
  const good = K.lastGoodRows(data.n, (i) => finite3([col.x_m[i], col.y_m[i], col.z_m[i]]) && finite3([col.rx_deg[i], col.ry_deg[i], col.rz_deg[i]]));
  let plateLine = null;
  return {
    points: [...base, ...goal, bMc.t_m],
    up: [0, 0, 1],
    view: [1.4, -2.0, 0.9],
    pose(i) {
      const { R, t } = poseAt(good[i]);
      const P = plat.map((p) => place(R, t, p));
      legs.forEach((l, k) => l.userData.place(base[k], P[k]));
      if (plateLine) plate.remove(plateLine);
      plateLine = polyline(ring(P), 0x2a9d5c);
      plate.add(plateLine);
    },
  };
}

function buildGeneric(run, data, scene) {
  // Unknown kind: the camera path if the trajectory has one, else the axes only.
  if (cameraPoses(data)) return buildPointIbvs(run, data, scene);
  return { points: [[-0.5, -0.5, -0.5], [0.5, 0.5, 0.5]], up: [0, 0, 1], view: [1.5, -2, 1], pose() {} };
}

const BUILDERS = { i4r: buildI4r, hexapod: buildHexapod, ibvs: buildPointIbvs, arm_ibvs: buildPointIbvs, planning: buildPointIbvs };

/** The 3D view of one run in `container`. Returns { setRow(i), dispose(), canvas }. */
export function createScene3d(container, run, data) {
  const width = container.clientWidth || 600, height = container.clientHeight || 420;
  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(1);
  renderer.setSize(width, height);
  renderer.domElement.className = 'scene3d-canvas';
  container.appendChild(renderer.domElement);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xfbfbfd);
  scene.add(new THREE.AmbientLight(0xffffff, 1.2));
  const sun = new THREE.DirectionalLight(0xffffff, 1.8);
  sun.position.set(2, -3, 4);
  scene.add(sun);

  const geo = run.summary.geometry;
  const hasGeometry = run.summary.kind === 'i4r' ? !!(geo && geo.legs)
    : run.summary.kind === 'hexapod' ? !!(geo && geo.base_points_m && geo.platform_points_m && data.col.rx_deg) : true;
  const build = hasGeometry ? BUILDERS[run.summary.kind] || buildGeneric : buildGeneric;
  const model = build(run, data, scene);

  // Frame the scene: centre and size of its points.
  const box = new THREE.Box3();
  model.points.filter(finite3).forEach((p) => box.expandByPoint(v3(p)));
  if (box.isEmpty()) box.set(new THREE.Vector3(-0.5, -0.5, -0.5), new THREE.Vector3(0.5, 0.5, 0.5));
  const centre = box.getCenter(new THREE.Vector3());
  const size = Math.max(box.getSize(new THREE.Vector3()).length(), 0.2);
  const axes = new THREE.AxesHelper(size * 0.15);
  scene.add(axes);
  const camera = new THREE.PerspectiveCamera(40, width / height, size / 100, size * 20);
  camera.up.copy(v3(model.up));
  camera.position.copy(centre).addScaledVector(v3(model.view).normalize(), size * 1.25);
  camera.lookAt(centre);
  const controls = new OrbitControls(camera, renderer.domElement);
  controls.target.copy(centre);
  controls.update();

  const render = () => renderer.render(scene, camera);
  controls.addEventListener('change', render);
  return {
    canvas: renderer.domElement,
    setRow(i) {
      model.pose(i);
      render();
    },
    dispose() {
      controls.dispose();
      renderer.dispose();
      renderer.forceContextLoss();
      renderer.domElement.remove();
    },
  };
}
