// Test helper bundled by page.test.mjs: three.js's GLTFLoader on a .glb handed over as base64.
import * as THREE from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { MeshoptDecoder } from 'three/examples/jsm/libs/meshopt_decoder.module.js';

window.loadGlb = async (base64) => {
  const s = atob(base64);
  const bytes = new Uint8Array(s.length);
  for (let i = 0; i < s.length; i++) bytes[i] = s.charCodeAt(i);
  const loader = new GLTFLoader();
  loader.setMeshoptDecoder(MeshoptDecoder);
  const gltf = await loader.parseAsync(bytes.buffer, '');
  const r = { skinnedMeshes: 0, bones: 0, meshes: 0, morphTargets: 0, vertices: 0, animations: gltf.animations.length, duration: 0 };
  gltf.scene.traverse((o) => {
    if (o.isSkinnedMesh) { r.skinnedMeshes++; r.bones = Math.max(r.bones, o.skeleton.bones.length); }
    if (o.isMesh) {
      r.meshes++;
      if (o.name === 'skin' || o.parent?.name === 'skin') {
        r.vertices = o.geometry.attributes.position.count;
        r.morphTargets = Math.max(r.morphTargets, o.morphTargetInfluences?.length ?? 0);
      }
    }
  });
  if (gltf.animations[0]) r.duration = gltf.animations[0].duration;
  // Play it: the skin must move (skinning or morphing) between the start and the middle.
  const mixer = new THREE.AnimationMixer(gltf.scene);
  const action = mixer.clipAction(gltf.animations[0]);
  action.play();
  const foot = gltf.scene.getObjectByName('calcn_r');  // the right heel: it swings through the stride
  const at = (t) => { action.time = t; mixer.update(0); gltf.scene.updateMatrixWorld(true); return foot.getWorldPosition(new THREE.Vector3()); };
  const a = at(0.2), b = at(0.8);
  r.footMoved = a.distanceTo(b);
  return r;
};
window.loaderReady = true;
