// Prints where the bytes of a .glb go (per mesh attribute / animation / extension), for tuning.
import fs from 'node:fs';
const b = fs.readFileSync(process.argv[2]);
const jl = b.readUInt32LE(12);
const j = JSON.parse(b.subarray(20, 20 + jl).toString());
const viewBytes = (v) => { const bv = j.bufferViews[v]; return bv.extensions?.EXT_meshopt_compression?.byteLength ?? bv.byteLength; };
const seen = new Set(); const sum = {};
const add = (k, acc) => { if (acc === undefined) return; const a = j.accessors[acc]; const vs = [a.bufferView, a.sparse?.indices.bufferView, a.sparse?.values.bufferView].filter((x) => x !== undefined); for (const v of vs) { if (seen.has(v)) continue; seen.add(v); sum[k] = (sum[k] ?? 0) + viewBytes(v); } };
j.meshes.forEach((m, mi) => m.primitives.forEach((p) => { for (const [n, a] of Object.entries(p.attributes)) add(`${mi < 2 ? m.name : 'bones/markers'}.${n}`, a); add(`${mi < 2 ? m.name : 'bones/markers'}.indices`, p.indices); (p.targets ?? []).forEach((t) => { for (const [n, a] of Object.entries(t)) add(`${m.name}.targets.${n}`, a); }); }));
(j.animations ?? []).forEach((an) => an.samplers.forEach((s) => { add('animation', s.input); add('animation', s.output); }));
const ext = j.extensions?.OSIMSKIN_muscle_activity; if (ext) { add('ext.activations', ext.activations); for (const a of Object.values(ext.influence)) add('ext.influence', a); add('ext.ramp', ext.colour.ramp); }
console.log(`total ${b.length} bytes, JSON ${jl}`); for (const [k, v] of Object.entries(sum).sort((x, y) => y[1] - x[1])) console.log(`${(v / 1e6).toFixed(3)} MB  ${k}`);
