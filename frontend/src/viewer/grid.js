import * as THREE from 'three';

/**
 * Floor grid as short per-cell segments with vertex alpha fading towards the rim.
 * GridHelper draws each line as one long segment; lines that pass behind the camera are
 * dropped by some rasterisers (SwiftShader in headless Chromium), which left holes in the
 * floor. Per-cell segments only lose the piece under the camera.
 */
export function buildGrid({ cell, divisions, majorEvery = 5 }) {
  const half = (divisions * cell) / 2;
  const n = divisions;
  const positions = [];
  const colors = [];
  const minor = new THREE.Color(0x2e343f);
  const major = new THREE.Color(0x464e5c);
  const fadeStart = half * 0.55;

  const alpha = (x, z) => {
    const r = Math.hypot(x, z);
    if (r <= fadeStart) return 1;
    const u = Math.min((r - fadeStart) / (half - fadeStart), 1);
    return 1 - u * u * (3 - 2 * u);
  };
  const push = (x0, z0, x1, z1, c) => {
    positions.push(x0, 0, z0, x1, 0, z1);
    colors.push(c.r, c.g, c.b, alpha(x0, z0), c.r, c.g, c.b, alpha(x1, z1));
  };

  for (let i = 0; i <= n; i += 1) {
    const k = i - n / 2;
    const v = k * cell;
    const isMajor = k % majorEvery === 0;
    for (let j = 0; j < n; j += 1) {
      const a = -half + j * cell;
      const b = a + cell;
      push(a, v, b, v, isMajor ? major : minor);
      push(v, a, v, b, isMajor ? major : minor);
    }
  }
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.Float32BufferAttribute(positions, 3));
  geometry.setAttribute('color', new THREE.Float32BufferAttribute(colors, 4));
  const material = new THREE.LineBasicMaterial({ vertexColors: true, transparent: true, depthWrite: false });
  const grid = new THREE.LineSegments(geometry, material);
  grid.name = 'grid';
  grid.renderOrder = -2;
  return grid;
}

/** Major line spacing in cells: 1 m lines on a 0.5 m or 0.2 m grid, 5 cells otherwise. */
export function majorEveryFor(cell) {
  const mantissa = Math.round(cell / 10 ** Math.floor(Math.log10(cell)));
  return mantissa === 5 ? 2 : 5;
}
