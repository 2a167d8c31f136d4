/**
 * The motion curves lane under the annotation tiers (issue 21), without the DOM: the speed and
 * acceleration of a chosen body region or joint, computed in the browser from the world
 * positions the page already loaded (EMSF frames), and drawn on the timeline's view window
 * (ELAN's time-series viewer, synced to the playhead and the zoom).
 *
 * Speed at frame t is the central difference |p(t+1) - p(t-1)| * fps / 2 (one-sided at the
 * ends); acceleration the second difference |p(t+1) - 2 p(t) + p(t-1)| * fps^2. A region's
 * curve is the mean over its joints (joints with a missing sample at t are left out; a frame
 * with none is a gap). Units are the take's own per second (m/s for a take in metres).
 */

/** Joint-name words of each body region, tried on lower-case names without separators. */
const ARM = /(clavicle|collar|shoulder|upperarm|forearm|arm|elbow|wrist|hand|finger|thumb|index|middle|ring|pinky|humerus|radius)/;
const LEG = /(upleg|thigh|leg|knee|shin|calf|foot|ankle|toe|femur|tibia|heel)/;
const HEAD = /(head|neck|skull|jaw|eye|nose)/;
const TORSO = /(hip|hips|pelvis|spine|chest|torso|abdomen|waist|root|back|thorax|lowerback|upperback|body)/;

/** Which side a name is on: 'left', 'right' or null ("LeftHand", "LHipJoint", "L_Hand",
 * "CC_Base_L_Thigh", "hand_l"; "LowerBack" and "Root" are on neither). */
export function sideOf(name) {
  const n = String(name);
  const on = (word, c) => new RegExp(word, 'i').test(n) || new RegExp(`^${c}(?=[A-Z_.\\-\\s])`).test(n) || new RegExp(`(^|[_.\\-\\s])${c}([_.\\-\\s]|$)`, 'i').test(n);
  if (on('left', 'L')) return 'left';
  if (on('right', 'R')) return 'right';
  return null;
}

/** The body region of a joint name (null when it names none; End Sites take their parent's). */
export function regionOfJoint(name) {
  const n = String(name).toLowerCase().replace(/[^a-z]/g, '');
  const side = sideOf(name);
  if (HEAD.test(n)) return 'head';
  if (LEG.test(n) && side && !/hip$/.test(n)) return `${side}_leg`;
  if (ARM.test(n) && side) return `${side}_arm`;
  if (TORSO.test(n) || (!side && (LEG.test(n) || ARM.test(n)))) return 'torso';
  return null;
}

/**
 * Points of each region: {region: [point indices]}, whole_body every joint. End sites follow
 * the joint they hang from.
 */
export function regionPoints(frames) {
  const names = frames.names ?? [];
  const parents = frames.parents ?? [];
  const endSite = frames.endSite ?? [];
  const out = { whole_body: [], torso: [], head: [], left_arm: [], right_arm: [], left_leg: [], right_leg: [] };
  const regionOf = (i, depth = 0) => {
    if (depth > 64) return null;
    if (endSite[i] && parents[i] >= 0) return regionOf(parents[i], depth + 1);
    return regionOfJoint(names[i] ?? '');
  };
  for (let i = 0; i < (frames.points ?? names.length); i += 1) {
    out.whole_body.push(i);
    const r = regionOf(i);
    if (r && out[r]) out[r].push(i);
  }
  return out;
}

/**
 * Speed and acceleration curves of the mean of `points`: {speed, accel} Float64Arrays of one
 * value per frame (NaN where no point has data).
 */
export function motionCurves(frames, points) {
  const T = frames.frames;
  const P = frames.points;
  const pos = frames.positions;
  const fps = frames.fps || 30;
  const speed = new Float64Array(T).fill(Number.NaN);
  const accel = new Float64Array(T).fill(Number.NaN);
  if (T < 2 || !points.length) return { speed, accel };
  const at = (t, p, k) => pos[(t * P + p) * 3 + k];
  for (let t = 0; t < T; t += 1) {
    const a = Math.max(t - 1, 0);
    const b = Math.min(t + 1, T - 1);
    const span = b - a;
    let sSum = 0;
    let sN = 0;
    let aSum = 0;
    let aN = 0;
    for (const p of points) {
      let d2 = 0;
      let dd2 = 0;
      let ok = true;
      for (let k = 0; k < 3; k += 1) {
        const pa = at(a, p, k);
        const pt = at(t, p, k);
        const pb = at(b, p, k);
        if (!(Number.isFinite(pa) && Number.isFinite(pt) && Number.isFinite(pb))) {
          ok = false;
          break;
        }
        const d = pb - pa;
        d2 += d * d;
        const dd = t > 0 && t < T - 1 ? pb - 2 * pt + pa : 0;
        dd2 += dd * dd;
      }
      if (!ok) continue;
      sSum += (Math.sqrt(d2) * fps) / span;
      sN += 1;
      if (t > 0 && t < T - 1) {
        aSum += Math.sqrt(dd2) * fps * fps;
        aN += 1;
      }
    }
    if (sN) speed[t] = sSum / sN;
    if (aN) accel[t] = aSum / aN;
  }
  // The ends have no second difference: they repeat their neighbour.
  if (T > 2) {
    accel[0] = accel[1];
    accel[T - 1] = accel[T - 2];
  }
  return { speed, accel };
}

/** The largest finite value (0 when none). */
export function maxOf(values) {
  let m = 0;
  for (const v of values) if (Number.isFinite(v) && v > m) m = v;
  return m;
}

/**
 * An SVG path of `values` over the view, x in frame units (frame t at t + 0.5), y in [0, 100]
 * with `max` at the top. More frames than `buckets` in view: each bucket draws its largest
 * value, so a sudden peak never disappears at a wide zoom. NaN breaks the line.
 */
export function curvePathInView(values, view, max, buckets = 1200) {
  const first = Math.max(Math.floor(view.start), 0);
  const last = Math.min(Math.ceil(view.end), values.length);
  if (last <= first || !(max > 0)) return '';
  const step = Math.max(1, Math.ceil((last - first) / buckets));
  const y = (v) => (100 - (Math.min(v, max) / max) * 94 - 3).toFixed(2);
  let d = '';
  let pen = false;
  for (let f = first; f < last; f += step) {
    let m = Number.NaN;
    let at = f;
    for (let g = f; g < Math.min(f + step, last); g += 1) {
      const v = values[g];
      if (Number.isFinite(v) && !(v <= m)) {
        m = v;
        at = g;
      }
    }
    if (!Number.isFinite(m)) {
      pen = false;
      continue;
    }
    d += `${pen ? 'L' : 'M'}${(step === 1 ? at + 0.5 : f + step / 2).toFixed(2)} ${y(m)}`;
    pen = true;
  }
  return d;
}

/** "1.23 m/s": a value with the take's unit. */
export function formatRate(v, units, power = 1) {
  if (!Number.isFinite(v)) return '—';
  const u = units && units !== 'unknown' ? units : 'units';
  const digits = Math.abs(v) >= 100 ? 0 : Math.abs(v) >= 10 ? 1 : 2;
  return `${v.toFixed(digits)} ${u}/s${power === 2 ? '²' : ''}`;
}

/** The choices of the lane's menu: regions with joints, then every joint by name. */
export function curveChoices(frames, regionLabels) {
  const pts = regionPoints(frames);
  const regions = Object.entries(pts)
    .filter(([, list]) => list.length)
    .map(([key, list]) => ({ value: `region:${key}`, label: `${regionLabels(key)} (${list.length} point${list.length === 1 ? '' : 's'})` }));
  const joints = (frames.names ?? []).map((name, i) => ({ value: `joint:${i}`, label: name || `point ${i}` })).filter((_, i) => !(frames.endSite ?? [])[i]);
  return { regions, joints };
}

/** The points a menu value stands for. */
export function pointsOf(frames, choice) {
  const [kind, key] = String(choice).split(':');
  if (kind === 'joint') {
    const i = Number(key);
    return Number.isInteger(i) && i >= 0 && i < frames.points ? [i] : [];
  }
  return regionPoints(frames)[key] ?? [];
}

/**
 * The lane as data for the timeline: the two curves' paths on the view, their scale and the
 * values at the playhead.
 */
export function curvesLane(data, view, playhead = 0) {
  if (!data) return null;
  const f = Math.min(Math.max(Math.round(playhead), 0), data.speed.length - 1);
  return {
    choice: data.choice,
    choices: data.choices,
    label: data.label,
    viewBox: `${view.start.toFixed(3)} 0 ${Math.max(view.end - view.start, 1e-3).toFixed(3)} 100`,
    speed: { d: curvePathInView(data.speed, view, data.maxSpeed), max: formatRate(data.maxSpeed, data.units), now: formatRate(data.speed[f], data.units) },
    accel: { d: curvePathInView(data.accel, view, data.maxAccel), max: formatRate(data.maxAccel, data.units, 2), now: formatRate(data.accel[f], data.units, 2) },
  };
}

/** Computes a lane's data for a menu choice (the page keeps it until the choice changes). */
export function curveData(frames, choice, regionLabels) {
  const points = pointsOf(frames, choice);
  const { speed, accel } = motionCurves(frames, points);
  const choices = curveChoices(frames, regionLabels);
  const all = [...choices.regions, ...choices.joints];
  return {
    choice,
    choices,
    label: all.find((c) => c.value === choice)?.label ?? choice,
    units: frames.units,
    speed,
    accel,
    maxSpeed: maxOf(speed),
    maxAccel: maxOf(accel),
  };
}
