import { describe, expect, it } from 'vitest';
import { curveChoices, curveData, curvePathInView, curvesLane, formatRate, maxOf, motionCurves, pointsOf, regionOfJoint, regionPoints, sideOf } from '../../src/ui/annotate/curves.js';
import { regionLabel } from '../../src/ui/effort.js';

/** Frames of `points` points moving as `path(t, p)` -> [x, y, z]. */
function frames(T, names, path, { fps = 100, parents = null, endSite = null } = {}) {
  const P = names.length;
  const positions = new Float32Array(T * P * 3);
  for (let t = 0; t < T; t += 1) for (let p = 0; p < P; p += 1) positions.set(path(t, p), (t * P + p) * 3);
  return { frames: T, points: P, fps, names, parents: parents ?? names.map(() => -1), endSite: endSite ?? names.map(() => false), units: 'm', positions };
}

describe('body regions of joint names', () => {
  it('reads the side of CMU, Character Creator and other rigs', () => {
    expect(['LeftHand', 'LHipJoint', 'L_Hand', 'CC_Base_L_Thigh', 'hand_l'].map(sideOf)).toEqual(['left', 'left', 'left', 'left', 'left']);
    expect(['RightUpLeg', 'RThumb', 'CC_Base_R_Forearm'].map(sideOf)).toEqual(['right', 'right', 'right']);
    expect(['LowerBack', 'Root', 'Hips', 'Spine1'].map(sideOf)).toEqual([null, null, null, null]);
  });
  it('maps joints to regions', () => {
    const cases = {
      LeftHand: 'left_arm', LeftShoulder: 'left_arm', RightForeArm: 'right_arm', LeftUpLeg: 'left_leg', RightToeBase: 'right_leg',
      CC_Base_L_Calf: 'left_leg', Hips: 'torso', LowerBack: 'torso', Spine1: 'torso', LHipJoint: 'torso', Neck: 'head', Head: 'head',
    };
    for (const [name, region] of Object.entries(cases)) expect([name, regionOfJoint(name)]).toEqual([name, region]);
  });
  it('puts end sites in the region of the joint they hang from', () => {
    const f = frames(3, ['Hips', 'LeftHand', 'end'], () => [0, 0, 0], { parents: [-1, 0, 1], endSite: [false, false, true] });
    expect(regionPoints(f)).toMatchObject({ whole_body: [0, 1, 2], torso: [0], left_arm: [1, 2] });
    expect(curveChoices(f, regionLabel).joints.map((j) => j.label)).toEqual(['Hips', 'LeftHand']);
    expect(pointsOf(f, 'region:left_arm')).toEqual([1, 2]);
    expect(pointsOf(f, 'joint:1')).toEqual([1]);
    expect(pointsOf(f, 'joint:9')).toEqual([]);
  });
});

describe('speed and acceleration', () => {
  it('gives a constant speed and no acceleration for uniform motion', () => {
    const f = frames(50, ['Hips'], (t) => [0.02 * t, 0, 0]); // 0.02 m a frame at 100 fps: 2 m/s
    const { speed, accel } = motionCurves(f, [0]);
    for (const v of speed) expect(v).toBeCloseTo(2, 5);
    for (const v of accel) expect(Math.abs(v)).toBeLessThan(0.01); // float32 positions, times fps² (vs 200 m/s² for a one-frame jolt)
  });
  it('gives the second derivative of a parabola', () => {
    // x = 0.5 a t^2 with a = 3 m/s^2, t in seconds
    const fps = 100;
    const f = frames(100, ['Hips'], (t) => [0.5 * 3 * (t / fps) ** 2, 0, 0], { fps });
    const { speed, accel } = motionCurves(f, [0]);
    expect(speed[50]).toBeCloseTo(3 * 0.5, 3); // v = a t at t = 0.5 s
    expect(accel[50]).toBeCloseTo(3, 2);
    expect(accel[0]).toBeCloseTo(accel[1], 9);
  });
  it('averages a region over its joints and leaves missing samples out', () => {
    const f = frames(20, ['LeftHand', 'LeftElbow'], (t, p) => (p === 0 ? [0.01 * t, 0, 0] : [0.03 * t, 0, 0]));
    expect(motionCurves(f, [0, 1]).speed[10]).toBeCloseTo(2, 4); // (1 + 3) / 2 m/s
    f.positions[(10 * 2 + 1) * 3] = Number.NaN; // the elbow's sample at frame 10 is missing
    const { speed } = motionCurves(f, [0, 1]);
    expect(speed[10]).toBeCloseTo(1, 4); // only the hand: frames 9..11 need both ends
    expect(speed[9]).toBeCloseTo(1, 4);
    expect(Number.isNaN(motionCurves(f, []).speed[3])).toBe(true);
  });
});

describe('drawing the curves on the view', () => {
  it('draws every frame when zoomed in and keeps the peak of each bucket when zoomed out', () => {
    const values = Float64Array.from({ length: 1000 }, (_, i) => (i === 537 ? 10 : 1));
    const near = curvePathInView(values, { start: 530, end: 540 }, 10);
    expect(near.split(/[ML]/).filter(Boolean)).toHaveLength(10);
    expect(near).toContain('L537.50 3.00'); // the peak at the top, mid-cell
    const far = curvePathInView(values, { start: 0, end: 1000 }, 10, 100); // 10 frames a bucket
    expect(far.split(/[ML]/).filter(Boolean)).toHaveLength(100);
    expect(far).toContain('535.00 3.00');
    expect(curvePathInView(values, { start: 0, end: 1000 }, 0)).toBe('');
  });
  it('breaks the line at gaps', () => {
    const values = Float64Array.from([1, 1, Number.NaN, 1, 1]);
    expect(curvePathInView(values, { start: 0, end: 5 }, 1).match(/M/g)).toHaveLength(2);
  });
  it('reports the values at the playhead with the take unit, and the view box of the zoom', () => {
    const f = frames(50, ['Hips', 'LeftHand'], (t, p) => [0.02 * t * (p + 1), 0, 0]);
    const data = curveData(f, 'joint:1', regionLabel);
    expect(data.label).toBe('LeftHand');
    const lane = curvesLane(data, { start: 10, end: 20 }, 12);
    expect(lane.viewBox).toBe('10.000 0 10.000 100');
    expect(lane.speed.now).toBe('4.00 m/s');
    expect(lane.accel.now).toBe('0.00 m/s²');
    expect(formatRate(123.4, 'unknown')).toBe('123 units/s');
    expect(maxOf([Number.NaN, 2, 5])).toBe(5);
  });
});
