import { unitScale } from '../viewer/layout.js';
import { frameAt } from '../viewer/timing.js';
import { formatTick, niceDomain, niceTicks, safeDomain, SERIES_COLORS } from '../charts/plotData.js';
import { spineJobCanUse } from './eligibility.js';

/**
 * Pure helpers of the spine view (GET /api/takes/{id}/spine/): validating the payload,
 * control points in viewer space, the chain split into curves, a Catmull-Rom sampler for
 * the spine curve, chart models with a playhead, the exaggeration knob's scale and labels,
 * a debounce and a "latest request wins" guard. No DOM, no three.js.
 */

/** The exaggeration knob: c = 0.5 reproduces the input; above widens, below narrows. */
export const KNOB = { min: 0, max: 2, step: 0.05, neutral: 0.5 };

export const VARIANTS = [
  { value: 'stable', label: 'stable (low-pass deviation × 2c)' },
  { value: 'recursion', label: 'recursion (literal 8.3)' },
];

const isNum = (v) => typeof v === 'number' && Number.isFinite(v);

/**
 * Check the spine payload's shapes and return it with `T`, `K`, `S` added. Throws an Error
 * naming the first problem, so a malformed answer shows a message instead of a broken view.
 */
export function validateSpine(data) {
  if (!data || typeof data !== 'object') throw new Error('the spine answer is not an object');
  const names = data.points?.names;
  const parents = data.points?.parents;
  if (!Array.isArray(names) || !Array.isArray(parents) || names.length !== parents.length || names.length === 0) {
    throw new Error('points.names and points.parents must be lists of the same, non-zero length');
  }
  const K = names.length;
  parents.forEach((p, i) => {
    if (!Number.isInteger(p) || p < -1 || p >= K || p === i) throw new Error(`points.parents[${i}] = ${JSON.stringify(p)} is not -1 or another point's index`);
  });
  const positions = data.positions;
  if (!Array.isArray(positions)) throw new Error('positions must be a T x K x 3 list');
  const T = positions.length;
  for (let t = 0; t < T; t += 1) {
    const row = positions[t];
    if (!Array.isArray(row) || row.length !== K) throw new Error(`positions[${t}] has ${Array.isArray(row) ? row.length : 'no'} points, expected ${K}`);
    for (let k = 0; k < K; k += 1) {
      const p = row[k];
      if (!Array.isArray(p) || p.length !== 3) throw new Error(`positions[${t}][${k}] is not an (x, y, z) triple`);
    }
  }
  const segments = Array.isArray(data.segments) ? data.segments.map(String) : [];
  const S = segments.length;
  for (const key of ['length_ratios', 'angles']) {
    const rows = data[key];
    if (!Array.isArray(rows) || rows.length !== T) throw new Error(`${key} must have one row per frame (${T}), got ${Array.isArray(rows) ? rows.length : 'none'}`);
    rows.forEach((r, t) => {
      if (!Array.isArray(r) || r.length !== S) throw new Error(`${key}[${t}] has ${Array.isArray(r) ? r.length : 'no'} values, expected ${S} (one per segment)`);
    });
  }
  const frameTime = Number(data.frame_time);
  if (!(frameTime > 0)) throw new Error(`frame_time must be a positive number, got ${JSON.stringify(data.frame_time)}`);
  return { ...data, frame_time: frameTime, segments, T, K, S };
}

/**
 * Nested T x K x 3 world positions -> one Float32Array in viewer space (y up), the same
 * conversion SkeletonActor applies to the take's frames. Pass `scale`, the actor's
 * `unitToWorld`, so the spine lands on the body as drawn (a take of unknown unit is scaled to
 * the other takes' height, see unitFit); without it, metres when the unit is known, else 1.
 */
export function spinePositionsToViewer(positions, { units, up, scale } = {}) {
  const T = positions.length;
  const K = T ? positions[0].length : 0;
  const s = scale > 0 ? scale : (unitScale(units) ?? 1);
  const zUp = up === 'z';
  const out = new Float32Array(T * K * 3);
  let i = 0;
  for (let t = 0; t < T; t += 1) {
    for (let k = 0; k < K; k += 1) {
      const [x, y, z] = positions[t][k];
      const vx = isNum(x) ? x : NaN;
      const vy = isNum(y) ? y : NaN;
      const vz = isNum(z) ? z : NaN;
      if (zUp) {
        out[i] = vx * s;
        out[i + 1] = vz * s;
        out[i + 2] = -vy * s;
      } else {
        out[i] = vx * s;
        out[i + 1] = vy * s;
        out[i + 2] = vz * s;
      }
      i += 3;
    }
  }
  return out;
}

/** Spine frame shown at `time` seconds (its own frame time), clamped to the data. */
export function spineFrameAt(time, frameTime, count) {
  return frameAt(time, count, 1 / frameTime);
}

/**
 * Split a tree of control points into polylines for drawing curves: the longest root path
 * first (the spine proper: pelvis .. head), then each side branch starting at the point it
 * leaves from (e.g. sternum, clavicle). Every parent-child edge lies on exactly one path.
 * @param {number[]} parents -1 for the root
 * @returns {number[][]}
 */
export function chainPaths(parents) {
  const n = parents.length;
  const children = Array.from({ length: n }, () => []);
  parents.forEach((p, i) => {
    if (p >= 0) children[p].push(i);
  });
  // Height (edges to the deepest leaf) decides which child continues a path.
  const height = new Array(n).fill(-1);
  const heightOf = (i) => {
    if (height[i] >= 0) return height[i];
    let h = 0;
    for (const c of children[i]) h = Math.max(h, heightOf(c) + 1);
    height[i] = h;
    return h;
  };
  const paths = [];
  const pending = [];
  const walk = (start, from) => {
    const path = from === null ? [start] : [from, start];
    let node = start;
    for (;;) {
      const kids = children[node];
      if (kids.length === 0) break;
      let best = kids[0];
      for (const c of kids) if (heightOf(c) > heightOf(best)) best = c;
      for (const c of kids) if (c !== best) pending.push([c, node]);
      path.push(best);
      node = best;
    }
    paths.push(path);
  };
  const roots = parents.map((p, i) => (p < 0 ? i : -1)).filter((i) => i >= 0);
  roots.sort((a, b) => heightOf(b) - heightOf(a));
  for (const r of roots) {
    walk(r, null);
    while (pending.length) {
      const [c, from] = pending.shift();
      walk(c, from);
    }
  }
  return paths.filter((p) => p.length >= 2);
}

/**
 * Centripetal Catmull-Rom through `points` ([x, y, z] each): `perSegment` samples per span,
 * passing exactly through every control point (the first and last are kept). Centripetal
 * parametrisation avoids cusps and overshoot where control points bunch up.
 * Non-finite points are skipped. Returns [x, y, z] samples.
 */
export function catmullRom(points, perSegment = 8) {
  const pts = points.filter((p) => p.every(Number.isFinite));
  if (pts.length < 2) return pts.map((p) => [...p]);
  const out = [];
  const n = pts.length;
  const get = (i) => {
    if (i < 0) return pts[0].map((v, k) => 2 * v - pts[1][k]);
    if (i >= n) return pts[n - 1].map((v, k) => 2 * v - pts[n - 2][k]);
    return pts[i];
  };
  const knot = (a, b) => Math.max(Math.sqrt(Math.hypot(b[0] - a[0], b[1] - a[1], b[2] - a[2])), 1e-6);
  for (let i = 0; i < n - 1; i += 1) {
    const p0 = get(i - 1);
    const p1 = get(i);
    const p2 = get(i + 1);
    const p3 = get(i + 2);
    const t0 = 0;
    const t1 = t0 + knot(p0, p1);
    const t2 = t1 + knot(p1, p2);
    const t3 = t2 + knot(p2, p3);
    const steps = Math.max(1, Math.round(perSegment));
    for (let s = 0; s < steps; s += 1) {
      const t = t1 + ((t2 - t1) * s) / steps;
      const p = [0, 0, 0];
      for (let k = 0; k < 3; k += 1) {
        // Barry-Goldman pyramid.
        const a1 = ((t1 - t) / (t1 - t0)) * p0[k] + ((t - t0) / (t1 - t0)) * p1[k];
        const a2 = ((t2 - t) / (t2 - t1)) * p1[k] + ((t - t1) / (t2 - t1)) * p2[k];
        const a3 = ((t3 - t) / (t3 - t2)) * p2[k] + ((t - t2) / (t3 - t2)) * p3[k];
        const b1 = ((t2 - t) / (t2 - t0)) * a1 + ((t - t0) / (t2 - t0)) * a2;
        const b2 = ((t3 - t) / (t3 - t1)) * a2 + ((t - t1) / (t3 - t1)) * a3;
        p[k] = ((t2 - t) / (t2 - t1)) * b1 + ((t - t1) / (t2 - t1)) * b2;
      }
      out.push(p);
    }
  }
  out.push([...pts[n - 1]]);
  return out;
}

// ---- charts ---------------------------------------------------------------------------

/**
 * One series per segment of `key` ('length_ratios' or 'angles'; angles in degrees).
 * @returns {{name: string, color: string, values: number[]}[]}
 */
export function chartSeries(spine, key) {
  const rows = spine[key] || [];
  const scale = key === 'angles' ? 180 / Math.PI : 1;
  return spine.segments.map((name, s) => ({
    name,
    color: SERIES_COLORS[s % SERIES_COLORS.length],
    values: rows.map((r) => (isNum(r[s]) ? r[s] * scale : NaN)),
  }));
}

/** [min, max] over the finite values of several series lists (e.g. neutral and preview). */
export function valueDomain(...seriesLists) {
  let lo = Infinity;
  let hi = -Infinity;
  for (const list of seriesLists) {
    for (const s of list || []) {
      for (const v of s.values) {
        if (!Number.isFinite(v)) continue;
        if (v < lo) lo = v;
        if (v > hi) hi = v;
      }
    }
  }
  return safeDomain([lo, hi]);
}

const f1 = (v) => (Math.round(v * 10) / 10).toString();

/**
 * Layout of a time chart: plot rectangle, scales, tick labels and one SVG path per series
 * (gaps at non-finite samples; long series are decimated to about two points per pixel,
 * keeping each bucket's min and max so peaks survive).
 * @param {{name, color, values}[]} series
 * @param {{width:number, height:number, frameTime:number, yDomain?:[number, number], frames?:number}} opts
 */
export function timeChartModel(series, { width, height, frameTime, yDomain, frames } = {}) {
  const T = frames ?? Math.max(0, ...series.map((s) => s.values.length));
  const duration = Math.max((T - 1) * frameTime, frameTime);
  const [y0, y1] = niceDomain(...(yDomain ?? valueDomain(series)), 4);
  const yt = niceTicks(y0, y1, 4);
  const yLabels = yt.ticks.map((v) => ({ v, text: formatTick(v, yt.step) }));
  const left = Math.ceil(Math.max(16, ...yLabels.map((t) => t.text.length * 6.2))) + 12;
  const m = { top: 8, right: 10, bottom: 22, left };
  const pw = Math.max(20, width - m.left - m.right);
  const ph = Math.max(20, height - m.top - m.bottom);
  const x = (t) => m.left + (t / duration) * pw;
  const y = (v) => m.top + ph - ((v - y0) / (y1 - y0 || 1)) * ph;
  const xt = niceTicks(0, duration, Math.max(2, Math.min(8, Math.floor(pw / 80))));
  const xLabels = xt.ticks.map((v) => ({ v, text: `${formatTick(v, xt.step)}s` }));
  const bucket = Math.max(1, Math.floor(T / Math.max(pw * 2, 1)));
  const paths = series.map((s) => {
    let d = '';
    let pen = false;
    for (let i = 0; i < s.values.length; i += bucket) {
      const end = Math.min(i + bucket, s.values.length);
      let lo = Infinity;
      let hi = -Infinity;
      let loAt = i;
      let hiAt = i;
      for (let j = i; j < end; j += 1) {
        const v = s.values[j];
        if (!Number.isFinite(v)) continue;
        if (v < lo) [lo, loAt] = [v, j];
        if (v > hi) [hi, hiAt] = [v, j];
      }
      if (!(hi >= lo)) {
        pen = false;
        continue;
      }
      const pts = bucket === 1 || loAt === hiAt ? [[loAt, lo]] : loAt < hiAt ? [[loAt, lo], [hiAt, hi]] : [[hiAt, hi], [loAt, lo]];
      for (const [j, v] of pts) {
        d += `${pen ? 'L' : 'M'}${f1(x(j * frameTime))},${f1(y(v))}`;
        pen = true;
      }
    }
    return { name: s.name, color: s.color, d };
  });
  return { margin: m, plotWidth: pw, plotHeight: ph, duration, yDomain: [y0, y1], xLabels, yLabels, paths, x, y };
}

// ---- the knob -------------------------------------------------------------------------

/** Clamp and snap c to the knob's range and step. */
export function clampKnob(c, knob = KNOB) {
  const v = Number(c);
  if (!Number.isFinite(v)) return knob.neutral;
  const snapped = Math.round((v - knob.min) / knob.step) * knob.step + knob.min;
  return Number(Math.min(Math.max(snapped, knob.min), knob.max).toFixed(6));
}

/** Position of c on the slider track, 0..100 %. */
export function knobPct(c, knob = KNOB) {
  return ((Math.min(Math.max(c, knob.min), knob.max) - knob.min) / (knob.max - knob.min)) * 100;
}

export function isNeutral(c, neutral = KNOB.neutral) {
  return Math.abs(Number(c) - neutral) < 1e-9;
}

/** Which way the knob goes, in words: "neutral", "exaggerated", "diminished". */
export function knobDirection(c, neutral = KNOB.neutral) {
  if (isNeutral(c, neutral)) return 'neutral';
  return c > neutral ? 'exaggerated' : 'diminished';
}

export function knobLabel(c, neutral = KNOB.neutral) {
  return `c = ${Number(Number(c).toFixed(2))} · ${knobDirection(c, neutral)}`;
}

// ---- timing helpers -------------------------------------------------------------------

/**
 * Debounce: `fn` runs `ms` after the last call, with that call's arguments. `flush()` runs
 * a pending call now, `cancel()` drops it, `pending` says whether one waits. Timers are
 * injectable for tests.
 */
export function debounce(fn, ms, { setTimer = globalThis.setTimeout, clearTimer = globalThis.clearTimeout } = {}) {
  let timer = null;
  let args = null;
  const run = () => {
    timer = null;
    const a = args;
    args = null;
    fn(...a);
  };
  const call = (...a) => {
    args = a;
    if (timer !== null) clearTimer(timer);
    timer = setTimer(run, ms);
  };
  call.flush = () => {
    if (timer === null) return;
    clearTimer(timer);
    run();
  };
  call.cancel = () => {
    if (timer !== null) clearTimer(timer);
    timer = null;
    args = null;
  };
  Object.defineProperty(call, 'pending', { get: () => timer !== null });
  return call;
}

/** Sequence guard for overlapping fetches: only the newest ticket's answer is applied. */
export function latestOnly() {
  let serial = 0;
  return {
    next: () => {
      serial += 1;
      return serial;
    },
    isCurrent: (ticket) => ticket === serial,
  };
}

/**
 * Whether a take's own data carries a deformable spine: C3D trunk markers (C7 and T10), or a
 * CMU / Character Creator BVH spine. A hint for the spine view; the job form checks for real.
 */
export function hasCapturedSpine(take) {
  const joints = Array.isArray(take?.joints) ? take.joints.map(String) : [];
  if (take?.kind === 'markers') return ['C7', 'T10'].every((m) => joints.some((j) => j === m || j.endsWith(`:${m}`)));
  return joints.includes('Spine1') || joints.includes('CC_Base_Spine02');
}

export const SPINE_JOB_TYPES = ['spine_reconstruct', 'spine_exaggerate'];

/** A take a spine job made (it carries spine data), from its provenance. */
function isDeformableTake(take) {
  return SPINE_JOB_TYPES.includes(take?.provenance?.type);
}

/**
 * Where the spine view leads somewhere: takes a spine job can use (`spineJobCanUse`: ones
 * that map to the 17 standard joints, for spine_reconstruct, and ones with a deformable spine,
 * for spine_exaggerate). A skeleton of no known rig, or a C3D without trunk markers, gets none.
 */
export function spineViewUseful(take) {
  // The server's capabilities (the checks the spine jobs' validation runs) decide; the
  // name heuristics only serve a take record from a server without them.
  if (Array.isArray(take?.capabilities)) return spineJobCanUse(take);
  return take?.kind !== 'markers' || isDeformableTake(take) || hasCapturedSpine(take);
}

/**
 * The deformable takes made from `takeId` (spine jobs whose source takes include it), newest
 * first; `takes` is a list of API take records.
 */
export function deformableVersions(takes, takeId) {
  const id = String(takeId);
  return (Array.isArray(takes) ? takes : [])
    .filter((t) => isDeformableTake(t) && String(t.id) !== id)
    .filter((t) => {
      const sources = [...(t.source_takes ?? []), ...(t.provenance?.source_takes ?? [])].map(String);
      return sources.includes(id) || String(t.provenance?.rigid_take ?? '') === id;
    })
    .sort((a, b) => Number(b.id) - Number(a.id));
}

/**
 * What the spine view says of a take that has no spine data (DOM-free): which spine jobs can
 * use it, from its `capabilities` (the checks the jobs' validation runs; name heuristics only
 * for a record without them).
 * @returns {{title: string, reconstruct: boolean, captured: boolean, lines: string[]}}
 */
export function noSpineAdvice(take) {
  const caps = Array.isArray(take?.capabilities) ? take.capabilities : null;
  const captured = caps ? caps.includes('captured_spine') : hasCapturedSpine(take);
  const reconstruct = caps ? caps.includes('standard_joints') : take?.kind !== 'markers' || captured;
  const lines = [];
  if (reconstruct) {
    lines.push('spine_reconstruct can add one: it maps this take to the 17 standard joints and puts a learned deformable spine into it (it needs a spine model, which spine_train learns from takes whose own data carries a spine).');
  }
  if (captured) {
    lines.push('Its own data carries a spine (trunk markers or a multi-joint BVH spine): spine_exaggerate at c = 0.5 (neutral) makes a deformable take of that captured spine.');
  }
  if (!reconstruct && !captured) {
    lines.push(
      take?.kind === 'markers'
        ? 'No spine job can use it: a C3D capture needs trunk markers (C7, T10, …) for the rigid body and the spine.'
        : 'No spine job can use it: its skeleton maps to none of the known rigs (Bandai Namco, CMU, Character Creator or the 17 standard names), so neither spine_reconstruct nor spine_exaggerate accepts it.',
    );
  }
  return {
    title: reconstruct || captured ? 'No deformable spine yet' : 'No spine job can use this take',
    reconstruct,
    captured,
    lines,
  };
}

/** Takes whose spine the view can show (a spine job made them), from a list of take records. */
export function takesWithSpine(takes, exceptId = null) {
  return (Array.isArray(takes) ? takes : []).filter(
    (t) => String(t.id) !== String(exceptId) && (Array.isArray(t.capabilities) ? t.capabilities.includes('spine_data') : isDeformableTake(t)),
  );
}
