/**
 * Analysis overlays as plain arrays (no three.js): fading joint trails, a joint's local axes,
 * foot contacts (the engine's rule, motionlab/contact.py, on the positions the browser has)
 * and per-joint speed / angle curves. Positions are T*P*3 in viewer space, y up.
 */

// The engine's contact rule (motionlab/contact.py): an ankle within 0.08 leg lengths of the
// take's floor and slower than 0.3 leg lengths per second; runs and gaps under 0.1 s dropped.
export const CONTACT_HEIGHT = 0.08;
export const CONTACT_SPEED = 0.3;
export const CONTACT_MIN_SECONDS = 0.1;

/**
 * Frames a trail spans at `frame`: the last `seconds` (never before the first frame).
 * @returns {{start: number, end: number}} inclusive
 */
export function trailWindow(frame, fps, seconds, frames) {
  const end = Math.min(Math.max(Math.round(frame), 0), Math.max(frames - 1, 0));
  const span = Math.max(Math.round(Math.max(seconds, 0) * fps), 0);
  return { start: Math.max(end - span, 0), end };
}

/**
 * Fill a trail: `xyz` gets the joint's positions from start to end (missing samples repeat
 * the last present one), `alpha` fades from 0 (oldest) to 1 (now).
 * @param {Float32Array} xyz at least 3 * (end - start + 1)
 * @param {Float32Array} alpha at least end - start + 1
 * @returns {number} vertices written (0 when the joint is never present)
 */
export function fillTrail(positions, points, joint, { start, end }, xyz, alpha) {
  const n = end - start + 1;
  if (n <= 0) return 0;
  let last = null;
  let written = 0;
  for (let f = start; f <= end; f += 1) {
    const i = (f * points + joint) * 3;
    const x = positions[i];
    const y = positions[i + 1];
    const z = positions[i + 2];
    if (Number.isFinite(x) && Number.isFinite(y) && Number.isFinite(z)) last = [x, y, z];
    if (!last) continue;
    xyz[written * 3] = last[0];
    xyz[written * 3 + 1] = last[1];
    xyz[written * 3 + 2] = last[2];
    alpha[written] = n > 1 ? (f - start) / (n - 1) : 1;
    written += 1;
  }
  return written;
}

const sub = (positions, points, f, a, b) => {
  const ia = (f * points + a) * 3;
  const ib = (f * points + b) * 3;
  return [positions[ib] - positions[ia], positions[ib + 1] - positions[ia + 1], positions[ib + 2] - positions[ia + 2]];
};
const norm = (v) => Math.hypot(v[0], v[1], v[2]);
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const scale = (v, k) => [v[0] * k, v[1] * k, v[2] * k];

/**
 * A joint's local axes at frame f, from the positions (the frames carry no rotations): y
 * along the bone to its child (or on from its parent for an end site), x normal to the plane
 * of the parent and child bones (the hinge axis of an elbow or knee), z = x × y.
 * @returns {number[][]|null} [x, y, z] unit vectors, or null when the joint has no bone
 */
export function jointAxes(positions, points, f, joint, parent, child) {
  let y = null;
  if (child >= 0) y = sub(positions, points, f, joint, child);
  else if (parent >= 0) y = sub(positions, points, f, parent, joint);
  if (!y || !(norm(y) > 1e-9)) return null;
  y = scale(y, 1 / norm(y));
  let ref = parent >= 0 && child >= 0 ? sub(positions, points, f, parent, joint) : [0, 0, 1];
  let x = cross(ref, y);
  if (!(norm(x) > 1e-6 * (norm(ref) || 1))) {
    // A straight limb: any normal will do, keep it stable (from the world's forward).
    ref = Math.abs(y[2]) < 0.9 ? [0, 0, 1] : [1, 0, 0];
    x = cross(ref, y);
  }
  x = scale(x, 1 / norm(x));
  const z = cross(x, y);
  return [x, y, z];
}

/**
 * Speed (world units per second, central differences) and angle (degrees between the parent
 * bone and the child bone; 180 = straight) of a joint over the take. NaN where undefined.
 * `toUnits` converts world units to the take's own (1 / unitToWorld).
 * @returns {{speed: Float32Array, angle: Float32Array}}
 */
export function jointCurves(positions, frames, points, fps, joint, parent, child, toUnits = 1) {
  const speed = new Float32Array(frames).fill(NaN);
  const angle = new Float32Array(frames).fill(NaN);
  for (let f = 0; f < frames; f += 1) {
    const a = Math.max(f - 1, 0);
    const b = Math.min(f + 1, frames - 1);
    if (b > a) {
      // Displacement of the joint between frames a and b.
      const ia = (a * points + joint) * 3;
      const ib = (b * points + joint) * 3;
      const d = [positions[ib] - positions[ia], positions[ib + 1] - positions[ia + 1], positions[ib + 2] - positions[ia + 2]];
      speed[f] = (norm(d) * toUnits * fps) / (b - a);
    }
    if (parent >= 0 && child >= 0) {
      const u = sub(positions, points, f, joint, parent);
      const v = sub(positions, points, f, joint, child);
      const nu = norm(u);
      const nv = norm(v);
      if (nu > 1e-9 && nv > 1e-9) {
        const c = (u[0] * v[0] + u[1] * v[1] + u[2] * v[2]) / (nu * nv);
        angle[f] = (Math.acos(Math.min(Math.max(c, -1), 1)) * 180) / Math.PI;
      }
    }
  }
  return { speed, angle };
}

function quantile(values, q) {
  const v = values.filter(Number.isFinite).sort((a, b) => a - b);
  if (!v.length) return NaN;
  return v[Math.min(Math.floor(q * (v.length - 1) + 0.5), v.length - 1)];
}

/** Drop runs of true shorter than `minFrames`, then close gaps as short (contact.py's clean). */
export function cleanRuns(mask, minFrames) {
  const out = Uint8Array.from(mask);
  const pass = (value) => {
    let i = 0;
    while (i < out.length) {
      if (out[i] !== value) {
        i += 1;
        continue;
      }
      let j = i;
      while (j < out.length && out[j] === value) j += 1;
      // Gaps are only closed between runs (not at the ends).
      const inner = value === 1 || (i > 0 && j < out.length);
      if (j - i < minFrames && inner) out.fill(1 - value, i, j);
      i = j;
    }
  };
  pass(1);
  pass(0);
  return out;
}

/**
 * Planted frames of each ankle: near the take's floor (the 5th percentile of the ankles'
 * heights) and nearly still, scaled by the leg length.
 * @param {number[]} ankles joint indices
 * @returns {Uint8Array[]} one mask per ankle
 */
export function footContacts(positions, frames, points, fps, ankles, legLength, { height = CONTACT_HEIGHT, speed = CONTACT_SPEED, minSeconds = CONTACT_MIN_SECONDS } = {}) {
  if (!ankles.length || frames === 0 || !(legLength > 0)) return ankles.map(() => new Uint8Array(frames));
  const heights = [];
  for (const j of ankles) for (let f = 0; f < frames; f += 1) heights.push(positions[(f * points + j) * 3 + 1]);
  const floor = quantile(heights, 0.05);
  const minFrames = Math.max(Math.round(minSeconds * fps), 1);
  return ankles.map((j) => {
    const mask = new Uint8Array(frames);
    const { speed: v } = jointCurves(positions, frames, points, fps, j, -1, -1);
    for (let f = 0; f < frames; f += 1) {
      const y = positions[(f * points + j) * 3 + 1];
      mask[f] = y - floor < height * legLength && v[f] < speed * legLength ? 1 : 0;
    }
    return cleanRuns(mask, minFrames);
  });
}
