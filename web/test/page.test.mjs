// End-to-end tests of the exported glTF files and the web page, in headless Chromium
// (Debian's /usr/bin/chromium driven by playwright-core). Needs the built CLI and page template:
// run through scripts/web-test.sh, or set OSIMSKIN_CLI, OSIMSKIN_WEB_PAGE and OSIMSKIN_DATA.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import * as esbuild from 'esbuild';
import { chromium } from 'playwright-core';
import { validateFile } from '../tools/validate.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));
const repo = path.resolve(here, '..', '..');
const firstExisting = (...c) => c.find((p) => p && fs.existsSync(p));
const cli = firstExisting(process.env.OSIMSKIN_CLI, path.join(repo, 'build', 'osimskin'), path.join(repo, 'build-export', 'osimskin'));
const template = firstExisting(process.env.OSIMSKIN_WEB_PAGE, path.join(here, '..', 'dist', 'osimskin-page.html'));
const data = process.env.OSIMSKIN_DATA || path.join(repo, '..', 'shared', 'data');
const tut = path.join(data, 'opensim-models', 'Tutorials', 'Estimating_Joint_Reaction_Loads');
const model = path.join(tut, 'subject01_simbody_adjusted_StaticOp.osim');
const motion = path.join(tut, 'subject01_walk1_Kinematics.sto');
const act = path.join(tut, 'OutputReference', 'ResultsStaticOptimization', 'subject01_StaticOptimization_activation.sto');
const shots = process.env.OSIMSKIN_SHOTS || path.join(os.tmpdir(), 'osimskin-web-shots');
const out = fs.mkdtempSync(path.join(os.tmpdir(), 'osimskin-web-test-'));
const files = {};
let browser;

function exportTo(name, ...args) {
  const file = path.join(out, name);
  const summary = JSON.parse(execFileSync(cli, ['--json', 'export', model, motion, '--activations', act, '--bones', '--muscle-lines',
    '--page-template', template, ...args, '-o', file], { encoding: 'utf8', maxBuffer: 1 << 24 }));
  files[name] = { file, summary };
  return file;
}

before(async () => {
  assert.ok(cli, 'the osimskin CLI is not built (set OSIMSKIN_CLI)');
  assert.ok(template, 'the page template is not built (npm run build, or set OSIMSKIN_WEB_PAGE)');
  exportTo('skinned.glb', '--gltf', 'skinned');
  exportTo('baked.glb', '--gltf', 'baked', '--deform', 'dqs');
  exportTo('skinned.gltf', '--gltf', 'skinned');
  exportTo('page.html');
  exportTo('page-skinned.html', '--gltf', 'skinned');
  browser = await chromium.launch({
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
  });
});

after(async () => {
  await browser?.close();
  fs.rmSync(out, { recursive: true, force: true });
});

test('every exported form passes the Khronos glTF validator with no errors', async () => {
  for (const [name, { file }] of Object.entries(files)) {
    const r = await validateFile(file);
    const errors = r.issues.messages.filter((m) => m.severity === 0).map((m) => `${m.code} ${m.pointer}: ${m.message}`);
    assert.equal(r.issues.numErrors, 0, `${name}:\n${errors.slice(0, 10).join('\n')}`);
  }
});

test('the demo baked file stays under 10 MB', () => {
  for (const name of ['baked.glb', 'page.html']) assert.ok(fs.statSync(files[name].file).size < 10e6, name);
});

async function openPage(file, viewport = { width: 960, height: 720 }) {
  const page = await browser.newPage({ viewport });
  const problems = [];
  page.on('console', (m) => { if (m.type() === 'error') problems.push(m.text()); });
  page.on('pageerror', (e) => problems.push(e.message));
  const t0 = Date.now();
  await page.goto(`file://${file}`);
  await page.waitForFunction(() => window.osimskin && (window.osimskin.ready || window.osimskin.error), null, { timeout: 90000 });
  const error = await page.evaluate(() => window.osimskin.error);
  assert.equal(error, null);
  return { page, problems, loadMs: Date.now() - t0 };
}

// Pixels of the 3D view (the WebGL canvas keeps its drawing buffer), as RGBA bytes.
const grab = (page) => page.evaluate(() => {
  const src = document.querySelector('#view canvas');
  const c = document.createElement('canvas');
  c.width = src.width; c.height = src.height;
  const g = c.getContext('2d');
  g.drawImage(src, 0, 0);
  const d = g.getImageData(0, 0, c.width, c.height).data, out = [];
  for (let y = 0; y < c.height; y += 2) for (let x = 0; x < c.width; x += 2) { const i = 4 * (y * c.width + x); out.push(d[i], d[i + 1], d[i + 2], 255); }
  return out;  // every other pixel in each direction: a quarter of the data to hand over
});

function differing(a, b) {
  let n = 0;
  for (let i = 0; i < a.length; i += 4) if (Math.abs(a[i] - b[i]) + Math.abs(a[i + 1] - b[i + 1]) + Math.abs(a[i + 2] - b[i + 2]) > 24) n++;
  return n;
}

// Pixels far from the background (0xe9ecef) and from the grid greys: the skin.
function skinPixels(px) {
  let n = 0;
  for (let i = 0; i < px.length; i += 4) {
    const r = px[i], g = px[i + 1], b = px[i + 2];
    if (r - b > 30) n++;  // skin tones and the activity ramp are red-heavy; background and grid are grey
  }
  return n;
}

for (const name of ['page.html', 'page-skinned.html']) {
  test(`${name}: loads without console errors, plays, changes frame, shows the skin, colours by activation`, async () => {
    const { page, problems, loadMs } = await openPage(files[name].file);
    const s = await page.evaluate(() => ({ frames: window.osimskin.frames, duration: window.osimskin.duration, firstFrameMs: window.osimskin.firstFrameMs }));
    console.log(`${name}: ${(fs.statSync(files[name].file).size / 1e6).toFixed(2)} MB, loaded in ${loadMs} ms, first frame ${Math.round(s.firstFrameMs)} ms after the script started`);
    assert.equal(s.frames, files[name].summary.samples);
    assert.ok(Math.abs(s.duration - files[name].summary.duration) < 1e-3);
    // Shows the skin.
    const still = await grab(page);
    assert.ok(skinPixels(still) > 1500, `the view looks blank (${skinPixels(still)} skin pixels)`);
    // Plays and changes frame.
    const f0 = await page.evaluate(() => window.osimskin.frameIndex());
    await page.click('#play');
    await page.waitForFunction(() => window.osimskin.frameIndex() >= 3, null, { timeout: 30000 });
    await page.click('#play');
    const moved = await grab(page);
    assert.ok(differing(still, moved) > 150, 'playing did not change the picture');
    const f1 = await page.evaluate(() => window.osimskin.frameIndex());
    assert.notEqual(f0, f1);
    await page.click('#step-fwd');
    assert.equal(await page.evaluate(() => window.osimskin.frameIndex()), f1 + 1);
    // The lit area follows one muscle's activation (the right soleus, the biggest on the shank).
    await page.evaluate(() => { window.osimskin.setTime(0.3); window.osimskin.camera(true); });
    await page.evaluate(() => window.osimskin.setOverride('soleus_r', 0));
    const off = await grab(page);
    await page.evaluate(() => window.osimskin.setOverride('soleus_r', 1));
    const on = await grab(page);
    await page.evaluate(() => window.osimskin.setOverride('soleus_r', null));
    const changed = differing(off, on);
    assert.ok(changed > 80, `soleus_r 0 -> 1 changed only ${changed} pixels`);
    // Hover lists the muscles colouring a vertex of the shank.
    const probe = await page.evaluate(() => window.osimskin.describeVertex(0));
    assert.ok(Array.isArray(probe));
    assert.deepEqual(problems, []);
    await page.close();
  });
}

test('screenshots of a stance and a swing frame, on a desktop and a phone screen', async () => {
  fs.mkdirSync(shots, { recursive: true });
  for (const [vp, tag] of [[{ width: 1000, height: 760 }, ''], [{ width: 390, height: 760 }, '-phone']]) {
    const { page, problems } = await openPage(files['page.html'].file, vp);
    for (const [label, t] of [['stance', 0.8], ['swing', 1.3]]) {
      for (const side of [false, true]) {
        await page.evaluate(([tt, sd]) => { const o = window.osimskin; o.setTime(tt - o.timeOffset); o.camera(sd); o.setTime(tt - o.timeOffset); }, [t, side]);
        if (tag && side) continue;
        await page.screenshot({ path: path.join(shots, `${label}-${side ? 'side' : 'front'}${tag}.png`) });
      }
    }
    if (!tag) {  // the skeleton, muscle lines and markers toggled on, with a hover list
      for (const id of ['#show-skeleton', '#show-lines', '#show-markers']) await page.click(id);
      await page.evaluate(() => { const o = window.osimskin; o.setTime(0.8 - o.timeOffset); o.camera(true); });
      await page.mouse.move(vp.width / 2 + 5, vp.height * 0.62);
      await page.waitForTimeout(300);
      await page.screenshot({ path: path.join(shots, 'stance-side-overlays.png') });
    }
    assert.deepEqual(problems, []);
    await page.close();
  }
});

test('three.js GLTFLoader loads and plays the .glb files', async () => {
  const bundle = await esbuild.build({ entryPoints: [path.join(here, 'helpers', 'loader-entry.js')], bundle: true, format: 'iife', write: false, logLevel: 'warning' });
  const page = await browser.newPage();
  const problems = [];
  page.on('pageerror', (e) => problems.push(e.message));
  page.on('console', (m) => { if (m.type() === 'error') problems.push(m.text()); });
  await page.setContent('<!doctype html><html><body></body></html>');
  await page.addScriptTag({ content: bundle.outputFiles[0].text });
  for (const name of ['skinned.glb', 'baked.glb']) {
    const { summary } = files[name];
    const r = await page.evaluate((b64) => window.loadGlb(b64), fs.readFileSync(files[name].file).toString('base64'));
    assert.equal(r.animations, 1, name);
    assert.ok(Math.abs(r.duration - summary.duration) < 1e-3, `${name}: duration ${r.duration} vs ${summary.duration}`);
    assert.equal(r.vertices, summary.vertices, name);
    assert.ok(r.footMoved > 0.1, `${name}: the right heel did not move (${r.footMoved} m)`);
    if (name === 'skinned.glb') {
      assert.ok(r.skinnedMeshes >= 1);
      assert.equal(r.bones, summary.bodies);
    } else {
      assert.equal(r.morphTargets, summary.samples);
    }
  }
  assert.deepEqual(problems, []);
  await page.close();
});
