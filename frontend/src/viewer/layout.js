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

/**
 * Whole-take box and median standing height. `skip` (optional, [P] booleans) leaves points
 * out, e.g. a static reference root that is not part of the body (see skeletonLinks).
 */
export function computeBounds(positions, frames, points, samples = sampleFrames(frames), skip = null) {
  const min = [Infinity, Infinity, Infinity];
  const max = [-Infinity, -Infinity, -Infinity];
  const heights = [];
  for (const f of samples) {
    let lo = Infinity;
    let hi = -Infinity;
    const base = f * points * 3;
    for (let p = 0; p < points; p += 1) {
      if (skip && skip[p]) continue;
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

/**
 * Which parent → child links are drawn as bones, which points are hidden, and which points
 * are the body's roots (follow, shadow and label anchor).
 *
 * A link is not a bone when the child carries its own translation (`free[p]`, the EMSF
 * header's `free`; every point counts as free in an old stream without it) and the data show
 * it is not a limb: its length changes by more than half the body height over the take (no
 * bone, even a squash-and-stretch one, does that), or its parent is a static root (a
 * "reference" root the hips walk away from, as in the Bandai Namco takes; without the header
 * field the length must also change by more than 1 % of the height). A root whose links are
 * all cut is not part of the body: it is hidden, left out of the bounds, and its children
 * become the body roots.
 * @param {{positions: Float32Array, frames: number, points: number, parents: number[],
 *   free?: boolean[]|null, samples?: number[]}} take positions in viewer space (y up)
 * @returns {{bones: [number, number][], hidden: boolean[], roots: number[]}}
 */
export function skeletonLinks({ positions, frames, points, parents, free = null, samples = sampleFrames(frames) }) {
  const hidden = new Array(points).fill(false);
  const hasBones = parents.some((q) => q >= 0);
  if (!hasBones || frames === 0) {
    return { bones: [], hidden, roots: parents.map((q, p) => (q < 0 ? p : -1)).filter((p) => p >= 0) };
  }
  // Per-frame standing height (median): the scale for the thresholds, whatever the unit.
  const { height } = computeBounds(positions, frames, points, samples);
  const at = (f, p, k) => positions[(f * points + p) * 3 + k];
  const extent = (p) => {
    // Largest per-axis range of point p over the samples (Infinity when never seen).
    const lo = [Infinity, Infinity, Infinity];
    const hi = [-Infinity, -Infinity, -Infinity];
    for (const f of samples) {
      for (let k = 0; k < 3; k += 1) {
        const v = at(f, p, k);
        if (!Number.isFinite(v)) continue;
        if (v < lo[k]) lo[k] = v;
        if (v > hi[k]) hi[k] = v;
      }
    }
    return hi[0] >= lo[0] ? Math.max(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]) : Infinity;
  };
  const lengthRange = (a, b) => {
    let lo = Infinity;
    let hi = -Infinity;
    for (const f of samples) {
      const d = Math.hypot(at(f, b, 0) - at(f, a, 0), at(f, b, 1) - at(f, a, 1), at(f, b, 2) - at(f, a, 2));
      if (!Number.isFinite(d)) continue;
      if (d < lo) lo = d;
      if (d > hi) hi = d;
    }
    return hi >= lo ? hi - lo : 0;
  };
  const known = Array.isArray(free) && free.length === points;
  const staticRoot = parents.map((q, p) => q < 0 && extent(p) <= 1e-3 * height);
  const cut = new Array(points).fill(false);
  const bones = [];
  for (let p = 0; p < points; p += 1) {
    const q = parents[p];
    if (q < 0) continue;
    if (!known || free[p]) {
      const range = lengthRange(q, p);
      const fromReference = staticRoot[q] && (known || range > 0.01 * height);
      if (range > 0.5 * height || fromReference) {
        cut[p] = true;
        continue;
      }
    }
    bones.push([q, p]);
  }
  const roots = [];
  for (let p = 0; p < points; p += 1) {
    if (parents[p] >= 0) continue;
    const children = [];
    for (let c = 0; c < points; c += 1) if (parents[c] === p) children.push(c);
    // Cut off from every child, a root is no part of the body (an extrapolated take can
    // nudge a reference root off the origin: still not a body point).
    if (children.length > 0 && children.every((c) => cut[c])) {
      hidden[p] = true;
      roots.push(...children);
    } else {
      roots.push(p);
    }
  }
  return { bones, hidden, roots };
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
 *
 * Side by side with `right` (the camera's screen-right direction on the floor, [x, z]): the
 * gap is kept between the boxes' extents along that direction, i.e. on screen. A take that
 * walks towards a three-quarter camera sweeps sideways across the screen as it comes; spacing
 * by the whole-take boxes seen that way keeps the figures apart for the whole take (spacing by
 * the X widths let a near walker cover the next lane's one).
 * @param {{min:number[], max:number[], height:number}[]} bounds
 * @param {{right?: number[]}} options
 * @returns {[number, number, number][]}
 */
export function arrange(bounds, mode, { right = [1, 0] } = {}) {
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
  let [rx, rz] = right;
  const len = Math.hypot(rx, rz);
  // Lanes run along X; a camera looking nearly along X would need absurd spacing.
  if (!(len > 0) || Math.abs(rx / len) < 0.3) [rx, rz] = [1, 0];
  else [rx, rz] = [rx / len, rz / len];
  if (rx < 0) [rx, rz] = [-rx, -rz];
  // Extent of a box (centred in Z) along the screen direction, for x offset 0.
  const spans = bounds.map((b) => {
    const wx = b.max[0] - b.min[0];
    const wz = b.max[2] - b.min[2];
    const mid = centre(b, 0) * rx;
    const half = (Math.abs(rx) * wx + Math.abs(rz) * wz) / 2;
    return [mid - half, mid + half];
  });
  let edge = -Infinity;
  const offsets = bounds.map((b, i) => {
    const ox = Number.isFinite(edge) ? (edge + gap - spans[i][0]) / rx : -b.min[0];
    edge = spans[i][1] + ox * rx;
    return [ox, 0, -centre(b, 2)];
  });
  const lo = Math.min(...bounds.map((b, i) => b.min[0] + offsets[i][0]));
  const hi = Math.max(...bounds.map((b, i) => b.max[0] + offsets[i][0]));
  for (const off of offsets) off[0] -= (lo + hi) / 2;
  return offsets;
}

/** Screen-right direction on the floor ([x, z]) of a camera placed along `direction`. */
export function screenRight(direction) {
  const [dx, , dz] = direction;
  const len = Math.hypot(dx, dz);
  return len > 0 ? [dz / len, -dx / len] : [1, 0];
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
  const centre = [0, 1, 2].map((k) => (min[k] + max[k]) / 2);
  const h = Math.max(max[1] - min[1], height);
  const vfov = (fov * Math.PI) / 180;
  const tv = Math.tan(vfov / 2);
  const th = tv * aspect;
  const target = [centre[0], min[1] + h * 0.52, centre[2]];
  const len = Math.hypot(...direction) || 1;
  const d = direction.map((v) => v / len);
  // Camera basis as three.js lookAt builds it (y up): right = up x d, up' = d x right.
  let right = [d[2], 0, -d[0]];
  const rl = Math.hypot(...right);
  right = rl > 1e-9 ? right.map((v) => v / rl) : [1, 0, 0];
  const up = [right[1] * -d[2] - right[2] * -d[1], right[2] * -d[0] - right[0] * -d[2], right[0] * -d[1] - right[1] * -d[0]];
  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  // Every corner of the box (its height at least one standing body) must be inside the
  // frustum, with a margin: the nearest corner, not the centre, decides (a walker coming
  // towards the camera is bigger, and lower on screen, at the end of the take).
  const margin = 1.12;
  let distance = 0;
  for (const x of [min[0], max[0]]) {
    for (const y of [min[1], min[1] + h]) {
      for (const z of [min[2], max[2]]) {
        const c = [x - target[0], y - target[1], z - target[2]];
        const depthShift = dot(c, d);
        distance = Math.max(distance, depthShift + (margin * Math.abs(dot(c, right))) / th, depthShift + (margin * Math.abs(dot(c, up))) / tv);
      }
    }
  }
  distance = Math.max(distance, (h / 2 / tv) * 1.05);
  const position = target.map((t, k) => t + d[k] * distance);
  return { target, position, distance };
}

/**
 * How to frame takes by default: 'body' (close on the bodies, following them) when the
 * motion travels far beside the body's size, so a walk is not drawn tiny across its whole
 * path; else 'all'. A mirrored pair (the survey) is always framed whole and symmetric.
 * @param {{min: number[], max: number[]}} box every visible take over its whole motion
 * @param {number} height tallest standing height
 */
export function framingMode(box, height, layout = 'side') {
  if (layout === 'pair' || !(height > 0)) return 'all';
  const travel = Math.max(box.max[0] - box.min[0], box.max[2] - box.min[2]);
  return travel > 2.2 * height ? 'body' : 'all';
}

/**
 * World box of the bodies as they stand at their shown frames, padded to a standing body
 * (a crouch is framed like a stand, arms may swing out): what 'body' framing fits.
 * @param {{positions: Float32Array, frame: number, points: number, skip?: boolean[], offset: number[]}[]} takes
 * @param {number} height tallest standing height
 * @returns {{min: number[], max: number[]}|null} null when no point is present
 */
export function bodyBox(takes, height) {
  const min = [Infinity, Infinity, Infinity];
  const max = [-Infinity, -Infinity, -Infinity];
  for (const t of takes) {
    const base = t.frame * t.points * 3;
    for (let p = 0; p < t.points; p += 1) {
      if (t.skip && t.skip[p]) continue;
      for (let k = 0; k < 3; k += 1) {
        const v = t.positions[base + p * 3 + k] + t.offset[k];
        if (!Number.isFinite(v)) continue;
        if (v < min[k]) min[k] = v;
        if (v > max[k]) max[k] = v;
      }
    }
  }
  if (!(max[0] >= min[0])) return null;
  const pad = 0.25 * height;
  for (const k of [0, 2]) {
    min[k] -= pad;
    max[k] += pad;
  }
  max[1] = Math.max(max[1], min[1] + height);
  return { min, max };
}

/**
 * Screen placement of take labels. Each wants to sit centred above its anchor (`x`, and `y`
 * = the label's bottom edge, in px), entirely inside the viewport, and clear of the labels
 * placed before it: it goes above the one it would cover if there is room, else beside it
 * (away from it), else below it. It also stays off the figures: `obstacles` are screen
 * boxes ({x0, y0, x1, y1}, px, y down) of the drawn bodies; a label on one moves above it,
 * or under it when the top of the stage has no room.
 * @param {{x: number, y: number, w: number, h: number}[]} items label anchors and sizes
 * @param {{width: number, height: number, margin?: number, obstacles?: {x0: number, y0: number, x1: number, y1: number}[]}} viewport
 * @returns {{x: number, y: number}[]} centre x and bottom y of each label
 */
export function placeLabels(items, { width, height, margin = 4, obstacles = [] }) {
  const placed = [];
  const gap = 4;
  return items.map((it) => {
    const { w, h } = it;
    const clampX = (x) => (w + 2 * margin >= width ? width / 2 : Math.min(Math.max(x, w / 2 + margin), width - w / 2 - margin));
    const clampY = (y) => (h + 2 * margin >= height ? h + margin : Math.min(Math.max(y, h + margin), height - margin));
    let x = clampX(it.x);
    let y = clampY(it.y);
    const covers = (q, cx, cy) => Math.abs(q.x - cx) < (q.w + w) / 2 + gap && cy > q.y - q.h - gap && cy - h < q.y + gap;
    const onFigure = (o, cx, cy) => cx + w / 2 > o.x0 && cx - w / 2 < o.x1 && cy > o.y0 && cy - h < o.y1;
    const tried = new Set();
    for (let pass = 0; pass <= placed.length + 2 * obstacles.length + 1; pass += 1) {
      const body = obstacles.find((o) => onFigure(o, x, y));
      if (body) {
        const above = body.y0 - gap;
        const key = `${obstacles.indexOf(body)}:${above - h >= margin ? 'a' : 'b'}`;
        if (tried.has(key)) break; // boxed in: keep the last spot rather than loop
        tried.add(key);
        y = above - h >= margin ? above : clampY(body.y1 + h + gap);
        continue;
      }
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

/** Metres per unit, or null when the unit is unknown (unitFit then decides the take's scale). */
export function unitScale(units) {
  const key = String(units || '').trim().toLowerCase();
  return Object.hasOwn(UNIT_TO_METRES, key) ? UNIT_TO_METRES[key] : null;
}

/** Median of finite positive values (mean of the middle two for an even count), or null. */
function median(values) {
  const v = values.filter((x) => Number.isFinite(x) && x > 0).sort((a, b) => a - b);
  if (v.length === 0) return null;
  const m = Math.floor(v.length / 2);
  return v.length % 2 ? v[m] : (v[m - 1] + v[m]) / 2;
}

/**
 * World units per file unit for each take of a scene: the one scale every part of the viewer
 * uses (SkeletonActor.setUnitToWorld applies it to the positions; bounds, layout, framing,
 * picking, labels, the grid and the spine overlay follow).
 *
 * - A known unit: metres per unit (unitScale).
 * - A take of unknown unit beside takes of known units: the factor that makes its body height
 *   (`height`, computeBounds' median-frame standing height, in file units) the median body
 *   height of the known-unit takes, in metres. It is `fitted`: its size is borrowed, not
 *   measured, and the readout says so.
 * - No unit known: 1 for every take, file units as is. The takes stay mutually consistent
 *   (a child beside an adult keeps its size) and the grid reads in file units; one common
 *   factor to "look like 1.7 m" would change nothing on screen (the camera is fitted to the
 *   scene) but would make the readout claim metres.
 * @param {{units: string, height: number}[]} takes each take's unit and height in file units
 * @returns {{scales: number[], fitted: boolean[], reference: number|null}} `reference`: the
 *   median known-unit height (m) the fitted takes were scaled to, null when none was fitted
 */
export function unitFit(takes) {
  const known = takes.map((t) => unitScale(t.units));
  const reference = median(takes.map((t, i) => (known[i] !== null ? t.height * known[i] : NaN)));
  const fitted = takes.map((t, i) => known[i] === null && reference !== null && Number.isFinite(t.height) && t.height > 0);
  const scales = takes.map((t, i) => (known[i] !== null ? known[i] : fitted[i] ? reference / t.height : 1));
  return { scales, fitted, reference: fitted.some(Boolean) ? reference : null };
}

/**
 * The legend's line for a take drawn at a borrowed size (unitFit `fitted`), else null:
 * "units unknown · scaled ×0.0514 to the others' median height, 1.33 m (not measured)".
 * @param {{fitted?: boolean, unitToWorld?: number, bounds?: {height: number}}} actor a SkeletonActor
 */
export function unitNote(actor) {
  if (!actor?.fitted) return null;
  const k = Number(actor.unitToWorld);
  const h = Number(actor.bounds?.height);
  if (!(k > 0) || !(h > 0)) return null;
  return `units unknown · scaled ×${Number(k.toPrecision(3))} to the others' median height, ${h.toFixed(2)} m (not measured)`;
}

/**
 * The unit the viewer's world is in for takes of these units: metres as soon as one take's
 * unit is known (known units are converted to metres), else the first take's own unit. A take
 * of unknown unit in a metric scene is not measured (unitFit scales it to the others' height):
 * `unknown` counts those takes for the readout.
 * @param {string[]} units each take's unit
 * @returns {{units: string, unknown: number}}
 */
export function sceneUnits(units) {
  const known = units.filter((u) => unitScale(u) !== null).length;
  if (known === 0) return { units: units[0] || 'units', unknown: 0 };
  return { units: 'm', unknown: units.length - known };
}

/**
 * The grid readout: "grid 50 cm", "grid 2 m", "grid 10 in", or "grid 50 (file units)" when
 * the take's unit is unknown (a BVH file does not say; it is then drawn as is). In a metric
 * scene, takes of unknown unit are named: scaled to the others' median height (`fitted` of
 * them, `reference` m, see unitFit), or else drawn as 1 unit = 1 m.
 * @param {{cell: number, units: string, unknown?: number, fitted?: number, fittedNames?: string[],
 *   reference?: number|null}} info MotionViewer.gridInfo
 */
export function gridLabel({ cell, units, unknown = 0, fitted = 0, fittedNames = [], reference = null } = {}) {
  const c = Number(cell);
  if (!(c > 0)) return '';
  const n = (v) => String(Number(v.toPrecision(6)));
  const u = String(units || '').trim();
  const k = Number(unknown) > 0 ? Number(unknown) : 0;
  const f = Number(reference) > 0 ? Math.min(Math.max(Number(fitted) || 0, 0), k) : 0;
  const takes = (m) => `${m} take${m === 1 ? '' : 's'}`;
  const names = f > 0 && fittedNames.length === f && f <= 2 ? ` (${fittedNames.join(', ')})` : '';
  const notes = [];
  if (f > 0) notes.push(`${takes(f)} of unknown units${names} scaled to the others' median height, ${Number(reference).toFixed(2)} m: size not measured`);
  if (k - f > 0) notes.push(`${takes(k - f)} of unknown units drawn as 1 unit = 1 m, not to scale`);
  const note = notes.map((s) => ` · ${s}`).join('');
  if (u === 'm' && c < 1) return `grid ${n(c * 100)} cm${note}`;
  if (unitScale(u) === null) return `grid ${n(c)} (file units)`;
  return `grid ${n(c)} ${u}${note}`;
}
