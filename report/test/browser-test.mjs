// Browser test of the report: headless Chromium (Debian's /usr/bin/chromium) driven by
// playwright-core opens report.html from file:// and checks, for every run named (default: all):
//   - no console error, no page error, no request to anything but file:, data: or blob: URLs;
//   - the summary table lists every run;
//   - every plot canvas, the 3D canvas and the image-plane canvas draw something (non-blank
//     pixels: more than 1 % of the pixels differ from the canvas's background colour);
//   - moving the time slider (keyboard Home / End on the focused slider) changes the 3D view and
//     the image-plane view (their pixel hashes differ) and the plots' time cursor;
//   - every plot's tick labels as drawn (the canvas texts are recorded): a readable number at
//     every tick (no "Infinity", "NaN", "undefined", no empty label), strictly increasing, each
//     its tick's value, inside the plot, not overlapping each other; each axis title drawn once,
//     inside the canvas, its box clear of every tick label;
//   - the table names rows by result folder with the scenario beside them; no "0" standing for a
//     missing step count or condition number (planning: the AIBVS steps, rows per stage, a dash
//     where a quantity does not apply); a run that did not converge says why under its title;
//   - every sweep (--sweeps names those that must be there): its page shows the success rate, the
//     error statistics, one coloured row per grid point, the worst runs worst first with their
//     replay commands, plots that pass the axis checks; the first command, run, replays its run.
// Also checks the HTML statically: no http(s) URL other than XML namespace names.
//
//   node report/test/browser-test.mjs REPORT.html [--runs a,b] [--sweeps a,b] [--screenshots DIR]
// Exit status 0 when every check passes; prints one line per check and "N passed, N failed".
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { createRequire } from 'node:module';

const require = createRequire(import.meta.url);
const { chromium } = require('playwright-core');

const args = process.argv.slice(2);
const reportPath = args.find((a) => !a.startsWith('--') && !['--runs', '--screenshots', '--sweeps'].includes(args[args.indexOf(a) - 1]));
const opt = (name) => (args.includes(name) ? args[args.indexOf(name) + 1] : null);
if (!reportPath || !fs.existsSync(reportPath)) {
  console.error('usage: node browser-test.mjs REPORT.html [--runs a,b] [--sweeps a,b] [--screenshots DIR]');
  process.exit(2);
}
const shots = opt('--screenshots');
if (shots) fs.mkdirSync(shots, { recursive: true });

let passed = 0, failed = 0;
const check = (ok, what) => {
  if (ok) passed++;
  else failed++;
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`);
};

// ----------------------------------------------------------------------- static: no servers
const html = fs.readFileSync(reportPath, 'utf8');
const NAMESPACES = new Set(['http://www.w3.org/1999/xhtml', 'http://www.w3.org/2000/svg', 'http://www.w3.org/1999/xlink',
  'http://www.w3.org/XML/1998/namespace', 'http://www.w3.org/2000/xmlns/', 'http://www.w3.org/1998/Math/MathML']);
const urls = [...new Set(html.match(/https?:\/\/[^\s"'`)<>\\]+/g) || [])];
const outside = urls.filter((u) => !NAMESPACES.has(u));
check(outside.length === 0, `report.html holds no http(s) URL but XML namespace names${outside.length ? ': ' + outside.slice(0, 5).join(' ') : ''}`);

// ----------------------------------------------------------------------------- the browser
const userDataDir = fs.mkdtempSync(path.join(os.tmpdir(), 'vservo-chromium-'));
const t0 = Date.now();
const context = await chromium.launchPersistentContext(userDataDir, {
  executablePath: process.env.VSERVO_CHROMIUM || '/usr/bin/chromium',
  headless: true,
  viewport: { width: 1280, height: 900 },
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
    '--disable-background-networking', '--disable-component-update', '--disable-sync',
    '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
});
// Every text drawn into a canvas, with its bounding box in canvas pixels (the font, alignment,
// baseline and transform in force when it was drawn): uPlot draws the axis titles and tick labels
// into its canvas, so this is what the reader sees. A full-canvas clearRect starts a new frame.
await context.addInitScript(() => {
  const frames = new WeakMap();
  window.__vservoTexts = (canvas) => frames.get(canvas) || [];
  const P = CanvasRenderingContext2D.prototype;
  const clearRect = P.clearRect;
  P.clearRect = function (x, y, w, h) {
    if (x <= 0 && y <= 0 && w >= this.canvas.width && h >= this.canvas.height) frames.set(this.canvas, []);
    return clearRect.call(this, x, y, w, h);
  };
  const fillText = P.fillText;
  P.fillText = function (text, x, y, ...rest) {
    const m = this.measureText(text);
    const T = this.getTransform();
    const at = ([px, py]) => [T.a * px + T.c * py + T.e, T.b * px + T.d * py + T.f];
    const l = x - m.actualBoundingBoxLeft, r = x + m.actualBoundingBoxRight;
    const t = y - m.actualBoundingBoxAscent, b = y + m.actualBoundingBoxDescent;
    const c = [[l, t], [r, t], [l, b], [r, b]].map(at);
    const xs = c.map((p) => p[0]), ys = c.map((p) => p[1]);
    const list = frames.get(this.canvas) || [];
    list.push({ text: String(text), anchor: at([x, y]), box: [Math.min(...xs), Math.min(...ys), Math.max(...xs), Math.max(...ys)] });
    frames.set(this.canvas, list);
    return fillText.call(this, text, x, y, ...rest);
  };
});

// The axes of every uPlot plot on the page as drawn: per axis its title, the tick positions (canvas
// px) and the labels uPlot computed for them, and the texts drawn into the plot's canvas.
const drawnAxes = (page) => page.evaluate(() => (window.vservoReport.plots ? window.vservoReport.plots() : [null]).map((u) => (u === null ? null : {
  title: u.root.querySelector('.u-title')?.textContent || '',
  canvas: [u.ctx.canvas.width, u.ctx.canvas.height],
  bbox: [u.bbox.left, u.bbox.top, u.bbox.left + u.bbox.width, u.bbox.top + u.bbox.height],
  texts: window.__vservoTexts(u.ctx.canvas),
  axes: u.axes.filter((a) => a.show !== false).map((a) => ({
    label: a.label == null ? null : String(a.label),
    vertical: a.side % 2 === 1,
    splits: (a._splits || []).slice(),
    pos: (a._splits || []).map((v) => u.valToPos(v, a.scale, true)),
    values: (a._values || []).map((v) => (v === null || v === undefined ? null : String(v))),
  })),
})));

const overlap = (a, b) => a[0] < b[2] && b[0] < a[2] && a[1] < b[3] && b[1] < a[3];

/** Tick labels and axis titles of every plot: readable numbers, drawn where the ticks are, in
 * order, and no title on top of a label. Returns the number of plots checked. */
async function checkAxes(page, what) {
  const plots = await drawnAxes(page);
  if (plots.includes(null)) {
    check(false, `${what}: the report lists its plots (window.vservoReport.plots)`);
    return 0;
  }
  for (const p of plots) {
    const where = `${what}: plot '${p.title}'`;
    const problems = [];
    const labelBoxes = [];
    p.axes.forEach((a, k) => {
      const axis = a.label || `axis ${k}`;
      const inside = a.pos.every((x) => (a.vertical ? x >= p.bbox[1] - 1 && x <= p.bbox[3] + 1 : x >= p.bbox[0] - 1 && x <= p.bbox[2] + 1));
      if (!inside) problems.push(`${axis}: a tick outside the plot`);
      if (a.splits.length < 2) problems.push(`${axis}: ${a.splits.length} ticks`);
      const boxes = [];
      a.splits.forEach((v, i) => {
        const label = a.values[i];
        if (label === null || label === undefined || label.trim() === '') {
          problems.push(`${axis}: no label at the tick ${v}`);
          return;
        }
        if (/Infinity|NaN|undefined|null/.test(label)) problems.push(`${axis}: label '${label}'`);
        const drawn = p.texts.find((t) => t.text === label && Math.abs((a.vertical ? t.anchor[1] : t.anchor[0]) - a.pos[i]) < 1.5);
        if (!drawn) problems.push(`${axis}: label '${label}' not drawn at its tick`);
        else boxes.push(drawn.box);
      });
      const order = a.splits.map((v, i) => [v, Number(a.values[i])]).sort((x, y) => x[0] - y[0]);
      if (!order.every(([, n]) => Number.isFinite(n))) problems.push(`${axis}: labels that are not numbers: ${a.values.join(' ')}`);
      else if (!order.every(([, n], i) => i === 0 || n > order[i - 1][1])) problems.push(`${axis}: labels not strictly increasing: ${a.values.join(' ')}`);
      else {  // each label says its tick's value (to a thousandth of the distance to the next tick)
        const wrong = order.filter(([v, n], i) => {
          const gap = Math.min(...[order[i - 1], order[i + 1]].filter(Boolean).map(([w]) => Math.abs(w - v)));
          return Math.abs(n - v) > 1e-3 * gap;
        });
        if (wrong.length) problems.push(`${axis}: labels that are not their tick's value: ${wrong.map(([v, n]) => `${n} at ${v}`).join(', ')}`);
      }
      for (let i = 0; i < boxes.length; i++)
        for (let j = i + 1; j < boxes.length; j++)
          if (overlap(boxes[i], boxes[j])) problems.push(`${axis}: labels '${a.values[i]}' and '${a.values[j]}' overlap`);
      labelBoxes.push(...boxes);
    });
    p.axes.forEach((a) => {
      if (a.label === null) return;
      const drawn = p.texts.filter((t) => t.text === a.label);
      if (drawn.length !== 1) {
        problems.push(`title '${a.label}' drawn ${drawn.length} times`);
        return;
      }
      const box = drawn[0].box;
      if (box[0] < 0 || box[1] < 0 || box[2] > p.canvas[0] || box[3] > p.canvas[1]) problems.push(`title '${a.label}' cut by the canvas edge`);
      const hit = labelBoxes.find((b) => overlap(box, b));
      if (hit) problems.push(`title '${a.label}' overlaps a tick label`);
    });
    check(problems.length === 0, `${where}: tick labels and axis titles read right${problems.length ? ': ' + problems.slice(0, 4).join('; ') : ''}`);
  }
  return plots.length;
}

try {
  const page = context.pages()[0] || (await context.newPage());
  const errors = [];
  const requests = [];
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  page.on('pageerror', (e) => errors.push(`page error: ${e.message}`));
  page.on('request', (r) => { if (!/^(file|data|blob):/.test(r.url())) requests.push(r.url()); });
  await page.goto('file://' + path.resolve(reportPath));
  await page.waitForSelector('body[data-ready="true"]', { timeout: 20000 });
  const names = await page.evaluate(() => window.vservoReport.runs);
  const rows = await page.$$eval('#summary-table tbody tr', (trs) => trs.map((tr) => tr.dataset.run));
  check(rows.length > 0 && JSON.stringify(rows) === JSON.stringify(names), `summary table lists the ${names.length} runs`);
  const wanted = opt('--runs') ? opt('--runs').split(',') : names;
  const data = await page.evaluate(() => JSON.parse(document.getElementById('vservo-data').textContent));

  // The table: one row per result folder, the scenario beside it, no 0 that means "missing".
  // cells by column header (what the reader sees): run, scenario, ..., steps, stage rows, max cond, arm cond
  const cells = await page.$$eval('#summary-table', ([t]) => {
    const head = [...t.tHead.rows[0].cells].map((th) => th.textContent);
    return [...t.tBodies[0].rows].map((tr) => Object.fromEntries([...tr.cells].map((td, i) => [head[i], td.textContent])));
  });
  const first = await page.$$eval('#summary-table tbody tr', (trs) => trs.map((tr) => tr.cells[0].textContent));
  check(first.length === data.runs.length && first.every((t, k) => t === data.runs[k].name) && new Set(first).size === first.length,
    `the table names its ${first.length} rows by result folder: ${first.join(', ')}`);
  check(cells.every((c, k) => typeof c.scenario === 'string' && c.scenario.startsWith(data.runs[k].summary.scenario)),
    'each row shows its scenario beside its folder');
  const shared = data.runs.filter((r, k) => data.runs.some((q, j) => j !== k && q.summary.scenario === r.summary.scenario));
  if (shared.length) check(new Set(shared.map((r) => r.name)).size === shared.length, `runs of one scenario read as different rows (${shared.map((r) => r.name).join(', ')})`);
  cells.forEach((c, k) => {
    const r = data.runs[k], s = r.summary;
    const bad = [];
    for (const col of ['steps', 'max cond', 'arm cond']) if (c[col] === undefined || c[col].trim() === '0') bad.push(`${col} '${c[col]}'`);
    for (const col of ['max cond', 'arm cond']) if (!(c[col] === '-' || Number(c[col]) >= 1)) bad.push(`${col} '${c[col]}' (a condition number is >= 1)`);
    if (s.kind === 'planning') {
      const n = s.aibvs && s.aibvs.frames;
      if (c.steps !== (n > 0 ? String(n) : '-')) bad.push(`steps '${c.steps}' for ${n} AIBVS steps`);
      if (!(n > 0) && c['max cond'] !== '-') bad.push(`max cond '${c['max cond']}' without an AIBVS step`);
      const stages = (c['stage rows'] || '').split(' / ');
      if (stages.length !== 4 || !stages.every((x) => x === '-' || /^[1-9][0-9]*$/.test(x))) bad.push(`stage rows '${c['stage rows']}'`);
      else if ((stages[3] === '-') !== !(n > 0)) bad.push(`stage rows '${c['stage rows']}' and ${n} AIBVS steps disagree`);
    }
    check(bad.length === 0, `${r.name}: its row shows numbers the run has, or a dash${bad.length ? ': ' + bad.join('; ') : ''}`);
  });

  // Pixel statistics of a canvas (WebGL ones have preserveDrawingBuffer): the share of pixels
  // that differ from the most common colour, and a hash of all pixels.
  const PALETTE = ['#1f77b4', '#ff7f0e', '#2ca02c', '#d62728', '#9467bd', '#8c564b', '#e377c2', '#7f7f7f',
    '#bcbd22', '#17becf', '#aec7e8', '#ffbb78', '#98df8a', '#ff9896', '#c5b0d5', '#c49c94'].map((h) => [1, 3, 5].map((k) => parseInt(h.slice(k, k + 2), 16)));
  const stats = (selector) => page.$$eval(selector, (canvases, palette) => canvases.map((c) => {
    const t = document.createElement('canvas');
    t.width = c.width;
    t.height = c.height;
    const g = t.getContext('2d');
    g.drawImage(c, 0, 0);
    const d = g.getImageData(0, 0, t.width, t.height).data;
    const counts = new Map();
    let h = 2166136261;
    for (let i = 0; i < d.length; i += 4) {
      const v = (d[i] << 16) | (d[i + 1] << 8) | d[i + 2];
      counts.set(v, (counts.get(v) || 0) + 1);
      h = Math.imul(h ^ v, 16777619) >>> 0;
    }
    const top = Math.max(...counts.values());
    // pixels of a data series' colour (the plots' palette; the time cursor is magenta)
    let series = 0;
    for (let i = 0; i < d.length; i += 4) {
      if (palette.some((p) => Math.abs(d[i] - p[0]) + Math.abs(d[i + 1] - p[1]) + Math.abs(d[i + 2] - p[2]) < 40)) series++;
    }
    return { w: c.width, h: c.height, ink: 1 - top / (d.length / 4), colours: counts.size, series, hash: h };
  }), PALETTE);

  for (const name of wanted) {
    if (!names.includes(name)) {
      check(false, `${name}: in the report`);
      continue;
    }
    await page.selectOption('#run-select', String(names.indexOf(name)));
    await page.waitForFunction((n) => document.body.dataset.selected === n, name);
    const plots = await stats('#plots .uplot canvas');
    check(plots.length > 0, `${name}: ${plots.length} plots`);
    await checkAxes(page, name);
    // Why a run did not converge: right under its title, before the views.
    const run = data.runs[names.indexOf(name)];
    const why = await page.evaluate(() => {
      const r = document.getElementById('run-reason');
      const top = (e) => e.getBoundingClientRect().top + window.scrollY;
      return r && !r.hidden ? { text: r.textContent, top: top(r), title: top(document.getElementById('run-title')), views: top(document.getElementById('view3d')) } : null;
    });
    if (run.summary.status !== 'converged') {
      check(why && why.text.includes(run.summary.status) && why.top < why.views && why.top - why.title < 120,
        `${name}: the reason it did not converge is under its title${why ? ` ('${why.text.slice(0, 90)}...')` : ': none shown'}`);
    }
    const titles = await page.$$eval('#plots .uplot .u-title', (ts) => ts.map((t) => t.textContent));
    plots.forEach((s, k) => check(s.ink > 0.005 && s.series > 100,
      `${name}: plot '${titles[k]}' draws its data (${s.series} px of series colours, ${(100 * s.ink).toFixed(1)} % ink)`));
    const slider = page.locator('#time-slider');
    await slider.focus();
    await page.keyboard.press('Home');
    const [s3a] = await stats('#view3d canvas');
    const [ima] = await stats('#image-view canvas');
    const plotA = await stats('#plots .uplot canvas');
    check(s3a && s3a.ink > 0.005 && s3a.colours > 10, `${name}: the 3D canvas draws (${s3a ? (100 * s3a.ink).toFixed(1) : 0} % ink)`);
    check(ima && ima.ink > 0.005 && ima.colours > 5, `${name}: the image-plane canvas draws (${ima ? (100 * ima.ink).toFixed(1) : 0} % ink)`);
    if (shots) await page.screenshot({ path: path.join(shots, `${name}-start.png`), fullPage: false });
    await page.keyboard.press('End');
    const value = await slider.inputValue();
    const max = await slider.getAttribute('max');
    check(value === max && Number(max) > 0, `${name}: the slider moved to the last row (${value}/${max})`);
    const [s3b] = await stats('#view3d canvas');
    const [imb] = await stats('#image-view canvas');
    const plotB = await stats('#plots .uplot canvas');
    check(s3a && s3b && s3a.hash !== s3b.hash, `${name}: moving the slider changes the 3D view`);
    check(ima && imb && ima.hash !== imb.hash, `${name}: moving the slider changes the image-plane view`);
    check(plotA.length > 0 && plotA[0].hash !== plotB[0].hash, `${name}: moving the slider moves the plots' time cursor`);
    if (shots) {
      await page.screenshot({ path: path.join(shots, `${name}-end.png`), fullPage: false });
      await page.screenshot({ path: path.join(shots, `${name}-full.png`), fullPage: true });
    }
  }
  // Sweeps: each has a page with the aggregate, the outcome per grid point and the worst runs,
  // each with a command that replays it.
  const sweepNames = (data.sweeps || []).map((sw) => sw.name);
  (opt('--sweeps') ? opt('--sweeps').split(',') : []).forEach((n) => check(sweepNames.includes(n), `sweep ${n}: in the report`));
  for (const sw of data.sweeps || []) {
    if (!(await page.evaluate(() => typeof window.vservoReport.selectSweep === 'function'))) {
      check(false, `sweep ${sw.name}: the report shows sweeps (window.vservoReport.selectSweep)`);
      break;
    }
    await page.evaluate((n) => window.vservoReport.selectSweep(n), sw.name);
    await page.waitForFunction((n) => document.body.dataset.selected === `sweep:${n}`, sw.name);
    const pg = await page.evaluate(() => {
      const q = (sel) => [...document.querySelectorAll(sel)];
      return {
        visible: !document.getElementById('sweep').hidden && document.getElementById('run').hidden,
        text: document.getElementById('sweep').innerText,
        success: document.getElementById('sweep-success')?.textContent || '',
        metrics: q('#sweep-metrics tbody tr').length,
        points: q('#sweep-points tbody tr').map((tr) => ({ grid: tr.dataset.gridIndex, heat: tr.querySelector('td.heat')?.style.background || '', rate: tr.querySelector('td.heat')?.textContent })),
        worst: q('#sweep-worst tbody tr').map((tr) => ({ index: tr.dataset.index, status: tr.querySelector('td.status')?.textContent, command: tr.querySelector('code.command')?.textContent || '' })),
      };
    });
    const o = sw.overall;
    check(pg.visible && pg.success.includes(`${Number((100 * o.success_rate).toFixed(1))} %`) && pg.success.includes(`${o.converged} of ${o.valid}`),
      `sweep ${sw.name}: its page shows the success rate (${pg.success.slice(0, 80)})`);
    check(pg.metrics === sw.columns.metrics.length, `sweep ${sw.name}: error statistics of its ${pg.metrics} metrics`);
    check(pg.points.length === sw.aggregate.points.length && pg.points.every((p, k) => p.grid === String(k) && p.heat !== '' && /%|-/.test(p.rate)),
      `sweep ${sw.name}: one coloured row per grid point (${pg.points.map((p) => p.rate).join(', ')})`);
    check(!/NaN|undefined|Infinity|\[object/.test(pg.text), `sweep ${sw.name}: no NaN, undefined or Infinity on the page`);
    const first = pg.worst[0];
    check(pg.worst.length > 0 && pg.worst.every((w) => w.command.includes(` --replay ${w.index} `)) && first.status !== 'converged',
      `sweep ${sw.name}: ${pg.worst.length} worst runs, worst first (${first ? first.status : '-'}), each with its replay command`);
    await checkAxes(page, `sweep ${sw.name}`);
    if (first) {  // what the page shows is what replays the run
      const { execSync } = await import('node:child_process');
      const out = first.command.match(/--out (\S+)$/);
      let rc = 0;
      try { execSync(first.command, { stdio: 'pipe' }); } catch (e) { rc = e.status; }
      const summary = out && fs.existsSync(path.join(out[1], 'summary.json')) ? JSON.parse(fs.readFileSync(path.join(out[1], 'summary.json'), 'utf8')) : null;
      check(rc <= 1 && summary && summary.sweep.index === Number(first.index) && summary.sweep.spec_hash === sw.sweep.spec_hash && summary.status === first.status,
        `sweep ${sw.name}: the page's command replays run ${first.index} (exit ${rc}, ${summary ? summary.status : 'no summary.json'})`);
    }
    if (shots) await page.screenshot({ path: path.join(shots, `sweep-${sw.name}.png`), fullPage: true });
  }
  if (data.runs.length) await page.evaluate((n) => window.vservoReport.select(n), data.runs[data.runs.length - 1].name);
  await page.locator('#time-slider').focus();

  // Play runs the animation: the slider advances by itself.
  await page.keyboard.press('Home');
  await page.click('#play');
  await page.waitForTimeout(600);
  const playedTo = Number(await page.locator('#time-slider').inputValue());
  await page.click('#play');
  check(playedTo > 0, `play advances the time slider (row ${playedTo} after 0.6 s)`);
  check(errors.length === 0, `no console errors${errors.length ? ': ' + errors.slice(0, 5).join(' | ') : ''}`);
  check(requests.length === 0, `no request to a server${requests.length ? ': ' + requests.slice(0, 5).join(' ') : ''}`);
} finally {
  await context.close();
  fs.rmSync(userDataDir, { recursive: true, force: true });
}
console.log(`browser test: ${((Date.now() - t0) / 1000).toFixed(1)} s`);
console.log(`${passed} passed, ${failed} failed`);
process.exit(failed === 0 ? 0 : 1);
