// The report's JavaScript geometry (src/kinematics.js) against the simulators' own numbers:
// it runs vservo (VSERVO_CLI) on shipped scenarios into a temporary folder and compares
//   - the I4R rods of i4rConfiguration with summary geometry.start_rods (C++ rod()),
//   - the visible image segments of imageSegment with start_rods a_px/b_px (C++ imageRod()),
//   - the projected target points of the point IBVS at the start with trajectory row 0,
//   - rotvecToMatrix of the logged camera rotation with geometry.oMc_start,
//   - dhFrames with a closed-form planar two-link arm,
//   - parseCsv on NaN rows and text columns, lastGoodRows on a faulted run.
//   VSERVO_CLI=build/app/vservo node --test report/test/kinematics.test.mjs
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import * as K from '../src/kinematics.js';

const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..', '..');
const cli = process.env.VSERVO_CLI || path.join(root, 'build', 'app', 'vservo');
const work = fs.mkdtempSync(path.join(os.tmpdir(), 'vservo-kin-'));
process.on('exit', () => fs.rmSync(work, { recursive: true, force: true }));

const cache = new Map();
function run(name) {
  if (cache.has(name)) return cache.get(name);
  const out = path.join(work, name);
  try {
    execFileSync(cli, ['run', path.join(root, 'scenarios', `${name}.yaml`), '--out', out, '--quiet'], { stdio: 'pipe' });
  } catch (e) {
    if (e.status !== 1) throw e;  // 1: finished without converging (still a result)
  }
  const r = {
    summary: JSON.parse(fs.readFileSync(path.join(out, 'summary.json'), 'utf8')),
    csv: fs.readFileSync(path.join(out, 'trajectory.csv'), 'utf8'),
  };
  cache.set(name, r);
  return r;
}

const close = (a, b, tol, what) => {
  a.forEach((v, k) => assert.ok(Math.abs(v - b[k]) <= tol, `${what}[${k}]: ${v} vs ${b[k]} (tol ${tol})`));
};

test('I4R rods at the start equal the simulator rod() to 1e-12 m', () => {
  const { summary } = run('i4r_paper');
  const g = summary.geometry;
  const conf = K.i4rConfiguration(g, g.start.q_rad, g.start.E_m, g.start.theta_rad);
  assert.equal(g.start_rods.length, 8);
  g.start_rods.forEach((ref, k) => {
    const r = conf.rods[k];
    assert.equal(r.leg, ref.leg);
    assert.equal(r.rod, ref.rod);
    close(r.A, ref.A_m, 1e-12, `rod ${k} A`);
    close(r.B, ref.B_m, 1e-12, `rod ${k} B`);
    // the forearm length closes: |B - A| = L
    assert.ok(Math.abs(K.norm(K.sub(r.B, r.A)) - g.L_m) < 1e-9);
  });
});

test('I4R rod images at the start equal the simulator imageRod() to 1e-6 px', () => {
  const { summary } = run('i4r_paper_one_rod');
  const g = summary.geometry;
  const conf = K.i4rConfiguration(g, g.start.q_rad, g.start.E_m, g.start.theta_rad);
  g.start_rods.forEach((ref, k) => {
    const r = conf.rods[k];
    const seg = K.imageSegment(g.camera, K.applyPose(g.cMb, r.A), K.applyPose(g.cMb, r.B));
    assert.ok(seg, `rod ${k} visible`);
    close(seg[0], ref.a_px, 1e-6, `rod ${k} a_px`);
    close(seg[1], ref.b_px, 1e-6, `rod ${k} b_px`);
  });
});

test('I4R trajectory: the logged q and pose close every forearm (|B - A| = L) at every row', () => {
  const { summary, csv } = run('i4r_paper');
  const g = summary.geometry;
  const d = K.parseCsv(csv);
  const c = d.col;
  for (let i = 0; i < d.n; i += 97) {
    const conf = K.i4rConfiguration(g, [c.q1_rad[i], c.q2_rad[i], c.q3_rad[i], c.q4_rad[i]],
      [c.E_x_m[i], c.E_y_m[i], c.E_z_m[i]], c.theta_rad[i]);
    conf.rods.forEach((r) => assert.ok(Math.abs(K.norm(K.sub(r.B, r.A)) - g.L_m) < 1e-6, `row ${i}`));
  }
});

test('point IBVS: projecting the target from the logged camera pose gives the logged pixels', () => {
  const { summary, csv } = run('ibvs_4pts');
  const g = summary.geometry;
  const d = K.parseCsv(csv);
  const c = d.col;
  // row 0 pose against the summary's start pose
  const R0 = K.rotvecToMatrix([c.cam_rx_rad[0], c.cam_ry_rad[0], c.cam_rz_rad[0]]);
  close(R0.flat(), g.oMc_start.R.flat(), 1e-9, 'oMc_start.R');
  close([c.cam_x_m[0], c.cam_y_m[0], c.cam_z_m[0]], g.oMc_start.t_m, 1e-9, 'oMc_start.t');
  for (const i of [0, Math.floor(d.n / 3), d.n - 1]) {
    const oMc = { R: K.rotvecToMatrix([c.cam_rx_rad[i], c.cam_ry_rad[i], c.cam_rz_rad[i]]), t_m: [c.cam_x_m[i], c.cam_y_m[i], c.cam_z_m[i]] };
    const cMo = K.inversePose(oMc);
    g.points_m.forEach((P, k) => {
      const uv = K.projectPixel(g.camera, K.applyPose(cMo, P));
      close(uv, [c[`u${k + 1}_px`][i], c[`v${k + 1}_px`][i]], 1e-6, `row ${i} point ${k + 1}`);
    });
  }
  // at the end the points are at the desired pixels
  g.desired_px.forEach((p, k) => close([c[`u${k + 1}_px`][d.n - 1], c[`v${k + 1}_px`][d.n - 1]], p, 1e-3, `desired ${k + 1}`));
});

test('dhFrames: a planar two-link arm (a1 = 0.5, a2 = 0.3) reaches (a1 c1 + a2 c12, a1 s1 + a2 s12)', () => {
  const dh = [{ a_m: 0.5, d_m: 0, alpha_rad: 0, theta_offset_rad: 0 }, { a_m: 0.3, d_m: 0, alpha_rad: 0 }];
  const q = [0.4, -1.1];
  const F = K.dhFrames(dh, q);
  close(F[2].t_m, [0.5 * Math.cos(0.4) + 0.3 * Math.cos(-0.7), 0.5 * Math.sin(0.4) + 0.3 * Math.sin(-0.7), 0], 1e-12, 'tip');
  // alpha = pi/2 and d: the second joint turns about the first link's y axis
  const F2 = K.dhFrames([{ a_m: 0, d_m: 0.2, alpha_rad: Math.PI / 2 }, { a_m: 0.1, d_m: 0, alpha_rad: 0 }], [0, 0.5]);
  close(F2[2].t_m, [0.1 * Math.cos(0.5), 0, 0.2 + 0.1 * Math.sin(0.5)], 1e-12, 'spatial tip');
});

test('parseCsv keeps NaN rows numeric and text columns as text; lastGoodRows skips the NaN rows', () => {
  const { csv, summary } = run('i4r_paper_pixel_one_rod');
  assert.equal(summary.status, 'joint_limit');
  const d = K.parseCsv(csv);
  assert.ok(d.col.q1_rad instanceof Float64Array);
  assert.ok(Array.isArray(d.text.step_status));
  assert.equal(d.text.step_status[d.n - 1], 'joint_limit');
  // The final row: the state where the robot stopped (finite), a zero command, nothing measured.
  assert.ok(Number.isFinite(d.col.q1_rad[d.n - 1]));
  assert.equal(d.col.qd1_rad_s[d.n - 1], 0);
  assert.ok(Number.isNaN(d.col.feature_error[d.n - 1]));
  const good = K.lastGoodRows(d.n, (i) => Number.isFinite(d.col.feature_error[i]));
  assert.equal(good[d.n - 1], d.n - 2);
  assert.equal(good[0], 0);
});

test('clipToImage: inside kept, crossing clipped to the border, outside dropped', () => {
  assert.deepEqual(K.clipToImage([10, 10], [20, 20], 100, 50), [[10, 10], [20, 20]]);
  close(K.clipToImage([-10, 25], [110, 25], 100, 50).flat(), [0, 25, 100, 25], 1e-12, 'crossing');
  assert.equal(K.clipToImage([-10, -10], [-5, 60], 100, 50), null);
});

test('isPlanar: a square (level or tilted) is planar, a pyramid or a tetrahedron is not (no outline)', () => {
  const square = [[0.5, -0.05, 0], [0.6, -0.05, 0], [0.6, 0.05, 0], [0.5, 0.05, 0]];
  const tilted = [[0.5, -0.05, 0], [0.6, -0.05, 0.03], [0.6, 0.05, 0.03], [0.5, 0.05, 0]];
  const pyramid = [...square, [0.55, 0, 0.08]];
  const tetrahedron = [[0.5, -0.05, 0], [0.6, 0.05, 0], [0.6, -0.05, 0.06], [0.5, 0.05, 0.06]];
  assert.equal(K.isPlanar(square), true);
  assert.equal(K.isPlanar(tilted), true);
  assert.equal(K.isPlanar([[0, 0, 0], [1, 0, 0], [0, 1, 0]]), true);
  assert.equal(K.isPlanar(pyramid), false);
  assert.equal(K.isPlanar(tetrahedron), false);
  assert.equal(K.isPlanar([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1e-3]]), false);
  assert.equal(K.isPlanar([[0, 0, 0], [1, 0, 0]]), false);
  assert.equal(K.isPlanar([[0, 0, 0], [1, 0, 0], [0, NaN, 0]]), false);
});
