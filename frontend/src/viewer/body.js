/**
 * The project's own procedural body for any skeleton: each bone is classified by its joint
 * names (thigh, shin, upper arm, spine, head, ...) and becomes a capsule (limbs) or an
 * ellipsoid (torso, pelvis, head, hands, feet) sized from the measured bone lengths and the
 * body height. The torso is one ellipsoid per spine bone, so it bends with the spine joints
 * (a deformable spine with many joints bends it smoothly). Pure functions, no three.js:
 * BodyMesh turns the plan into instanced meshes.
 */

/** Parts whose bones are drawn as capsules (a cylinder with a sphere at each end). */
export const CAPSULE_PARTS = ['thigh', 'shin', 'upperarm', 'forearm', 'clavicle', 'neck', 'finger', 'toe'];
/** Parts whose bones are drawn as ellipsoids oriented by the body. */
export const ELLIPSOID_PARTS = ['torso', 'head', 'hand', 'foot'];

// Joints that carry no visible volume of their own (faces, eyes): never drawn.
const IGNORE = /eye|jaw|teeth|tooth|tongue|facial|brow|lip|nose|cheek/i;

// Order matters: the first rule that matches names the part ("ForeArm" before "Arm",
// "UpperLeg" before "Leg", "HandIndex1" a finger before a hand).
const RULES = [
  ['finger', /finger|thumb|index|middle|ring|pinky|pinkie|digit|(^|[^a-z])mid\d|hand\D*\d|carpal/i],
  ['toe', /toe/i],
  ['hand', /hand|wrist|palm/i],
  ['forearm', /fore.?arm|low(er)?.?arm|elbow|radius|ulna/i],
  ['upperarm', /up(per)?.?arm|humerus|arm/i],
  ['clavicle', /clavicle|collar|shoulder|scapula/i],
  ['foot', /foot|ankle|heel/i],
  ['thigh', /thigh|up(per)?.?leg|femur/i],
  ['shin', /calf|shin|low(er)?.?leg|knee|tibia|leg/i],
  ['head', /head|skull/i],
  ['neck', /neck/i],
  ['torso', /spine|chest|abdomen|torso|back|thorax|waist|belly|pelvis|hip|root|trunk/i],
];

/**
 * Body part of a joint from its name, or null when no rule matches; 'ignore' for face parts.
 * @param {string} name
 * @returns {string|null}
 */
export function classifyJoint(name) {
  const n = String(name ?? '');
  if (IGNORE.test(n)) return 'ignore';
  for (const [part, re] of RULES) if (re.test(n)) return part;
  return null;
}

// Default radius of each part as a fraction of the standing height, and the share of the
// part's bone length a radius is (a long-limbed rig gets thicker limbs, within 0.7-1.25 of
// the default).
const RADIUS = {
  thigh: [0.046, 0.18],
  shin: [0.038, 0.16],
  upperarm: [0.033, 0.19],
  forearm: [0.027, 0.17],
  clavicle: [0.03, 0.2],
  neck: [0.03, 0.35],
  finger: [0.007, 0.25],
  toe: [0.02, 0.3],
  hand: [0.026, 0.3],
  foot: [0.028, 0.16],
};

/**
 * Median length of each bone over the sampled frames (positions T*P*3, viewer space).
 * @returns {Float64Array} per bone, NaN when never seen
 */
export function boneLengths(positions, points, bones, samples) {
  const out = new Float64Array(bones.length);
  const buf = [];
  bones.forEach(([a, b], i) => {
    buf.length = 0;
    for (const f of samples) {
      const ia = (f * points + a) * 3;
      const ib = (f * points + b) * 3;
      const d = Math.hypot(positions[ib] - positions[ia], positions[ib + 1] - positions[ia + 1], positions[ib + 2] - positions[ia + 2]);
      if (Number.isFinite(d)) buf.push(d);
    }
    buf.sort((x, y) => x - y);
    out[i] = buf.length ? buf[Math.floor(buf.length / 2)] : NaN;
  });
  return out;
}

function medianDistance(positions, points, a, b, samples) {
  return boneLengths(positions, points, [[a, b]], samples)[0];
}

/**
 * Plan the body of a skeleton.
 * @param {{names: string[], bones: [number, number][], positions: Float32Array,
 *   points: number, samples: number[], height: number, hidden?: boolean[]}} rig bones as
 *   skeletonLinks gives them (reference links already cut), height = standing height
 * @returns {{ok: boolean, note: string|null, capsules: {a: number, b: number, r: number, part: string}[],
 *   ellipsoids: {a: number, b: number, part: string, w: number, d: number, stretch: number, minAlong: number,
 *   centre: number, minOffset?: number, beyond?: number, s: number, frame: 'body'|'floor'}[], pelvis: null|{root: number, left: number, right: number,
 *   w: number, h: number, d: number}, hips: [number, number]|null, shoulders: [number, number]|null,
 *   parts: string[]}} `parts` = the part of every bone (null unmapped); `s` = where an ellipsoid
 *   sits between the hips (0) and the shoulders (1), for its width and its lateral axis; its
 *   centre is at a + (max(len * centre, minOffset) + beyond) along the bone a -> b
 */
export function bodyPlan({ names, bones, positions, points, samples, height, hidden = [] }) {
  const empty = { ok: false, capsules: [], ellipsoids: [], pelvis: null, hips: null, shoulders: null, parts: [] };
  if (!bones.length) return { ...empty, note: 'no bones (marker data): drawn as points' };
  const h = height > 0 ? height : 1;
  const jointPart = names.map((n, p) => (hidden[p] ? null : classifyJoint(n)));
  const lengths = boneLengths(positions, points, bones, samples);
  // A bone is the part of its parent joint (BVH offsets: UpperArm -> LowerArm is the upper
  // arm), except a torso joint's bones to the legs, which are the pelvis.
  const parts = bones.map(([a, b]) => {
    const pa = jointPart[a];
    const pb = jointPart[b];
    if (pa === 'ignore' || pb === 'ignore') return 'ignore';
    if (pa === 'torso' && pb === 'thigh') return 'pelvis';
    if (pa === 'torso' && (pb === 'clavicle' || pb === 'upperarm')) return 'clavicle';
    if (pa === 'torso' && pb === 'torso') {
      // A chain of torso joints that heads down is a hip link (CMU's LHipJoint) going to a leg.
      const child = bones.find(([q]) => q === b);
      if (child && jointPart[child[1]] === 'thigh') return 'pelvis';
    }
    return pa ?? (pb === 'ignore' ? 'ignore' : null);
  });
  const total = lengths.reduce((s, l, i) => (parts[i] !== 'ignore' && Number.isFinite(l) ? s + l : s), 0);
  const mapped = lengths.reduce((s, l, i) => (parts[i] && parts[i] !== 'ignore' && Number.isFinite(l) ? s + l : s), 0);
  const count = (...ps) => parts.filter((p) => ps.includes(p)).length;
  if (count('torso') < 1 || count('thigh', 'shin') < 2 || !(total > 0) || mapped / total < 0.6) {
    const share = total > 0 ? Math.round((100 * mapped) / total) : 0;
    return { ...empty, parts, note: `body: this rig's joints could not be mapped to body parts (${share} % of the bone length recognised): drawn as a stick figure` };
  }

  // Chains: the first joint of each thigh / upper-arm chain are the hips and shoulders.
  const chainStarts = (part) => {
    const starts = [];
    bones.forEach(([a], i) => {
      if (parts[i] !== part) return;
      const up = bones.findIndex(([, b]) => b === a);
      if (up < 0 || parts[up] !== part) if (!starts.includes(a)) starts.push(a);
    });
    return starts;
  };
  const pair = (starts) => {
    if (starts.length < 2) return null;
    // The two farthest apart (left and right; a twist bone would sit inside the limb).
    let best = null;
    for (let i = 0; i < starts.length; i += 1) {
      for (let j = i + 1; j < starts.length; j += 1) {
        const d = medianDistance(positions, points, starts[i], starts[j], samples);
        if (Number.isFinite(d) && (!best || d > best.d)) best = { d, pair: [starts[i], starts[j]] };
      }
    }
    return best;
  };
  const hips = pair(chainStarts('thigh'));
  const shoulders = pair(chainStarts('upperarm'));
  const hipHalf = Math.min(Math.max((hips?.d ?? 0.17 * h) / 2, 0.05 * h), 0.14 * h);
  const shoulderHalf = Math.min(Math.max((shoulders?.d ?? 0.2 * h) / 2, 0.06 * h), 0.16 * h);

  // Part length: the bone length of the part per chain (twist bones split one limb in many).
  const partLength = {};
  for (const part of Object.keys(RADIUS)) {
    const chains = Math.max(chainStarts(part).length, 1);
    const sum = lengths.reduce((s, l, i) => (parts[i] === part && Number.isFinite(l) ? s + l : s), 0);
    partLength[part] = sum / chains;
  }
  const radius = (part) => {
    const [def, k] = RADIUS[part];
    const r = k * partLength[part];
    return Number.isFinite(r) && r > 0 ? Math.min(Math.max(r, 0.7 * def * h), 1.25 * def * h) : def * h;
  };

  // Height of each torso joint along the spine: the hips 0, the shoulders 1.
  const yOf = (p) => {
    let sum = 0;
    let n = 0;
    for (const f of samples) {
      const v = positions[(f * points + p) * 3 + 1];
      if (Number.isFinite(v)) {
        sum += v;
        n += 1;
      }
    }
    return n ? sum / n : NaN;
  };
  const yHip = hips ? (yOf(hips.pair[0]) + yOf(hips.pair[1])) / 2 : NaN;
  const yShoulder = shoulders ? (yOf(shoulders.pair[0]) + yOf(shoulders.pair[1])) / 2 : NaN;
  const along = (p) => {
    const s = (yOf(p) - yHip) / (yShoulder - yHip);
    return Number.isFinite(s) ? Math.min(Math.max(s, 0), 1.2) : 0.5;
  };

  const capsules = [];
  const ellipsoids = [];
  bones.forEach(([a, b], i) => {
    const part = parts[i];
    const len = lengths[i];
    if (!part || part === 'ignore' || part === 'pelvis' || !(len > 1e-4 * h)) return;
    if (CAPSULE_PARTS.includes(part)) {
      capsules.push({ a, b, r: radius(part), part });
    } else if (part === 'torso') {
      const s = Math.min((along(a) + along(b)) / 2, 1);
      const half = hipHalf * 1.05 + (shoulderHalf * 0.8 - hipHalf * 1.05) * s;
      ellipsoids.push({ a, b, part, w: half, d: half * 0.62, stretch: 0.68, minAlong: 0.06 * h, centre: 0.5, s, frame: 'body' });
    } else if (part === 'head') {
      // Centred at least 6 % of the height above the head joint (a short end site, e.g.
      // Bandai Namco's, would otherwise sink the head onto the neck).
      ellipsoids.push({ a, b, part, w: 0.056 * h, d: 0.064 * h, stretch: 0.6, minAlong: 0.066 * h, centre: 0.55, minOffset: 0.06 * h, s: 1, frame: 'body' });
    } else if (part === 'hand') {
      const r = radius('hand');
      ellipsoids.push({ a, b, part, w: r, d: r * 0.55, stretch: 0.62, minAlong: r * 1.2, centre: 0.5, s: 1, frame: 'floor' });
    } else if (part === 'foot') {
      const r = radius('foot');
      ellipsoids.push({ a, b, part, w: r * 1.15, d: r, stretch: 0.62, minAlong: r * 1.3, centre: 0.5, s: 0, frame: 'floor' });
    }
  });
  // A head joint with no bone of its own (no end site, or one at the joint): a head above it.
  const headJoints = new Set(ellipsoids.filter((e) => e.part === 'head').map((e) => e.a));
  names.forEach((_, p) => {
    if (jointPart[p] !== 'head' || headJoints.has(p)) return;
    const up = bones.find(([, b]) => b === p);
    // A head end site ("HeadEnd") ends the head bone: that is the head already.
    if (!up || jointPart[up[0]] === 'head') return;
    ellipsoids.push({ a: up[0], b: p, part: 'head', w: 0.056 * h, d: 0.064 * h, stretch: 0, minAlong: 0.066 * h, centre: 1, beyond: 0.06 * h, s: 1, frame: 'body' });
  });
  let pelvis = null;
  if (hips) {
    const pelvisBone = bones.findIndex((_, i) => parts[i] === 'pelvis');
    const root = pelvisBone >= 0 ? bones[pelvisBone][0] : hips.pair[0];
    pelvis = { root, left: hips.pair[0], right: hips.pair[1], w: hipHalf * 1.35, h: 0.07 * h, d: hipHalf * 0.95 };
  }
  return { ok: true, note: null, capsules, ellipsoids, pelvis, hips: hips?.pair ?? null, shoulders: shoulders?.pair ?? null, parts };
}
