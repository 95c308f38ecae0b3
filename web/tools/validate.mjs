// Validates glTF files with the Khronos glTF validator; prints a summary per file (JSON with
// --json) and exits 1 when any file has an error. Usage: node tools/validate.mjs FILE.glb|.gltf|.html ...
// An .html page from `osimskin export` is checked by validating the .glb embedded in it.
import fs from 'node:fs';
import path from 'node:path';
import validator from 'gltf-validator';

export function glbFromHtml(text) {
  const m = text.match(/<script id="osimskin-glb" type="application\/octet-stream">([A-Za-z0-9+/=\s]*)<\/script>/);
  if (!m) throw new Error('no embedded glb in the page');
  return new Uint8Array(Buffer.from(m[1], 'base64'));
}

export async function validateFile(file) {
  let bytes = new Uint8Array(fs.readFileSync(file));
  let name = path.basename(file);
  if (file.endsWith('.html')) {
    bytes = glbFromHtml(Buffer.from(bytes).toString('utf8'));
    name += '.glb';
  }
  return validator.validateBytes(bytes, {
    uri: name,
    maxIssues: 200,
    externalResourceFunction: () => Promise.reject(new Error('no external resources')),
  });
}

if (import.meta.url === `file://${process.argv[1]}`) {
  const files = process.argv.slice(2).filter((a) => !a.startsWith('--'));
  const json = process.argv.includes('--json');
  let failed = false;
  const out = [];
  for (const f of files) {
    const r = await validateFile(f);
    const s = r.issues;
    failed ||= s.numErrors > 0;
    if (json) {
      out.push({ file: f, errors: s.numErrors, warnings: s.numWarnings, infos: s.numInfos, hints: s.numHints, messages: s.messages });
    } else {
      console.log(`${f}: ${s.numErrors} errors, ${s.numWarnings} warnings, ${s.numInfos} infos, ${s.numHints} hints`);
      for (const m of s.messages.slice(0, 30)) console.log(`  [${['error', 'warning', 'info', 'hint'][m.severity]}] ${m.code} ${m.pointer ?? ''}: ${m.message}`);
    }
  }
  if (json) console.log(JSON.stringify(out, null, 1));
  process.exit(failed ? 1 : 0);
}
