import * as THREE from 'three';
import { arrange, framingPose, VIEW_DIRECTIONS } from '../src/viewer/layout.js';

/* Shared by the framing and unit-fit tests (not a test file itself). */

/** Projected height (px) and centre x (px) of each take's standing box, as the viewer would draw them. */
export function framed(bounds, layout, view, { width = 1248, height = 554, fov = 40 } = {}) {
  const offsets = arrange(bounds, layout);
  const box = { min: [Infinity, Infinity, Infinity], max: [-Infinity, -Infinity, -Infinity] };
  bounds.forEach((b, i) => {
    for (let k = 0; k < 3; k += 1) {
      box.min[k] = Math.min(box.min[k], b.min[k] + offsets[i][k]);
      box.max[k] = Math.max(box.max[k], b.max[k] + offsets[i][k]);
    }
  });
  const pose = framingPose(box, { height: Math.max(...bounds.map((b) => b.height)), fov, aspect: width / height, direction: VIEW_DIRECTIONS[view], symmetricX: layout === 'pair' });
  const camera = new THREE.PerspectiveCamera(fov, width / height, 0.01, 1000);
  camera.position.set(...pose.position);
  camera.lookAt(new THREE.Vector3(...pose.target));
  camera.updateMatrixWorld();
  return bounds.map((b, i) => {
    const cx = (b.min[0] + b.max[0]) / 2 + offsets[i][0];
    const cz = (b.min[2] + b.max[2]) / 2 + offsets[i][2];
    const foot = new THREE.Vector3(cx, b.min[1], cz).project(camera);
    const head = new THREE.Vector3(cx, b.min[1] + b.height, cz).project(camera);
    return { height: ((head.y - foot.y) / 2) * height, x: ((foot.x + 1) / 2) * width };
  });
}
