// vservo report: the page. Reads the runs and sweeps inlined by `vservo report`
// (script#vservo-data) and shows the summary table of every run (named by result folder), the
// table of every sweep and, for the selected run, why it did not converge (near the top), the 3D
// view, the image-plane view and the plots, all at the time of one slider (with a play button),
// and the run's PNG figures; for a selected sweep, its page (report/src/sweep.js).
import { parseCsv } from './kinematics.js';
import { createScene3d } from './scene3d.js';
import { createImageView } from './image_view.js';
import { createPlots, STAGES } from './plots.js';
import { COLUMNS, fmt, runReason } from './summary.js';
import { createSweepPage, sweepTableColumns } from './sweep.js';

const el = (tag, attrs = {}, ...children) => {
  const e = document.createElement(tag);
  Object.entries(attrs).forEach(([k, v]) => {
    if (k === 'class') e.className = v;
    else if (k.startsWith('on')) e.addEventListener(k.slice(2), v);
    else e.setAttribute(k, v);
  });
  children.flat().forEach((c) => e.append(c instanceof Node ? c : document.createTextNode(String(c))));
  return e;
};

function flatten(obj, prefix = '', out = []) {
  Object.entries(obj).forEach(([k, v]) => {
    if (k === 'geometry') return;
    const key = prefix ? `${prefix}.${k}` : k;
    if (v && typeof v === 'object' && !Array.isArray(v)) flatten(v, key, out);
    else out.push([key, Array.isArray(v) ? `[${v.map((x) => (Array.isArray(x) ? `[${x.map((y) => fmt(y)).join(', ')}]` : fmt(x))).join(', ')}]` : fmt(v)]);
  });
  return out;
}

function main() {
  const data = JSON.parse(document.getElementById('vservo-data').textContent);
  const runs = data.runs;
  const sweeps = data.sweeps || [];
  const app = document.getElementById('app');
  const plural = (n, w) => `${n} ${w}${n === 1 ? '' : 's'}`;
  const counts = [runs.length ? plural(runs.length, 'run') : '', sweeps.length ? plural(sweeps.length, 'sweep') : ''].filter(Boolean).join(' and ');
  app.append(el('header', {},
    el('h1', {}, 'vservo report'),
    el('p', { class: 'meta' }, `${counts} from ${data.source} (vservo ${data.vservo_version}). `,
      runs.length ? 'Select a run in the table; drag the time slider or press play to animate the 3D and image views.' : '')));

  // Summary table: one row per result folder.
  const tbody = el('tbody');
  const table = el('table', { id: 'summary-table', class: 'summary' },
    el('thead', {}, el('tr', {}, COLUMNS.map((c) => el('th', c.title ? { title: c.title } : {}, c.label)))), tbody);
  runs.forEach((r, k) => {
    const tr = el('tr', { 'data-run': r.name, onclick: () => select(k) },
      COLUMNS.map((c) => {
        const { text, title } = c.cell(r);
        const attrs = { 'data-col': c.key };
        if (c.key === 'status') attrs.class = `status status-${r.summary.status}`;
        if (title) attrs.title = title;
        return el('td', attrs, text);
      }));
    tbody.append(tr);
  });
  if (runs.length) app.append(el('section', {}, el('h2', {}, 'Runs'), el('div', { class: 'table-scroll' }, table)));

  // Sweeps table.
  const sweepBody = el('tbody');
  const SC = sweepTableColumns();
  sweeps.forEach((sw, k) => sweepBody.append(el('tr', { 'data-sweep': sw.name, onclick: () => selectSweep(k) },
    SC.map((c) => el('td', { 'data-col': c.key }, c.cell(sw))))));
  if (sweeps.length) {
    app.append(el('section', {}, el('h2', {}, 'Sweeps'),
      el('div', { class: 'table-scroll' }, el('table', { id: 'sweep-table', class: 'summary' }, el('thead', {}, el('tr', {}, SC.map((c) => el('th', {}, c.label)))), sweepBody))));
  }
  const sweepSection = el('section', { id: 'sweep', hidden: '' });
  app.append(sweepSection);

  // The selected run.
  const picker = el('select', { id: 'run-select', onchange: (e) => select(Number(e.target.value)) },
    runs.map((r, k) => el('option', { value: String(k) }, r.name)));
  const title = el('h2', { id: 'run-title' });
  const subtitle = el('p', { id: 'run-subtitle', class: 'meta' });
  const reason = el('div', { id: 'run-reason', class: 'reason', hidden: '' });
  const slider = el('input', { id: 'time-slider', type: 'range', min: '0', max: '0', value: '0', step: '1' });
  const timeLabel = el('span', { id: 'time-label', class: 'time' }, 't = 0 s');
  const play = el('button', { id: 'play', type: 'button' }, 'Play');
  const view3d = el('div', { id: 'view3d', class: 'view3d' });
  const imageView = el('div', { id: 'image-view', class: 'image-view' });
  const plotsDiv = el('div', { id: 'plots', class: 'plots' });
  const figures = el('div', { id: 'figures', class: 'figures' });
  const details = el('div', { id: 'details' });
  const runSection = el('section', { id: 'run' },
    el('div', { class: 'run-head' }, title, el('label', {}, 'run ', picker)), subtitle, reason,
    el('div', { class: 'controls' }, play, slider, timeLabel),
    el('div', { class: 'views' },
      el('figure', {}, view3d, el('figcaption', {}, '3D view (drag to orbit, wheel to zoom)')),
      el('figure', {}, imageView, el('figcaption', {}, 'image plane (px): current features, paths, desired (x or dashed)'))),
    el('h3', {}, 'Plots'), plotsDiv,
    el('h3', {}, 'Figures (PNG, tools/plots/vservo_plots.py)'), figures,
    el('h3', {}, 'summary.json'), details);
  if (runs.length) app.append(runSection);

  let current = null;
  let playing = null;

  function setRow(i) {
    if (!current) return;
    const { data: d } = current;
    const t = d.col.time_s[i];
    slider.value = String(i);
    timeLabel.textContent = `t = ${t.toFixed(3)} s (row ${i + 1} of ${d.n})`;
    current.scene.setRow(i);
    current.image.setRow(i);
    current.plots.setTime(t);
  }

  function stop() {
    if (playing) cancelAnimationFrame(playing.raf);
    playing = null;
    play.textContent = 'Play';
  }

  let sweepPage = null;
  function selectSweep(k) {
    stop();
    const sw = sweeps[k];
    sweepBody.querySelectorAll('tr').forEach((tr, j) => tr.classList.toggle('selected', j === k));
    tbody.querySelectorAll('tr').forEach((tr) => tr.classList.remove('selected'));
    runSection.hidden = true;
    sweepSection.hidden = false;
    sweepSection.replaceChildren();
    sweepPage = createSweepPage(sweepSection, sw, { el, runs: runs.map((r) => r.name), openRun: (name) => select(runs.findIndex((r) => r.name === name)) });
    document.body.dataset.selected = `sweep:${sw.name}`;
  }

  function select(k) {
    stop();
    sweepSection.hidden = true;
    runSection.hidden = false;
    sweepPage = null;
    sweepBody.querySelectorAll('tr').forEach((tr) => tr.classList.remove('selected'));
    if (current) current.scene.dispose();
    [view3d, imageView, plotsDiv, figures, details].forEach((e) => e.replaceChildren());
    const run = runs[k];
    const d = parseCsv(run.csv);
    picker.value = String(k);
    tbody.querySelectorAll('tr').forEach((tr, j) => tr.classList.toggle('selected', j === k));
    const s = run.summary;
    title.textContent = run.name;
    subtitle.textContent = `scenario ${s.scenario || '-'}${s.scenario_file ? ` (${s.scenario_file})` : ''}, kind ${s.kind}, status ${s.status}` +
      (s.sweep ? `, run ${s.sweep.index} of sweep ${s.sweep.spec_hash}` : '');
    const why = runReason(s, d);
    reason.hidden = !why;
    reason.className = `reason ${why && why.failed ? 'reason-failed' : 'reason-info'}`;
    reason.replaceChildren(...(why ? [el('strong', {}, why.headline), why.details.length ? el('ul', {}, why.details.map((t) => el('li', {}, t))) : ''] : []));
    slider.max = String(Math.max(0, d.n - 1));
    const scene = createScene3d(view3d, run, d);
    const image = createImageView(imageView, run, d);
    if (d.col.stage) {  // the arm runs' stages, shaded in the plots
      const codes = [...new Set(d.col.stage)].filter((c) => STAGES[c]);
      plotsDiv.append(el('p', { class: 'stages' }, 'stages: ', codes.map((c) => el('span', { class: 'stage' },
        el('i', { style: `background:${STAGES[c][1]}` }), STAGES[c][0]))));
    }
    const plots = createPlots(plotsDiv, run, d);
    current = { run, data: d, scene, image, plots };
    if (!run.figures.length) figures.append(el('p', {}, 'No PNG figures in this run folder (run tools/plots/vservo_plots.py).'));
    run.figures.forEach((f) => figures.append(el('figure', {}, el('img', { src: f.src, alt: f.name, loading: 'lazy' }), el('figcaption', {}, f.name))));
    details.append(el('table', { class: 'kv' }, flatten(s).map(([key, v]) => el('tr', {}, el('td', {}, key), el('td', {}, v)))));
    if (run.rows_total > d.n) details.append(el('p', { class: 'meta' }, `trajectory: ${d.n} of ${run.rows_total} rows shown (evenly spaced, the last row included).`));
    setRow(0);
    document.body.dataset.selected = run.name;
  }

  slider.addEventListener('input', () => {
    stop();
    setRow(Number(slider.value));
  });
  play.addEventListener('click', () => {
    if (playing) return stop();
    const d = current.data;
    const n = d.n;
    let i0 = Number(slider.value);
    if (i0 >= n - 1) i0 = 0;
    const t0 = performance.now();
    const duration = 8000 * (1 - i0 / Math.max(1, n - 1));  // the whole run plays in 8 s
    play.textContent = 'Pause';
    playing = {};
    const step = (now) => {
      // (a frame's timestamp can precede t0: clamp, or the row would be before the first)
      const f = Math.min(1, Math.max(0, (now - t0) / Math.max(1, duration)));
      setRow(Math.round(i0 + f * (n - 1 - i0)));
      if (f < 1 && playing) playing.raf = requestAnimationFrame(step);
      else stop();
    };
    playing.raf = requestAnimationFrame(step);
  });

  // A sweep folder (with the runs replayed from it) opens on the sweep's page.
  if (sweeps.length && runs.every((r) => r.summary.sweep)) selectSweep(0);
  else select(0);
  window.vservoReport = {
    runs: runs.map((r) => r.name),
    sweeps: sweeps.map((sw) => sw.name),
    select: (name) => select(runs.findIndex((r) => r.name === name)),
    selectSweep: (name) => selectSweep(sweeps.findIndex((sw) => sw.name === name)),
    setRow,
    plots: () => (sweepPage ? sweepPage.plots : current ? current.plots.plots : []),
  };
  document.body.dataset.ready = 'true';
}

main();
