// Builds the page template: src/main.js with three.js bundled by esbuild into one script,
// inlined with src/style.css into src/page.html -> dist/osimskin-page.html (or --out FILE).
// `osimskin export ... -o page.html` fills in the title and the glb (see
// src/osimskin/export/web_page.hpp); nothing is fetched at view time.
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import * as esbuild from 'esbuild';

const here = path.dirname(fileURLToPath(import.meta.url));
const outArg = process.argv.indexOf('--out');
const out = outArg > 0 ? path.resolve(process.argv[outArg + 1]) : path.join(here, 'dist', 'osimskin-page.html');

const result = await esbuild.build({
  entryPoints: [path.join(here, 'src', 'main.js')],
  bundle: true,
  format: 'iife',
  minify: true,
  target: ['es2020'],
  write: false,
  legalComments: 'none',
  logLevel: 'warning',
});
// Inlined into <script>: a literal "</script" inside would end it early.
const script = result.outputFiles[0].text.replace(/<\/script/gi, '<\\/script');
const style = fs.readFileSync(path.join(here, 'src', 'style.css'), 'utf8');
let page = fs.readFileSync(path.join(here, 'src', 'page.html'), 'utf8');
page = page.replace('/*@@STYLE@@*/', () => style).replace('/*@@SCRIPT@@*/', () => script);
for (const p of ['@@OSIMSKIN_TITLE@@', '@@OSIMSKIN_GLB_BASE64@@']) {
  if (page.split(p).length !== 2) throw new Error(`the template must hold ${p} exactly once`);
}
fs.mkdirSync(path.dirname(out), { recursive: true });
const tmp = `${out}.tmp-${process.pid}`;
fs.writeFileSync(tmp, page);
fs.renameSync(tmp, out);
console.log(`wrote ${out} (${(page.length / 1024).toFixed(0)} KiB)`);
