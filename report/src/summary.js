// What the report says about a run in words and table cells: the summary table's columns (a dash
// where a quantity does not apply, never a 0 that means "missing") and why a run did not converge.
// Plain functions of summary.json (and the parsed trajectory), tested with `node --test`
// (report/test/summary.test.mjs).
import { numbered } from './kinematics.js';

export const DASH = '-';
const DEG = 180 / Math.PI;

export const fmt = (v, unit = '') => {
  if (v === null || v === undefined) return DASH;
  if (typeof v === 'number') {
    if (!Number.isFinite(v)) return String(v);
    const a = Math.abs(v);
    const s = a !== 0 && (a < 1e-3 || a >= 1e5) ? v.toExponential(2) : String(Number(v.toPrecision(4)));
    return unit ? `${s} ${unit}` : s;
  }
  return String(v);
};

const isNum = (v) => typeof v === 'number' && Number.isFinite(v);
/** A condition number is >= 1; 0 (or nothing) means none was computed. */
const cond = (v) => (isNum(v) && v >= 1 ? fmt(v) : DASH);
const ARM_KINDS = ['arm_ibvs', 'planning'];
export const STAGE_NAMES = { 1: 'depth estimation', 2: 'planning', 3: 'plan execution', 4: 'AIBVS' };

/** Stage 4 (AIBVS) steps of a planning run, or null when stage 4 did not run. */
function aibvsSteps(s) {
  const n = s.aibvs && isNum(s.aibvs.frames) ? s.aibvs.frames : null;
  return n && n > 0 ? n : null;
}

const STEPS_TITLE = {
  i4r: 'control steps (camera frames)',
  ibvs: 'control iterations',
  arm_ibvs: 'control steps (camera frames)',
};

/** Columns of the summary table: { key, label, title, cell(run) -> { text, title? } }. */
export const COLUMNS = [
  { key: 'run', label: 'run', title: 'the result folder', cell: (r) => ({ text: r.name }) },
  {
    key: 'scenario', label: 'scenario', title: 'the scenario the run comes from (summary.json: scenario)',
    cell: (r) => {
      const s = r.summary;
      const sweep = s.sweep && isNum(s.sweep.index) ? ` (sweep run ${s.sweep.index})` : '';
      return { text: `${s.scenario || DASH}${sweep}`, title: s.scenario_file || '' };
    },
  },
  { key: 'kind', label: 'kind', cell: (r) => ({ text: r.summary.kind }) },
  { key: 'status', label: 'status', cell: (r) => ({ text: r.summary.status, title: reasonText(r.summary) }) },
  {
    key: 'steps', label: 'steps',
    title: 'control steps; for planning runs the AIBVS steps (stage 4, the only feedback stage)',
    cell: (r) => {
      const s = r.summary;
      if (s.kind === 'planning') {
        const n = aibvsSteps(s);
        return n ? { text: String(n), title: 'AIBVS steps (stage 4)' }
          : { text: DASH, title: `no AIBVS step: ${s.message || 'stage 4 did not run'}` };
      }
      return { text: isNum(s.iterations) ? String(s.iterations) : DASH, title: STEPS_TITLE[s.kind] || 'steps' };
    },
  },
  {
    key: 'stages', label: 'stage rows',
    title: 'planning runs: trajectory rows in stage 1 (depth estimation) / 2 (planning) / 3 (plan execution) / 4 (AIBVS); a dash for a stage that did not run',
    cell: (r) => {
      if (r.summary.kind !== 'planning' || !r.stage_rows) return { text: DASH };
      const n = [1, 2, 3, 4].map((k) => r.stage_rows[String(k)]);
      return {
        text: n.map((v) => (v ? String(v) : DASH)).join(' / '),
        title: n.map((v, k) => `stage ${k + 1} (${STAGE_NAMES[k + 1]}): ${v ? `${v} rows` : 'did not run'}`).join('; '),
      };
    },
  },
  { key: 'sim_time_s', label: 'time (s)', cell: (r) => ({ text: fmt(r.summary.sim_time_s) }) },
  { key: 'final_feature_error', label: 'final |e|', title: 'final feature error (normalised)', cell: (r) => ({ text: fmt(r.summary.final_feature_error) }) },
  { key: 'final_position_error_m', label: 'pos. error (m)', title: 'final position error of the camera (I4R: of E) against the goal', cell: (r) => ({ text: fmt(r.summary.final_position_error_m) }) },
  { key: 'final_rotation_error_deg', label: 'rot. error (deg)', title: 'final orientation error against the goal', cell: (r) => ({ text: fmt(r.summary.final_rotation_error_deg) }) },
  {
    key: 'max_condition', label: 'max cond',
    title: 'largest condition number of the interaction matrix the control law inverted (planning: in the AIBVS stage)',
    cell: (r) => {
      const s = r.summary;
      if (s.kind === 'planning' && !aibvsSteps(s)) return { text: DASH, title: 'no AIBVS step: no interaction matrix was inverted' };
      return { text: cond(s.max_condition) };
    },
  },
  {
    key: 'max_arm_condition', label: 'arm cond', title: "arm runs: largest condition number of the arm's Jacobian eJe",
    cell: (r) => ({ text: ARM_KINDS.includes(r.summary.kind) ? cond(r.summary.max_arm_condition) : DASH }),
  },
];

const RUN_STATUS = {
  max_iterations: 'the stop rule\'s time or iteration budget ran out before the error met its tolerance',
  diverged: 'the error or the camera depth grew past the divergence bound',
  feature_lost: 'a feature left the image or went behind the camera (I4R: an edge was lost)',
  joint_limit: 'a joint reached its position limit (or its speed limit, with speed_limit: stop); the step was refused and the robot stopped',
  workspace_limit: 'the camera left the allowed workspace',
  failed: 'a numerical failure: a singular or too ill-conditioned interaction matrix, a NaN, or a kinematics failure',
  interrupted: 'the run was interrupted (SIGINT or SIGTERM)',
  stale_image: 'the newest image was older than the loop allows',
  deadline_missed: 'control cycles finished after their deadline',
  robot_silent: 'the robot stopped answering',
};
const STEP_STATUS = {
  feature_lost: 'a feature was missing, outside the image or behind the camera',
  singular: 'the interaction matrix was rank deficient or too ill-conditioned',
  not_finite: 'a NaN or an infinity reached the control law',
  joint_limit: 'the step would have taken a joint past its position limit',
  joint_speed_limit: 'the step would have exceeded a joint speed limit',
  kinematics_failed: 'the inverse or forward kinematics failed',
  workspace_limit: 'the step would have left the workspace',
  stale_image: 'the image was too old',
  deadline_missed: 'the cycle finished after its deadline',
  robot_silent: 'the robot did not answer',
  invalid_input: 'an input of the wrong size',
};

/** The joint nearest to its limit in the last row where every joint angle is finite:
 *  { joint (1-based), q_deg, lo_deg, hi_deg, margin_deg, time_s } or null. */
export function jointNearestLimit(summary, data) {
  if (!data || !data.col) return null;
  const g = summary.geometry || {};
  const qs = numbered(data.col, 'q', '_rad');
  let limits = null;
  if (g.joint_range_rad) limits = qs.map(() => g.joint_range_rad);
  else if (g.dh && g.dh.length === qs.length) limits = g.dh.map((j) => [j.q_min_rad, j.q_max_rad]);
  if (!qs.length || !limits) return null;
  for (let i = data.n - 1; i >= 0; i--) {
    const q = qs.map((n) => data.col[n][i]);
    if (!q.every(Number.isFinite)) continue;
    let best = null;
    q.forEach((v, k) => {
      const [lo, hi] = limits[k];
      const margin = Math.min(v - lo, hi - v);
      if (!best || margin < best.margin) best = { k, v, lo, hi, margin };
    });
    return { joint: best.k + 1, q_deg: best.v * DEG, lo_deg: best.lo * DEG, hi_deg: best.hi * DEG,
      margin_deg: best.margin * DEG, time_s: data.col.time_s ? data.col.time_s[i] : null };
  }
  return null;
}

/** Why a run ended as it did: null for a converged run with nothing to add, else
 *  { failed: bool, headline, details: [string] }. */
export function runReason(summary, data = null) {
  const s = summary;
  const failed = s.status !== 'converged';
  const details = [];
  if (failed) {
    const at = [isNum(s.sim_time_s) ? `t = ${fmt(s.sim_time_s)} s` : null, isNum(s.iterations) ? `${s.iterations} steps` : null].filter(Boolean);
    if (at.length) details.push(`ended at ${at.join(', ')}`);
    if (s.last_step_status && s.last_step_status !== 'ok')
      details.push(`last step: ${s.last_step_status}${STEP_STATUS[s.last_step_status] ? ` (${STEP_STATUS[s.last_step_status]})` : ''}`);
  }
  if (s.message) details.push(s.message);
  if (s.planning && s.planning.message && s.planning.message !== s.message) details.push(`planner: ${s.planning.message}`);
  if (failed && s.depth_estimate && s.depth_estimate.status === 'failed') details.push('the depth estimate (stage 1) failed');
  if (failed && s.final_in_view === false) details.push('a target point is outside the image at the end');
  if (failed && (s.status === 'joint_limit' || s.last_step_status === 'joint_limit')) {
    const j = jointNearestLimit(s, data);
    if (j) details.push(`joint ${j.joint} stopped at ${fmt(j.q_deg)} deg, ${fmt(Math.abs(j.margin_deg))} deg ${j.margin_deg < 0 ? 'past' : 'from'} its limit (range ${fmt(j.lo_deg)} to ${fmt(j.hi_deg)} deg)`);
  }
  if (!failed && !details.length) return null;
  const headline = failed ? `Did not converge: ${s.status}${RUN_STATUS[s.status] ? ` - ${RUN_STATUS[s.status]}` : ''}` : 'Converged';
  return { failed, headline, details };
}

/** runReason as one line (the status cell's tooltip). */
export function reasonText(summary) {
  const r = runReason(summary);
  return r ? [r.headline, ...r.details].join('. ') : '';
}
