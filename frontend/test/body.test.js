import { describe, expect, it } from 'vitest';
import { bodyPlan, boneLengths, classifyJoint } from '../src/viewer/body.js';
import { skeletonLinks } from '../src/viewer/layout.js';

// A standing figure (y up, metres) with Bandai Namco style names, one frame.
const JOINTS = [
  ['Hips', -1, [0, 1.0, 0]],
  ['Spine', 0, [0, 1.12, 0]],
  ['Chest', 1, [0, 1.3, 0]],
  ['Neck', 2, [0, 1.5, 0]],
  ['Head', 3, [0, 1.6, 0]],
  ['HeadEnd', 4, [0, 1.78, 0]],
  ['Shoulder_L', 2, [0.05, 1.45, 0]],
  ['UpperArm_L', 6, [0.18, 1.45, 0]],
  ['LowerArm_L', 7, [0.2, 1.17, 0]],
  ['Hand_L', 8, [0.21, 0.92, 0]],
  ['HandEnd_L', 9, [0.21, 0.84, 0]],
  ['Shoulder_R', 2, [-0.05, 1.45, 0]],
  ['UpperArm_R', 11, [-0.18, 1.45, 0]],
  ['LowerArm_R', 12, [-0.2, 1.17, 0]],
  ['Hand_R', 13, [-0.21, 0.92, 0]],
  ['HandEnd_R', 14, [-0.21, 0.84, 0]],
  ['UpperLeg_L', 0, [0.09, 0.95, 0]],
  ['LowerLeg_L', 16, [0.09, 0.5, 0]],
  ['Foot_L', 17, [0.09, 0.08, 0]],
  ['Toes_L', 18, [0.09, 0.02, 0.14]],
  ['UpperLeg_R', 0, [-0.09, 0.95, 0]],
  ['LowerLeg_R', 20, [-0.09, 0.5, 0]],
  ['Foot_R', 21, [-0.09, 0.08, 0]],
  ['Toes_R', 22, [-0.09, 0.02, 0.14]],
];

function rig(scale = 1, names = JOINTS.map((j) => j[0])) {
  const positions = new Float32Array(JOINTS.flatMap((j) => j[2].map((v) => v * scale)));
  const parents = JOINTS.map((j) => j[1]);
  const points = JOINTS.length;
  const { bones, hidden } = skeletonLinks({ positions, frames: 1, points, parents, free: null, samples: [0] });
  return { names, parents, bones, positions, points, samples: [0], height: 1.78 * scale, hidden };
}

describe('the procedural body', () => {
  it('names body parts from the joint names of common rigs', () => {
    expect(classifyJoint('LeftForeArm')).toBe('forearm');
    expect(classifyJoint('UpperArm_L')).toBe('upperarm');
    expect(classifyJoint('RightUpLeg')).toBe('thigh');
    expect(classifyJoint('LeftLeg')).toBe('shin');
    expect(classifyJoint('CC_Base_L_Calf')).toBe('shin');
    expect(classifyJoint('CC_Base_L_ThighTwist01')).toBe('thigh');
    expect(classifyJoint('RightHandIndex1')).toBe('finger');
    expect(classifyJoint('LeftShoulder')).toBe('clavicle');
    expect(classifyJoint('Spine1')).toBe('torso');
    expect(classifyJoint('CC_Base_R_Eye')).toBe('ignore');
    expect(classifyJoint('joint7')).toBeNull();
  });

  it('builds limbs, a bending torso, a pelvis and a head for a humanoid rig', () => {
    const plan = bodyPlan(rig());
    expect(plan.ok).toBe(true);
    const parts = plan.capsules.map((c) => c.part);
    expect(parts.filter((p) => p === 'thigh')).toHaveLength(2);
    expect(parts.filter((p) => p === 'forearm')).toHaveLength(2);
    // One torso ellipsoid per spine bone, so the torso follows each spine joint.
    expect(plan.ellipsoids.filter((e) => e.part === 'torso')).toHaveLength(3);
    expect(plan.ellipsoids.filter((e) => e.part === 'head')).toHaveLength(1);
    expect(plan.ellipsoids.filter((e) => e.part === 'foot')).toHaveLength(2);
    expect(plan.pelvis).not.toBeNull();
    expect(plan.hips).toEqual([16, 20]);
    expect(plan.shoulders).toEqual([7, 12]);
    const thigh = plan.capsules.find((c) => c.part === 'thigh');
    const forearm = plan.capsules.find((c) => c.part === 'forearm');
    expect(thigh.r).toBeGreaterThan(forearm.r);
    expect(thigh.r / 1.78).toBeGreaterThan(0.03);
    expect(thigh.r / 1.78).toBeLessThan(0.08);
  });

  it('puts a head above a head joint whose end site sits on it (Bandai Namco)', () => {
    const r = rig();
    r.positions.set([0, 1.6, 0], 5 * 3); // HeadEnd at the Head joint
    const heads = bodyPlan(r).ellipsoids.filter((e) => e.part === 'head');
    expect(heads).toHaveLength(1);
    expect(heads[0]).toMatchObject({ a: 3, b: 4, centre: 1 });
    expect(heads[0].beyond).toBeGreaterThan(0);
  });

  it('sizes the body from the bone lengths, whatever the unit', () => {
    const m = bodyPlan(rig(1));
    const cm = bodyPlan(rig(100));
    m.capsules.forEach((c, i) => expect(cm.capsules[i].r).toBeCloseTo(c.r * 100, 3));
    m.ellipsoids.forEach((e, i) => expect(cm.ellipsoids[i].w).toBeCloseTo(e.w * 100, 3));
  });

  it('gives longer limbs thicker capsules', () => {
    const base = rig();
    const long = rig();
    // Stretch the left thigh bone to 1.5x.
    const i = 17 * 3 + 1;
    long.positions[i] = 0.95 - 0.45 * 1.5;
    const r0 = bodyPlan(base).capsules.find((c) => c.part === 'thigh').r;
    const r1 = bodyPlan(long).capsules.find((c) => c.part === 'thigh').r;
    expect(r1).toBeGreaterThan(r0 * 1.1);
  });

  it('measures each bone by its median length over the frames', () => {
    const positions = new Float32Array([0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 2, 0, 0, 0, 0, 0, 1.2, 0]);
    expect(boneLengths(positions, 2, [[0, 1]], [0, 1, 2])[0]).toBeCloseTo(1.2);
  });

  it('refuses a rig whose joints it cannot name, with a note for the page', () => {
    const names = JOINTS.map((_, i) => `joint${i}`);
    const plan = bodyPlan(rig(1, names));
    expect(plan.ok).toBe(false);
    expect(plan.note).toMatch(/stick figure/);
    expect(plan.capsules).toHaveLength(0);
  });

  it('has no body for marker data', () => {
    const plan = bodyPlan({ names: ['a', 'b'], parents: [-1, -1], bones: [], positions: new Float32Array(6), points: 2, samples: [0], height: 1 });
    expect(plan.ok).toBe(false);
    expect(plan.note).toMatch(/marker/);
  });
});

describe('the ground shadow', () => {
  it('flattens every point onto the floor along the light', async () => {
    const THREE = await import('three');
    const { shadowMatrix } = await import('../src/viewer/BodyMesh.js');
    const m = shadowMatrix(0.25);
    const high = new THREE.Vector3(0.3, 1.8, -0.2).applyMatrix4(m);
    const low = new THREE.Vector3(0.3, 0.25, -0.2).applyMatrix4(m);
    expect(high.y).toBeCloseTo(0.25);
    expect(low.toArray()).toEqual([0.3, 0.25, -0.2].map((v) => expect.closeTo(v, 6)));
    // The higher the point, the further its shadow falls from below it.
    expect(Math.hypot(high.x - 0.3, high.z + 0.2)).toBeGreaterThan(0.2);
  });
});
