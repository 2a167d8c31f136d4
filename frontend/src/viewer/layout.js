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

const UNIT_TO_METRES = { m: 1, metre: 1, meter: 1, metres: 1, meters: 1, cm: 0.01, mm: 0.001, dm: 0.1, in: 0.0254, inch: 0.0254, ft: 0.3048 };

/** Metres per unit, or null when the unit is unknown (the take is then shown as is). */
export function unitScale(units) {
  const key = String(units || '').trim().toLowerCase();
  return Object.hasOwn(UNIT_TO_METRES, key) ? UNIT_TO_METRES[key] : null;
}
