// The image-plane view: a 2D canvas showing what the camera sees at the current row, in pixels
// (origin at the top-left corner of the image, u right, v down), with the image border.
//   point features (ibvs, arm kinds): the paths of u_i, v_i (faint), the current points and the
//     desired ones (crosses);
//   I4R: the projected axes of the rods at the current row and at the goal (dashed), computed
//     from the robot model and the camera pose of summary geometry (kinematics.js).
import * as K from './kinematics.js';

const COLOURS = ['#1f77b4', '#ff7f0e', '#2ca02c', '#d62728', '#9467bd', '#8c564b', '#e377c2', '#7f7f7f'];

function pointFeatures(run, data) {
  const us = K.numbered(data.col, 'u', '_px'), vs = K.numbered(data.col, 'v', '_px');
  if (!us.length || us.length !== vs.length) return null;
  const g = run.summary.geometry || {};
  const desired = g.desired_px || run.summary.desired_pixels || null;
  let cam = g.camera;
  if (!cam) {  // no intrinsics: frame the data
    let w = 0, h = 0;
    us.forEach((u, k) => data.col[u].forEach((x, i) => {
      if (Number.isFinite(x)) w = Math.max(w, x);
      const y = data.col[vs[k]][i];
      if (Number.isFinite(y)) h = Math.max(h, y);
    }));
    cam = { width_px: Math.ceil(w * 1.1) || 640, height_px: Math.ceil(h * 1.1) || 480, guessed: true };
  }
  const target = g.points_m || g.target_points_m;
  const planar = !target || K.isPlanar(target);  // without the target in summary.json: outlined as before
  return {
    cam,
    draw(ctx, i, px) {
      us.forEach((u, k) => {
        const cu = data.col[u], cv = data.col[vs[k]];
        ctx.strokeStyle = COLOURS[k % COLOURS.length];
        ctx.globalAlpha = 0.35;
        ctx.lineWidth = 1.5;
        ctx.beginPath();
        let pen = false;
        for (let r = 0; r < data.n; r++) {
          if (!Number.isFinite(cu[r]) || !Number.isFinite(cv[r])) { pen = false; continue; }
          const [x, y] = px([cu[r], cv[r]]);
          if (pen) ctx.lineTo(x, y); else ctx.moveTo(x, y);
          pen = true;
        }
        ctx.stroke();
        ctx.globalAlpha = 1;
        if (desired && desired[k]) {
          const [x, y] = px(desired[k]);
          ctx.strokeStyle = '#000';
          ctx.lineWidth = 2;
          ctx.beginPath();
          ctx.moveTo(x - 6, y - 6); ctx.lineTo(x + 6, y + 6);
          ctx.moveTo(x + 6, y - 6); ctx.lineTo(x - 6, y + 6);
          ctx.stroke();
        }
        if (Number.isFinite(cu[i]) && Number.isFinite(cv[i])) {
          const [x, y] = px([cu[i], cv[i]]);
          ctx.fillStyle = COLOURS[k % COLOURS.length];
          ctx.beginPath();
          ctx.arc(x, y, 6, 0, 2 * Math.PI);
          ctx.fill();
        }
      });
      // The target's outline through the current points (a planar target only).
      if (!planar) return;
      ctx.strokeStyle = '#333';
      ctx.lineWidth = 1;
      ctx.beginPath();
      us.forEach((u, k) => {
        const p = [data.col[u][i], data.col[vs[k]][i]];
        if (!p.every(Number.isFinite)) return;
        const [x, y] = px(p);
        if (k === 0) ctx.moveTo(x, y); else ctx.lineTo(x, y);
      });
      ctx.closePath();
      ctx.stroke();
    },
  };
}

function i4rRods(run, data) {
  const g = run.summary.geometry;
  if (!g || !g.legs || !g.camera || !g.cMb) return null;
  const c = data.col;
  const cam = g.camera;
  const rodsUsed = run.summary.rods_per_leg || 2;
  const segments = (conf) => conf.rods.map((r) => ({
    rod: r,
    seg: K.imageSegment(cam, K.applyPose(g.cMb, r.A), K.applyPose(g.cMb, r.B)),
  }));
  const goal = segments(K.i4rConfiguration(g, g.goal.q_rad, g.goal.E_m, g.goal.theta_rad));
  const good = K.lastGoodRows(data.n, (i) => [c.q1_rad[i], c.q2_rad[i], c.q3_rad[i], c.q4_rad[i], c.E_x_m[i], c.E_y_m[i],
    c.E_z_m[i], c.theta_rad[i]].every(Number.isFinite));
  return {
    cam,
    draw(ctx, i, px) {
      ctx.setLineDash([8, 6]);
      ctx.lineWidth = 2;
      ctx.strokeStyle = '#999';
      goal.forEach(({ seg }) => {
        if (!seg) return;
        ctx.beginPath();
        ctx.moveTo(...px(seg[0]));
        ctx.lineTo(...px(seg[1]));
        ctx.stroke();
      });
      ctx.setLineDash([]);
      const last = good[i];
      const conf = K.i4rConfiguration(g, [c.q1_rad[last], c.q2_rad[last], c.q3_rad[last], c.q4_rad[last]],
        [c.E_x_m[last], c.E_y_m[last], c.E_z_m[last]], c.theta_rad[last]);
      segments(conf).forEach(({ rod, seg }) => {
        if (!seg) return;
        ctx.strokeStyle = COLOURS[(rod.leg - 1) % COLOURS.length];
        ctx.globalAlpha = rod.rod <= rodsUsed ? 1 : 0.35;
        ctx.lineWidth = 5;
        ctx.beginPath();
        ctx.moveTo(...px(seg[0]));
        ctx.lineTo(...px(seg[1]));
        ctx.stroke();
        ctx.globalAlpha = 1;
        ctx.fillStyle = '#000';
        ctx.font = '12px sans-serif';
        const m = px([(seg[0][0] + seg[1][0]) / 2, (seg[0][1] + seg[1][1]) / 2]);
        if (rod.rod === 1) ctx.fillText(`leg ${rod.leg}`, m[0] + 6, m[1]);
      });
    },
  };
}

function hexapodLegs(run, data) {
  // The six legs' axes in the image (the fixed camera), the goal's dashed; the legs observed by
  // the law drawn solid, the others faint.
  const g = run.summary.geometry;
  const c = data.col;
  if (!g || !g.base_points_m || !g.platform_points_m || !g.camera || !g.cMb || !c.rx_deg) return null;
  const cam = g.camera;
  const observed = new Set(run.summary.legs_observed || [1, 2, 3, 4, 5, 6]);
  const platformAt = (R, t) => g.platform_points_m.map((p) => K.add(K.matVec(R, p), t));
  const segments = (P) => g.base_points_m.map((b, k) =>
    K.imageSegment(cam, K.applyPose(g.cMb, b), K.applyPose(g.cMb, P[k])));
  const goal = segments(platformAt(g.bMp_goal.R, g.bMp_goal.t_m));
  const good = K.lastGoodRows(data.n, (i) => [c.x_m[i], c.y_m[i], c.z_m[i], c.rx_deg[i], c.ry_deg[i], c.rz_deg[i]].every(Number.isFinite));
  return {
    cam,
    draw(ctx, i, px) {
      ctx.setLineDash([8, 6]);
      ctx.lineWidth = 2;
      ctx.strokeStyle = '#999';
      goal.forEach((seg) => {
        if (!seg) return;
        ctx.beginPath();
        ctx.moveTo(...px(seg[0]));
        ctx.lineTo(...px(seg[1]));
        ctx.stroke();
      });
      ctx.setLineDash([]);
      const last = good[i];
      const R = K.rotvecToMatrix([c.rx_deg[last], c.ry_deg[last], c.rz_deg[last]].map((v) => (v * Math.PI) / 180));
      segments(platformAt(R, [c.x_m[last], c.y_m[last], c.z_m[last]])).forEach((seg, k) => {
        if (!seg) return;
        ctx.strokeStyle = COLOURS[k % COLOURS.length];
        ctx.globalAlpha = observed.has(k + 1) ? 1 : 0.35;
        ctx.lineWidth = 5;
        ctx.beginPath();
        ctx.moveTo(...px(seg[0]));
        ctx.lineTo(...px(seg[1]));
        ctx.stroke();
        ctx.globalAlpha = 1;
        ctx.fillStyle = '#000';
        ctx.font = '12px sans-serif';
        const m = px([(seg[0][0] + seg[1][0]) / 2, (seg[0][1] + seg[1][1]) / 2]);
        ctx.fillText(`leg ${k + 1}`, m[0] + 6, m[1]);
      });
    },
  };
}

/** The image-plane view of one run in `container`. Returns { setRow(i), canvas }. */
export function createImageView(container, run, data) {
  const view = run.summary.kind === 'i4r' ? i4rRods(run, data)
    : run.summary.kind === 'hexapod' ? hexapodLegs(run, data) : pointFeatures(run, data);
  const canvas = document.createElement('canvas');
  canvas.className = 'image-canvas';
  const width = container.clientWidth || 560;
  const cam = view ? view.cam : { width_px: 640, height_px: 480 };
  const margin = 16;
  const s = (width - 2 * margin) / cam.width_px;
  canvas.width = width;
  canvas.height = Math.round(cam.height_px * s + 2 * margin);
  container.appendChild(canvas);
  const ctx = canvas.getContext('2d');
  const px = (p) => [margin + p[0] * s, margin + p[1] * s];
  function setRow(i) {
    ctx.fillStyle = '#ffffff';
    ctx.fillRect(0, 0, canvas.width, canvas.height);
    ctx.fillStyle = '#f4f6f8';
    ctx.fillRect(margin, margin, cam.width_px * s, cam.height_px * s);
    ctx.strokeStyle = '#000';
    ctx.lineWidth = 2;
    ctx.setLineDash(cam.guessed ? [4, 4] : []);
    ctx.strokeRect(margin, margin, cam.width_px * s, cam.height_px * s);
    ctx.setLineDash([]);
    ctx.fillStyle = '#555';
    ctx.font = '11px sans-serif';
    ctx.fillText(cam.guessed ? 'image size unknown (data extent)' : `${cam.width_px} x ${cam.height_px} px`,
      margin + 4, canvas.height - 3);
    if (view) {
      ctx.save();
      ctx.beginPath();
      ctx.rect(0, 0, canvas.width, canvas.height);
      ctx.clip();
      view.draw(ctx, i, px);
      ctx.restore();
    } else {
      ctx.fillText('no image features in this run', margin + 10, margin + 20);
    }
  }
  return { canvas, setRow };
}
