/**
 * Geometry helpers computed once per take on the raw position array (T*P*3, y up):
 * bounds, a height estimate used to size joints, bones and the grid, and the
 * side-by-side arrangement. Pure functions, no three.js.
 */

/** Frame indices to inspect: all of them for short takes, an even sample for long ones. */
export function sampleFrames(frames, maxSamples = 2000) {
  if (frames <= maxSamples) return Array.from({ length: frames }, (_, i) => i);
  const out = [];
  const step = (frames - 1) / (maxSamples - 1);
  for (let i = 0; i < maxSamples; i += 1) out.push(Math.round(i * step));
  return out;
}

export function computeBounds(positions, frames, points, samples = sampleFrames(frames)) {
  const min = [Infinity, Infinity, Infinity];
  const max = [-Infinity, -Infinity, -Infinity];
  const heights = [];
  for (const f of samples) {
    let lo = Infinity;
    let hi = -Infinity;
    const base = f * points * 3;
    for (let p = 0; p < points; p += 1) {
      const i = base + p * 3;
      for (let k = 0; k < 3; k += 1) {
        const v = positions[i + k];
        if (!Number.isFinite(v)) continue;
        if (v < min[k]) min[k] = v;
        if (v > max[k]) max[k] = v;
      }
      const y = positions[i + 1];
      if (Number.isFinite(y)) {
        if (y < lo) lo = y;
        if (y > hi) hi = y;
      }
    }
    if (hi >= lo) heights.push(hi - lo);
  }
  if (!(max[0] >= min[0])) return { min: [0, 0, 0], max: [0, 0, 0], height: 1 };
  heights.sort((a, b) => a - b);
  // Median frame height: robust to a crouch or a jump, unlike the overall y extent.
  let height = heights.length ? heights[Math.floor(heights.length / 2)] : 0;
  if (!(height > 0)) {
    height = Math.max(max[0] - min[0], max[1] - min[1], max[2] - min[2]) || 1;
  }
  return { min, max, height };
}

/** Closest 1-2-5 step to `value` (0.5, 1, 2, 5, 10, 20...). */
export function niceStep(value) {
  if (!(value > 0)) return 1;
  const exp = Math.floor(Math.log10(value));
  const base = 10 ** exp;
  const m = value / base;
  const pick = m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10;
  return pick * base;
}

/**
 * X/Z offsets for each take. Side by side: boxes laid out along X with a gap, the row
 * centred on the origin and each box centred in Z. Overlaid: every box centred on the
 * origin so the performances can be compared in place.
 * @param {{min:number[], max:number[], height:number}[]} bounds
 * @returns {[number, number, number][]}
 */
export function arrange(bounds, mode) {
  if (bounds.length === 0) return [];
  const centre = (b, k) => (b.min[k] + b.max[k]) / 2;
  if (mode === 'overlay') return bounds.map((b) => [-centre(b, 0), 0, -centre(b, 2)]);
  if (mode === 'pair') {
    // Equal slots, mirrored about x = 0: with a camera on the x = 0 plane (see framingPose)
    // every take is at the same distance, so none looks bigger (the survey's Left / Right).
    const width = Math.max(...bounds.map((b) => b.max[0] - b.min[0]));
    const slot = width + 0.5 * Math.max(...bounds.map((b) => b.height));
    return bounds.map((b, i) => [(i - (bounds.length - 1) / 2) * slot - centre(b, 0), 0, -centre(b, 2)]);
  }
  const gap = 0.35 * Math.max(...bounds.map((b) => b.height));
  let cursor = 0;
  const offsets = bounds.map((b) => {
    const width = b.max[0] - b.min[0];
    const off = [cursor - b.min[0], 0, -centre(b, 2)];
    cursor += width + gap;
    return off;
  });
  const total = cursor - gap;
  for (const off of offsets) off[0] -= total / 2;
  return offsets;
}

/** Camera directions (from the target towards the camera, y up). */
export const VIEW_DIRECTIONS = {
  // Front three-quarter from the right: reads depth well for one take or a row of them.
  'three-quarter': [0.42, 0.4, 1],
  // Straight on, a little from above: symmetric, so mirrored takes are framed identically.
  front: [0, 0.32, 1],
};

/**
 * Where the camera goes to show a box of takes: the target (about the middle of the body
 * height) and the position `distance` away along `direction`, far enough for the height and
 * the width to fit the field of view with a margin. With `symmetricX` the box is first
 * widened to be symmetric about x = 0, so a mirrored pair stays centred on screen.
 * @param {{min: number[], max: number[]}} box world-space box of every visible take
 * @param {{height: number, fov: number, aspect: number, direction?: number[], symmetricX?: boolean}} options
 *   height = the tallest take's standing height; fov = vertical field of view in degrees
 * @returns {{target: number[], position: number[], distance: number}}
 */
export function framingPose(box, { height, fov, aspect, direction = VIEW_DIRECTIONS['three-quarter'], symmetricX = false }) {
  const min = [...box.min];
  const max = [...box.max];
  if (symmetricX) {
    const r = Math.max(Math.abs(min[0]), Math.abs(max[0]));
    min[0] = -r;
    max[0] = r;
  }
  const size = [0, 1, 2].map((k) => max[k] - min[k]);
  const centre = [0, 1, 2].map((k) => (min[k] + max[k]) / 2);
  const h = Math.max(size[1], height);
  const vfov = (fov * Math.PI) / 180;
  const hfov = 2 * Math.atan(Math.tan(vfov / 2) * aspect);
  const distance = 1.3 * Math.max(h / 2 / Math.tan(vfov / 2), Math.max(size[0], size[2] * 0.6) / 2 / Math.tan(hfov / 2)) + size[2] / 2;
  const target = [centre[0], min[1] + h * 0.52, centre[2]];
  const len = Math.hypot(...direction) || 1;
  const position = target.map((t, k) => t + (direction[k] / len) * distance);
  return { target, position, distance };
}

/**
 * Screen placement of take labels. Each wants to sit centred above its anchor (`x`, and `y`
 * = the label's bottom edge, in px), entirely inside the viewport, and clear of the labels
 * placed before it: it goes above the one it would cover if there is room, else beside it
 * (away from it), else below it.
 * @param {{x: number, y: number, w: number, h: number}[]} items label anchors and sizes
 * @param {{width: number, height: number, margin?: number}} viewport
 * @returns {{x: number, y: number}[]} centre x and bottom y of each label
 */
export function placeLabels(items, { width, height, margin = 4 }) {
  const placed = [];
  const gap = 4;
  return items.map((it) => {
    const { w, h } = it;
    const clampX = (x) => (w + 2 * margin >= width ? width / 2 : Math.min(Math.max(x, w / 2 + margin), width - w / 2 - margin));
    const clampY = (y) => (h + 2 * margin >= height ? h + margin : Math.min(Math.max(y, h + margin), height - margin));
    let x = clampX(it.x);
    let y = clampY(it.y);
    const covers = (q, cx, cy) => Math.abs(q.x - cx) < (q.w + w) / 2 + gap && cy > q.y - q.h - gap && cy - h < q.y + gap;
    for (let pass = 0; pass <= placed.length; pass += 1) {
      const hit = placed.find((q) => covers(q, x, y));
      if (!hit) break;
      const above = hit.y - hit.h - gap;
      const side = hit.x + Math.sign(it.x - hit.x || 1) * ((hit.w + w) / 2 + gap + 2);
      if (above - h >= margin) y = above;
      else if (Math.abs(clampX(side) - side) < 0.5 && !placed.some((q) => covers(q, side, y))) x = side;
      else y = clampY(hit.y + h + gap);
    }
    placed.push({ x, y, w, h });
    return { x, y };
  });
}

const UNIT_TO_METRES = { m: 1, metre: 1, meter: 1, metres: 1, meters: 1, cm: 0.01, mm: 0.001, dm: 0.1, in: 0.0254, inch: 0.0254, ft: 0.3048 };

/** Metres per unit, or null when the unit is unknown (the take is then shown as is). */
export function unitScale(units) {
  const key = String(units || '').trim().toLowerCase();
  return Object.hasOwn(UNIT_TO_METRES, key) ? UNIT_TO_METRES[key] : null;
}

/**
 * The grid readout: "grid 50 cm", "grid 2 m", "grid 10 in", or "grid 50 (file units)" when
 * the take's unit is unknown (a BVH file does not say; it is then drawn as is).
 * @param {{cell: number, units: string}} info MotionViewer.gridInfo
 */
export function gridLabel({ cell, units } = {}) {
  const c = Number(cell);
  if (!(c > 0)) return '';
  const n = (v) => String(Number(v.toPrecision(6)));
  const u = String(units || '').trim();
  if (u === 'm' && c < 1) return `grid ${n(c * 100)} cm`;
  if (unitScale(u) === null) return `grid ${n(c)} (file units)`;
  return `grid ${n(c)} ${u}`;
}
