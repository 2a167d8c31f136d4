// Checks a GLB file the way a consumer would: the Khronos glTF-Validator's report, then
// three.js's GLTFLoader (no DOM needed for a GLB with an embedded buffer and no textures).
// Usage: node frontend/test/node/gltf_check.js FILE.glb  -> one JSON object on stdout.
// tests/backend/test_export_gltf.py runs it and reads the JSON.
import { readFileSync } from 'node:fs';
import validator from 'gltf-validator';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';

const path = process.argv[2];
if (!path) {
  console.error('usage: node gltf_check.js FILE.glb');
  process.exit(2);
}
const bytes = readFileSync(path);

const report = await validator.validateBytes(new Uint8Array(bytes), { maxIssues: 50 });
const issues = report.issues;

const buffer = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
const gltf = await new Promise((resolve, reject) => new GLTFLoader().parse(buffer, '', resolve, reject));

const skinned = [];
gltf.scene.traverse((obj) => {
  if (obj.isSkinnedMesh) {
    const position = obj.geometry.getAttribute('position');
    skinned.push({ name: obj.name, bones: obj.skeleton.bones.map((b) => b.name), vertices: position.count });
  }
});

console.log(
  JSON.stringify({
    validator: {
      errors: issues.numErrors,
      warnings: issues.numWarnings,
      infos: issues.numInfos,
      messages: issues.messages.map((m) => `${m.severity} ${m.code} ${m.pointer ?? ''}: ${m.message}`),
    },
    three: {
      skinned,
      animations: gltf.animations.map((clip) => ({
        name: clip.name,
        duration: clip.duration,
        tracks: clip.tracks.map((t) => ({ name: t.name, keys: t.times.length, values: t.values.length })),
      })),
    },
  }),
);
