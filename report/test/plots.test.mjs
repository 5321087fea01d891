// Unit tests of the plots' axis ticks and labels (report/src/plots.js), run with `node --test`
// (CTest report_js_plots). The browser test checks the same on every plot as drawn.
import test from 'node:test';
import assert from 'node:assert/strict';
import { logTicks, logLabels, linearLabels } from '../src/plots.js';

test('log ticks are decades inside the range, at most about six, the top one kept', () => {
  // the shipped i4r_paper_noise02 per-edge error: smallest value 8e-12, uPlot's range [8e-12, 1]
  const t = logTicks(8e-12, 1);
  assert.ok(t.length >= 3 && t.length <= 7, String(t));
  assert.ok(t.every((v) => v >= 8e-12 && v <= 1), String(t));
  assert.equal(t[t.length - 1], 1);
  t.forEach((v) => assert.equal(Math.log10(v), Math.round(Math.log10(v))));
  assert.deepEqual(logTicks(1e-3, 10), [1e-3, 1e-2, 0.1, 1, 10]);
});

test('a log range of less than three decades gets 1-2-5 ticks', () => {
  assert.deepEqual(logTicks(0.2, 1), [0.2, 0.5, 1]);
  assert.deepEqual(logTicks(3, 40), [5, 10, 20]);
});

test('a log axis without positive data has no ticks (not NaN ones)', () => {
  assert.deepEqual(logTicks(0, 1), []);
  assert.deepEqual(logTicks(NaN, NaN), []);
  assert.deepEqual(logTicks(1, 1), []);
});

test('log labels are the tick values, without Infinity', () => {
  const labels = logLabels([1e-12, 1e-4, 0.01, 0.2, 5, 1000, 1e5, 2e-7]);
  assert.deepEqual(labels, ['1e-12', '1e-4', '0.01', '0.2', '5', '1000', '1e5', '2e-7']);
  labels.forEach((l, i) => assert.equal(Number(l), [1e-12, 1e-4, 0.01, 0.2, 5, 1000, 1e5, 2e-7][i]));
});

test('linear labels write the tick values exactly (0.25 is not rounded to 0.3), never -0', () => {
  assert.deepEqual(linearLabels([-1, -0.75, -0.5, -0.25, 0], 0.25), ['-1', '-0.75', '-0.5', '-0.25', '0']);
  assert.deepEqual(linearLabels([-2e-17, 0.5, 1], 0.5), ['0', '0.5', '1']);
  assert.deepEqual(linearLabels([0, 2e-6, 4e-6], 2e-6), ['0', '2e-6', '4e-6']);
  assert.deepEqual(linearLabels([100000, 150000, 200000], 50000), ['1e5', '1.5e5', '2e5']);
  assert.deepEqual(linearLabels([0, 2, 4, 6], 2), ['0', '2', '4', '6']);
});

test('close ticks of a nearly constant series keep distinct labels', () => {
  const splits = [0.600001, 0.600002, 0.600003];
  const labels = linearLabels(splits, 1e-6);
  assert.equal(new Set(labels).size, 3, String(labels));
  labels.forEach((l, i) => assert.ok(Math.abs(Number(l) - splits[i]) < 1e-9, l));
});
