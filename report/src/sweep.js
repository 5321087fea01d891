// A sweep's page in the report (what `vservo sweep` wrote, read by app/report_sweep.cpp): the
// aggregate (success rate, error statistics over the converged runs), the outcome per grid point
// (a table coloured by success rate, and plots against the grid value), the perturbations with the
// base scenario's own calibration error and noise, and the worst runs with the command that
// replays each one. docs/report.md, docs/robustness.md.
import { DASH, fmt } from './summary.js';
import { createXYPlot } from './plots.js';

const isNum = (v) => typeof v === 'number' && Number.isFinite(v);
export const percent = (v) => (isNum(v) ? `${Number((100 * v).toFixed(1))} %` : DASH);
/** Background of a success rate: red (0) to green (1), grey when there is none. */
export const heat = (v) => (isNum(v) ? `hsl(${Math.round(120 * v)}, 62%, 80%)` : '#eeeeee');

const gridText = (sw) => {
  const g = sw.sweep.spec.grid;
  return g.keys.length ? g.keys.map((k, i) => `${k} = ${g.values[i].join(', ')}`).join('; ') : 'none';
};
const paramsText = (sw) => Object.entries(sw.sweep.spec.params).map(([k, v]) => `${k} ${v}`).join(', ') || 'none';
const statusesText = (st) => Object.entries(st || {}).map(([k, n]) => `${k} ${n}`).join(', ');

/** Columns of the report's table of sweeps: { key, label, cell(sweep) -> text }. */
export function sweepTableColumns() {
  return [
    { key: 'sweep', label: 'sweep', cell: (sw) => sw.name },
    { key: 'scenario', label: 'scenario', cell: (sw) => sw.scenario },
    { key: 'kind', label: 'kind', cell: (sw) => sw.kind },
    { key: 'runs', label: 'runs', cell: (sw) => String(sw.overall.runs) },
    { key: 'grid', label: 'grid', cell: gridText },
    { key: 'params', label: 'fixed parameters', cell: paramsText },
    { key: 'success', label: 'success rate', cell: (sw) => `${percent(sw.overall.success_rate)} (${sw.overall.converged} of ${sw.overall.valid})` },
    {
      key: 'headline', label: 'p50 / p90 / max (converged)',
      cell: (sw) => {
        const m = sw.headline[0], e = sw.overall.metrics[m];
        return e && e.n ? `${m}: ${fmt(e.p50)} / ${fmt(e.p90)} / ${fmt(e.max)}` : `${m}: ${DASH}`;
      },
    },
  ];
}

/** Draws the sweep's page into `container`; returns { plots: [uPlot] }. */
export function createSweepPage(container, sw, { el, runs, openRun }) {
  const spec = sw.sweep.spec;
  const agg = sw.aggregate;
  const o = sw.overall;
  const keys = spec.grid.keys;
  const points = agg.points;
  const plots = [];
  const table = (id, head, rows) => el('table', { id, class: 'summary' },
    el('thead', {}, el('tr', {}, head.map((h) => el('th', {}, h)))), el('tbody', {}, rows));

  container.append(
    el('h2', { id: 'sweep-title' }, `Sweep ${sw.name}`),
    el('p', { class: 'meta' }, `scenario ${sw.scenario} (${spec.scenario.file_name}, kind ${sw.kind}); ${spec.runs_per_point} runs per grid point, ` +
      `${points.length} grid points, seed ${sw.seed}, spec ${sw.sweep.spec_hash}; ` +
      (agg.complete ? `complete (${agg.total_runs} runs)` : `incomplete: shard ${agg.shard.k}/${agg.shard.n}, ${agg.runs_in_output} of ${agg.total_runs} runs`)));

  // ------------------------------------------------------------------ the aggregate
  container.append(el('h3', {}, 'Outcome'),
    el('p', { id: 'sweep-success', class: 'sweep-success' },
      el('strong', {}, `success rate ${percent(o.success_rate)}`),
      ` (${o.converged} of ${o.valid} valid runs converged; ${o.invalid} invalid; ${percent(o.success_rate_all)} of all ${o.runs} runs). Statuses: ${statusesText(o.statuses)}.`),
    el('p', { class: 'meta' }, 'Error statistics over the converged runs (nearest-rank percentiles, as aggregate.json):'),
    table('sweep-metrics', ['metric', 'n', 'p50', 'p90', 'p99', 'max'],
      sw.columns.metrics.map((m) => {
        const e = o.metrics[m] || {};
        return el('tr', { 'data-metric': m }, el('td', {}, m), el('td', {}, String(e.n ?? 0)), ['p50', 'p90', 'p99', 'max'].map((p) => el('td', {}, fmt(e[p]))));
      })));

  // ------------------------------------------------------------------ per grid point
  const head = sw.headline;
  container.append(el('h3', {}, 'Per grid point'),
    el('p', { class: 'meta' }, keys.length ? `The grid axis: ${gridText(sw)}. Success rate = converged / valid runs (cell colour: red 0 %, green 100 %).`
      : 'No grid axis: one point.'),
    table('sweep-points', ['#', ...keys, 'runs', 'valid', 'converged', 'success rate', 'statuses', ...head.map((m) => `${m} p50 / p90 / max`)],
      points.map((pt) => el('tr', { 'data-grid-index': String(pt.grid_index) },
        el('td', {}, String(pt.grid_index)),
        keys.map((k) => el('td', {}, String(pt.values[k]))),
        el('td', {}, String(pt.runs)), el('td', {}, String(pt.valid)), el('td', {}, String(pt.converged)),
        el('td', { class: 'heat', style: `background:${heat(pt.success_rate)}`, 'data-rate': isNum(pt.success_rate) ? String(pt.success_rate) : '' }, percent(pt.success_rate)),
        el('td', {}, statusesText(pt.statuses)),
        head.map((m) => {
          const e = pt.metrics[m] || {};
          return el('td', {}, e.n ? `${fmt(e.p50)} / ${fmt(e.p90)} / ${fmt(e.max)}` : DASH);
        })))));
  if (points.length >= 2) {
    const div = el('div', { class: 'plots', id: 'sweep-plots' });
    container.append(div);
    const v = keys.length ? points.map((pt) => pt.values[keys[0]]) : [];
    const increasing = v.length && v.every((x, i) => isNum(x) && (i === 0 || x > v[i - 1]));
    const x = increasing ? v : points.map((pt) => pt.grid_index);
    const xLabel = increasing ? keys[0] : 'grid point';
    plots.push(createXYPlot(div, { title: 'Success rate per grid point', xLabel, yLabel: '%', range: [0, 100],
      x, series: [{ label: 'converged / valid', y: points.map((pt) => (isNum(pt.success_rate) ? 100 * pt.success_rate : NaN)) }] }));
    const m = head[0];
    const stat = (p) => points.map((pt) => (pt.metrics[m] && isNum(pt.metrics[m][p]) ? pt.metrics[m][p] : NaN));
    if (stat('max').some(isNum)) {
      plots.push(createXYPlot(div, { title: `${m} over the converged runs`, xLabel, yLabel: m,
        x, series: [{ label: 'p50', y: stat('p50') }, { label: 'p90', y: stat('p90') }, { label: 'max', y: stat('max') }] }));
    }
  }

  // ------------------------------------------------------------------ perturbations
  const P = sw.parameters;
  const paramRows = [
    ...Object.entries(spec.params).map(([k, v]) => [k, `${v} ${P[k] ? P[k].unit : ''}`, P[k] && P[k].setting ? 'setting' : 'amplitude', P[k] ? P[k].meaning : '']),
    ...keys.map((k, i) => [k, `${spec.grid.values[i].join(', ')} ${P[k] ? P[k].unit : ''} (grid axis)`, P[k] && P[k].setting ? 'setting' : 'amplitude', P[k] ? P[k].meaning : '']),
  ];
  const own = sw.scenario_values.filter((c) => c.value !== 0);
  container.append(el('h3', {}, 'Perturbations'),
    paramRows.length ? table('sweep-params', ['parameter', 'value', 'sort', 'what it changes'], paramRows.map((r) => el('tr', {}, r.map((c, k) => el('td', k === 3 ? { class: 'note' } : {}, c)))))
      : el('p', {}, 'No parameter given: every run is the scenario itself with its own seed.'),
    el('p', { class: 'meta' }, `The scenario's own calibration error and noise (runs.csv columns scenario_*, the same in every row; the sweep's perturbations are added to them, a noise setting replaces the file's noise): `,
      own.length ? '' : 'none (all zero).'),
    own.length ? table('sweep-scenario-values', ['column', 'value'], own.map((c) => el('tr', {}, el('td', {}, c.column), el('td', {}, fmt(c.value))))) : '');

  // ------------------------------------------------------------------ the worst runs
  const replay = sw.replay;
  const warn = {
    changed: `${replay.scenario_path} has changed since the sweep: these commands would run another sweep (sweep.json holds the original text; write it back to replay exactly).`,
    missing: `${replay.scenario_path} no longer exists: write the scenario text of sweep.json there to replay.`,
    not_recorded: `sweep.json does not record where the scenario file was (an older sweep): replace ${replay.scenario_path} by its path.`,
  }[replay.scenario_status];
  // What this run drew: every perturbation column that is not zero (runs.csv's columns and units).
  const drawn = (p) => {
    const parts = Object.entries(p || {}).filter(([, v]) => v !== null && v !== 0).map(([k, v]) => `${k} ${fmt(v)}`);
    return parts.length ? parts.join(', ') : 'none (the scenario itself)';
  };
  const replayed = (w) => {
    const prefix = runs.includes(`${sw.name}/${w.replay_folder}`) ? `${sw.name}/` : '';
    const name = `${prefix}${w.replay_folder}`;
    return runs.includes(name) ? el('a', { href: '#', class: 'replayed', onclick: (e) => { e.preventDefault(); openRun(name); } }, name) : DASH;
  };
  container.append(el('h3', {}, 'Worst runs'),
    el('p', { class: 'meta' }, `Up to ${sw.worst.length} runs, worst first: internal errors, runs that did not converge, invalid perturbed tasks, then converged runs, each by ${head[0]} (largest first). ` +
      'The command writes the run as `vservo run` would (summary.json with its perturbation, trajectory.csv); `vservo report` on the sweep folder then shows it.'),
    warn ? el('p', { class: 'reason reason-failed', id: 'sweep-replay-warning' }, warn) : '',
    table('sweep-worst', ['run', 'seed', ...keys, 'status', 'note', 'drawn perturbation', ...head, 'replay command', 'replayed'],
      sw.worst.map((w) => el('tr', { 'data-index': String(w.index) },
        el('td', {}, String(w.index)),
        // The run's seed whole (a string: a JavaScript number would round it), to copy.
        el('td', {}, el('code', { class: 'seed' }, String(w.seed))),
        keys.map((k) => el('td', {}, String(w.grid[k]))),
        el('td', { class: `status status-${w.status}` }, w.status),
        el('td', { class: 'note' }, w.note || DASH),
        el('td', { class: 'note perturbation' }, drawn(w.perturbation)),
        head.map((m) => el('td', {}, fmt(w.metrics[m]))),
        el('td', {}, el('code', { class: 'command' }, w.command)),
        el('td', {}, replayed(w))))));

  container.append(el('h3', {}, 'The scenario'),
    el('details', {}, el('summary', {}, `${spec.scenario.file_name} as the sweep ran it (sweep.json)`), el('pre', { class: 'scenario-text' }, spec.scenario.text)));
  return { plots };
}
