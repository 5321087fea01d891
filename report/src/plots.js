// The interactive plots (uPlot) of one run, chosen by summary kind; unknown kinds get one plot per
// numeric column. Every plot shows the current time of the slider as a vertical line and, for the
// arm kinds, the stages as background bands.
import uPlot from 'uplot';
import * as K from './kinematics.js';

export const COLOURS = ['#1f77b4', '#ff7f0e', '#2ca02c', '#d62728', '#9467bd', '#8c564b', '#e377c2', '#7f7f7f',
  '#bcbd22', '#17becf', '#aec7e8', '#ffbb78', '#98df8a', '#ff9896', '#c5b0d5', '#c49c94'];
export const STAGES = { 0: ['IBVS', 'rgba(255,255,255,0)'], 1: ['depth estimation', 'rgba(253,232,200,0.7)'],
  2: ['planning', 'rgba(224,224,224,0.7)'], 3: ['plan execution', 'rgba(216,236,248,0.7)'], 4: ['AIBVS', 'rgba(227,244,220,0.7)'] };
const DEG = 180 / Math.PI;

/** Plot specifications for a run: [{title, y, log, series: [{label, col, f}], limits}]. */
export function plotSpecs(run, data) {
  const c = data.col;
  const kind = run.summary.kind;
  const has = (n) => !!c[n];
  const S = (col, label, f) => ({ col, label: label || col, f });
  const specs = [];
  const velocity = () => {
    const lin = ['vx_m_s', 'vy_m_s', 'vz_m_s', 'Vx_m_s', 'Vy_m_s', 'Vz_m_s'].filter(has);
    const ang = ['wx_rad_s', 'wy_rad_s', 'wz_rad_s', 'Wx_rad_s', 'Wy_rad_s', 'Wz_rad_s'].filter(has);
    if (lin.length) specs.push({ title: 'Linear velocity', y: 'm/s', series: lin.map((n) => S(n, n.split('_')[0])) });
    if (ang.length) specs.push({ title: 'Angular velocity', y: 'rad/s', series: ang.map((n) => S(n, n.split('_')[0])) });
  };
  /** limits: [[min, max] rad] per joint, or null. */
  const joints = (limits) => {
    const qs = K.numbered(c, 'q', '_rad');
    if (!qs.length) return;
    const lim = limits && limits.length === qs.length ? limits.map(([a, b]) => [a * DEG, b * DEG]) : null;
    specs.push({ title: 'Joint angles' + (lim ? ' (dashed: limits)' : ''), y: 'deg',
      series: qs.map((n, k) => S(n, `q${k + 1}`, (v) => v * DEG)), limits: lim });
  };
  if (kind === 'i4r') {
    const edges = data.names.filter((n) => n.startsWith('eTe_') && has(n));
    if (edges.length) specs.push({ title: 'Per-edge error e_ij^T e_ij', y: 'e^T e', log: true,
      series: edges.map((n) => S(n, n.slice(4).replace('leg', 'L').replace('_rod', ' r').replace('_edge', ' e'))) });
    if (has('ex_mm')) specs.push({ title: 'Cartesian position error', y: 'mm',
      series: [S('ex_mm', 'x'), S('ey_mm', 'y'), S('ez_mm', 'z')] });
    if (has('etheta_deg')) specs.push({ title: 'Orientation error', y: 'deg', series: [S('etheta_deg', 'theta')] });
    const g = run.summary.geometry;
    joints(g && g.joint_range_rad ? [0, 1, 2, 3].map(() => g.joint_range_rad) : null);
    velocity();
  } else if (kind === 'hexapod') {
    if (has('feature_error')) specs.push({ title: "The law's error |e|", y: '|e|', log: true, series: [S('feature_error', '|e|')] });
    if (has('ex_mm')) specs.push({ title: 'Platform position error', y: 'mm', series: [S('ex_mm', 'x'), S('ey_mm', 'y'), S('ez_mm', 'z')] });
    if (has('erot_deg')) specs.push({ title: 'Platform rotation error', y: 'deg', series: [S('erot_deg', 'angle')] });
    if (has('sigma_min')) specs.push({ title: 'Hidden robot: smallest singular value of the stacked matrix', y: 'sigma_min', log: true,
      series: [S('sigma_min', 'sigma_min')] });
    const qs = K.numbered(c, 'q', '_m');
    if (qs.length) specs.push({ title: 'Leg lengths', y: 'mm', series: qs.map((n, k) => S(n, `leg ${k + 1}`, (v) => v * 1000)) });
    velocity();
  } else if (kind === 'ibvs' || kind === 'arm_ibvs' || kind === 'planning') {
    const errs = K.numbered(c, 'err', '_px');
    if (errs.length) specs.push({ title: 'Feature position error', y: 'px', log: true, series: errs.map((n, k) => S(n, `point ${k + 1}`)) });
    if (has('feature_error')) specs.push({ title: 'Feature error |s - s*|', y: 'normalised', log: true, series: [S('feature_error', '|e|')] });
    if (has('feature_error_px_max') && !errs.length) specs.push({ title: 'Largest point error', y: 'px', log: true, series: [S('feature_error_px_max', 'max')] });
    const six = ['e_xc', 'e_yc', 'e_pz', 'e_thx_rad', 'e_thy_rad', 'e_thz_rad'].filter(has);
    if (six.length) specs.push({ title: "The six selected features' error", y: 'error', series: six.map((n) => S(n, n.replace('_rad', ''))) });
    const pos = ['cam_x_m', 'cam_y_m', 'cam_z_m'].filter(has);
    if (pos.length) specs.push({ title: 'Camera position', y: 'm', series: pos.map((n) => S(n, n.split('_')[1])) });
    velocity();
    const g = run.summary.geometry;
    joints(g && g.dh ? g.dh.map((j) => [j.q_min_rad, j.q_max_rad]) : null);
    const depth = K.numbered(c, 'Z', '_m');
    if (depth.length) specs.push({ title: 'Depths', y: 'm', series: depth.map((n, k) => S(n, `Z${k + 1}`)) });
  } else {
    // Unknown kind: every numeric, non-constant column.
    data.names.filter((n) => has(n) && !['time_s', 'iteration', 'frame'].includes(n)).forEach((n) => {
      const a = c[n].filter(Number.isFinite);
      if (a.length && Math.min(...a) !== Math.max(...a) && specs.length < 16) specs.push({ title: n, y: n, series: [S(n, n)] });
    });
  }
  return specs;
}

function cursorPlugin(state, stage) {
  return {
    hooks: {
      drawClear: [(u) => {
        if (!stage) return;
        const ctx = u.ctx, t = u.data[0];
        const top = u.bbox.top, h = u.bbox.height;
        let s = 0;
        for (let i = 1; i <= t.length; i++) {
          if (i === t.length || stage[i] !== stage[s]) {
            const st = STAGES[stage[s]];
            if (st) {
              const x0 = u.valToPos(t[s], 'x', true), x1 = u.valToPos(t[Math.min(i, t.length - 1)], 'x', true);
              ctx.fillStyle = st[1];
              ctx.fillRect(x0, top, x1 - x0, h);
            }
            s = i;
          }
        }
      }],
      draw: [(u) => {
        const ctx = u.ctx;
        const x = u.valToPos(state.time, 'x', true);
        ctx.save();
        ctx.strokeStyle = '#e6007e';  // the time cursor: a colour no series uses
        ctx.lineWidth = 1.5;
        ctx.beginPath();
        ctx.moveTo(x, u.bbox.top);
        ctx.lineTo(x, u.bbox.top + u.bbox.height);
        ctx.stroke();
        ctx.restore();
      }],
    },
  };
}

function limitsPlugin(limits) {
  return {
    hooks: {
      draw: [(u) => {
        const ctx = u.ctx;
        ctx.save();
        ctx.setLineDash([6, 4]);
        ctx.lineWidth = 1;
        limits.forEach(([lo, hi], k) => {
          ctx.strokeStyle = limits.length === 1 ? '#c0392b' : COLOURS[k % COLOURS.length];
          [lo, hi].forEach((v) => {
            const y = u.valToPos(v, 'y', true);
            if (y < u.bbox.top || y > u.bbox.top + u.bbox.height) return;
            ctx.beginPath();
            ctx.moveTo(u.bbox.left, y);
            ctx.lineTo(u.bbox.left + u.bbox.width, y);
            ctx.stroke();
          });
        });
        ctx.restore();
      }],
    },
  };
}

/** Log-axis ticks inside [min, max]: the decades (at most ~6: every k-th decade when there are
 * more), or 1-2-5 of each decade when fewer than three decades fall inside the range. uPlot's own
 * label filter for log axes (which blanks some ticks' labels) is replaced by these ticks. */
export function logTicks(min, max) {
  if (!(min > 0 && max > min && Number.isFinite(max))) return [];
  const inside = (v) => v >= min * (1 - 1e-9) && v <= max * (1 + 1e-9);
  const lo = Math.floor(Math.log10(min)), hi = Math.ceil(Math.log10(max));
  const decade = (k) => Number(`1e${k}`);  // exact powers of ten (10 ** -5 is not)
  let ticks = [];
  for (let k = lo; k <= hi; k++) if (inside(decade(k))) ticks.push(decade(k));
  if (ticks.length >= 3) {
    const step = Math.ceil(ticks.length / 6);
    const last = ticks.length - 1;  // keep the top decade, then every step-th below it
    return ticks.filter((v, i) => (last - i) % step === 0);
  }
  ticks = [];
  for (let k = lo; k <= hi; k++) [1, 2, 5].forEach((m) => { const v = Number(`${m}e${k}`); if (inside(v)) ticks.push(v); });
  return ticks;
}

/** The fewest decimals that write `step` exactly (0.25: 2, 0.5: 1, 20: 0), at most 15. */
function decimalsOf(step) {
  for (let d = 0; d < 15; d++) {
    const x = step * 10 ** d;
    if (Math.abs(x - Math.round(x)) < 1e-6 * Math.max(1, x)) return d;
  }
  return 15;
}

/** Labels of ticks `splits` spaced `incr` apart (linear axes): as many decimals as the spacing
 * needs, exponent notation for very small or large numbers; never "-0". */
export function linearLabels(splits, incr) {
  const finite = splits.filter(Number.isFinite);
  const big = Math.max(0, ...finite.map(Math.abs));
  const step = incr > 0 && Number.isFinite(incr) ? incr : big || 1;
  const exp = big !== 0 && (big < 1e-3 || big >= 1e5);
  return splits.map((v) => {
    if (!Number.isFinite(v)) return String(v);
    if (Math.abs(v) < step * 1e-9) return '0';
    if (exp) {  // mantissa digits: enough for the spacing relative to the largest tick
      const digits = Math.min(15, decimalsOf(step / 10 ** Math.floor(Math.log10(big))));
      return v.toExponential(digits).replace(/\.?0+e/, 'e').replace('e+', 'e');
    }
    return String(Number(v.toFixed(decimalsOf(step))));
  });
}

/** Labels of log-axis ticks (powers of ten, and 2 and 5 times them). */
export function logLabels(splits) {
  return splits.map((v) => {
    if (!(v > 0) || !Number.isFinite(v)) return String(v);
    if (v >= 0.01 && v <= 1000) return String(Number(v.toPrecision(3)));
    const [m, e] = v.toExponential().split('e');
    return `${Number(Number(m).toPrecision(3))}e${Number(e)}`;
  });
}

/** Width of a vertical axis: its widest tick label (in the axis font), the tick and the gap, so
 * that the axis title beside it never overlaps a label. */
function axisSize(u, values, axisIdx) {
  const axis = u.axes[axisIdx];
  const tick = (axis.ticks && axis.ticks.show !== false ? axis.ticks.size : 0) || 0;
  if (!values || !values.length) return 50;
  const ctx = u.ctx;
  ctx.save();
  ctx.font = axis.font ? axis.font[0] : '12px sans-serif';
  const w = Math.max(...values.map((v) => (v == null ? 0 : ctx.measureText(String(v)).width)));
  ctx.restore();
  return Math.ceil(w / (window.devicePixelRatio || 1)) + tick + (axis.gap || 5) + 6;
}

/** Draws the plots of a run into `container`; returns { plots: [uPlot], setTime(t) }. */
export function createPlots(container, run, data) {
  const state = { time: 0 };
  const t = Array.from(data.col.time_s);
  const stage = data.col.stage ? Array.from(data.col.stage) : null;
  const plots = [];
  const width = Math.max(320, Math.floor((container.clientWidth || 1000) / 2) - 24);
  plotSpecs(run, data).forEach((spec) => {
    const div = document.createElement('div');
    div.className = 'plot';
    container.appendChild(div);
    const ys = spec.series.map((s) => Array.from(data.col[s.col], (v) => {
      const w = s.f ? s.f(v) : v;
      return Number.isFinite(w) && (!spec.log || w > 0) ? w : null;
    }));
    let limits = spec.limits || null;
    // one shared range (the I4R's) is drawn once
    if (limits && limits.every((l) => l[0] === limits[0][0] && l[1] === limits[0][1])) limits = [limits[0]];
    let yRange;
    if (limits) {
      const all = ys.flat().filter((v) => v !== null).concat(limits.flat());
      const lo = Math.min(...all), hi = Math.max(...all), pad = 0.08 * (hi - lo || 1);
      yRange = [lo - pad, hi + pad];
    }
    const plugins = [cursorPlugin(state, stage)];
    if (limits) plugins.push(limitsPlugin(limits));
    const opts = {
      title: spec.title,
      width,
      height: 230,
      plugins,
      scales: { x: { time: false }, y: spec.log ? { distr: 3 } : (yRange ? { range: yRange } : {}) },
      axes: [{ label: 'time (s)', values: (u, v, i, space, incr) => linearLabels(v, incr) },
        spec.log ? { label: spec.y, size: axisSize, splits: (u, i, min, max) => logTicks(min, max), filter: (u, v) => v, values: (u, v) => logLabels(v) }
          : { label: spec.y, size: axisSize, values: (u, v, i, space, incr) => linearLabels(v, incr) }],
      legend: { live: true },
      series: [{ label: 't (s)' }, ...spec.series.map((s, k) => ({
        label: s.label, stroke: COLOURS[k % COLOURS.length], width: 1.5, spanGaps: false, points: { show: false },
      }))],
    };
    const u = new uPlot(opts, [t, ...ys], div);
    plots.push(u);
  });
  return {
    plots,
    setTime(time) {
      state.time = time;
      plots.forEach((u) => u.redraw(false, false));
    },
  };
}

/** One plot of points (x, y) for the sweep page: `series` [{label, y}], linear axes labelled as
 * the trajectory plots are. Returns the uPlot. */
export function createXYPlot(container, { title, xLabel, yLabel, x, series, log = false, range = null }) {
  const div = document.createElement('div');
  div.className = 'plot';
  container.appendChild(div);
  const width = Math.max(320, Math.floor((container.clientWidth || 1000) / 2) - 24);
  const ys = series.map((s) => s.y.map((v) => (Number.isFinite(v) && (!log || v > 0) ? v : null)));
  const opts = {
    title,
    width,
    height: 230,
    scales: { x: { time: false }, y: log ? { distr: 3 } : range ? { range } : {} },
    axes: [{ label: xLabel, values: (u, v, i, space, incr) => linearLabels(v, incr) },
      log ? { label: yLabel, size: axisSize, splits: (u, i, min, max) => logTicks(min, max), filter: (u, v) => v, values: (u, v) => logLabels(v) }
        : { label: yLabel, size: axisSize, values: (u, v, i, space, incr) => linearLabels(v, incr) }],
    legend: { live: true },
    series: [{ label: xLabel }, ...series.map((s, k) => ({
      label: s.label, stroke: COLOURS[k % COLOURS.length], width: 1.5, points: { show: true, size: 7, fill: COLOURS[k % COLOURS.length] },
    }))],
  };
  return new uPlot(opts, [x, ...ys], div);
}
