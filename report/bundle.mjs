// Bundles the report's browser code with its npm dependencies (three, uplot) into one IIFE
// script and one style sheet:  node bundle.mjs OUT_DIR  ->  OUT_DIR/vservo-report.{js,css}
// Both are written atomically (temporary file + rename).
import * as esbuild from 'esbuild';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const out = process.argv[2];
if (!out) {
  console.error('usage: node bundle.mjs OUT_DIR');
  process.exit(2);
}
fs.mkdirSync(out, { recursive: true });

function writeAtomically(file, text) {
  const tmp = `${file}.${process.pid}.tmp`;
  fs.writeFileSync(tmp, text);
  fs.renameSync(tmp, file);
}

const result = await esbuild.build({
  entryPoints: [path.join(here, 'src', 'main.js')],
  bundle: true,
  minify: true,
  format: 'iife',
  target: ['es2020'],
  charset: 'utf8',
  legalComments: 'eof',
  write: false,
  logLevel: 'warning',
});
writeAtomically(path.join(out, 'vservo-report.js'), result.outputFiles[0].text);
const css = [
  fs.readFileSync(path.join(here, 'node_modules', 'uplot', 'dist', 'uPlot.min.css'), 'utf8'),
  fs.readFileSync(path.join(here, 'src', 'style.css'), 'utf8'),
].join('\n');
writeAtomically(path.join(out, 'vservo-report.css'), css);
const kib = (n) => `${Math.round(n / 1024)} KiB`;
console.log(`report bundle: ${kib(result.outputFiles[0].text.length)} js, ${kib(css.length)} css -> ${out}`);
