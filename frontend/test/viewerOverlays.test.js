import { describe, expect, it } from 'vitest';
import { bodyBox, framingMode, framingPose } from '../src/viewer/layout.js';
import { cleanRuns, fillTrail, footContacts, jointAxes, jointCurves, trailWindow } from '../src/viewer/overlays.js';
import { compareDuration, formatTiming, frameAt, globalTime, parseTiming, takeTime } from '../src/viewer/timing.js';

// One joint moving along x at 1 unit per frame, 30 fps.
function line(frames) {
  const p = new Float32Array(frames * 3);
  for (let f = 0; f < frames; f += 1) p[f * 3] = f;
  return p;
}

describe('trail buffer', () => {
  it('spans the last N seconds and never starts before the first frame', () => {
    expect(trailWindow(100, 30, 1, 200)).toEqual({ start: 70, end: 100 });
    expect(trailWindow(10, 30, 1, 200)).toEqual({ start: 0, end: 10 });
    expect(trailWindow(500, 30, 1, 200)).toEqual({ start: 169, end: 199 });
  });

  it('ends at the joint now and fades towards the oldest sample', () => {
    const xyz = new Float32Array(200 * 3);
    const alpha = new Float32Array(200);
    const n = fillTrail(line(200), 1, 0, trailWindow(100, 30, 1, 200), xyz, alpha);
    expect(n).toBe(31);
    expect(xyz[(n - 1) * 3]).toBe(100);
    expect(xyz[0]).toBe(70);
    expect(alpha[0]).toBe(0);
    expect(alpha[n - 1]).toBe(1);
    expect(alpha[15]).toBeCloseTo(0.5);
  });

  it('holds the last present sample over missing ones', () => {
    const p = line(10);
    p[5 * 3] = Number.NaN;
    const xyz = new Float32Array(30);
    const alpha = new Float32Array(10);
    expect(fillTrail(p, 1, 0, { start: 0, end: 9 }, xyz, alpha)).toBe(10);
    expect(xyz[5 * 3]).toBe(4);
  });
});

describe('joint curves and axes', () => {
  it('measures speed in units per second and the angle between the bones', () => {
    // Three points: parent at origin, the joint at (1,0,0), a child at (1,1,0): 90 degrees.
    const frames = 3;
    const p = new Float32Array(frames * 9);
    for (let f = 0; f < frames; f += 1) p.set([0, 0, 0, 1 + f * 0.1, 0, 0, 1 + f * 0.1, 1, 0], f * 9);
    const { speed, angle } = jointCurves(p, frames, 3, 30, 1, 0, 2, 100);
    expect(speed[1]).toBeCloseTo(0.1 * 30 * 100, 3);
    expect(angle[0]).toBeCloseTo(90, 3);
    const axes = jointAxes(p, 3, 0, 1, 0, 2);
    expect(axes[1]).toEqual([0, 1, 0]);
    expect(Math.abs(axes[0][2])).toBeCloseTo(1); // the hinge axis: normal to both bones
  });
});

describe('foot contacts', () => {
  it('marks an ankle planted when low and still, as the engine does', () => {
    const frames = 60;
    const p = new Float32Array(frames * 3);
    for (let f = 0; f < frames; f += 1) {
      // Still on the floor for 20 frames, then lifted and moving, then planted again.
      const swing = f >= 20 && f < 40;
      p.set([swing ? (f - 20) * 0.05 : f < 20 ? 0 : 1, swing ? 0.2 : 0, 0], f * 3);
    }
    const [mask] = footContacts(p, frames, 1, 30, [0], 0.9);
    expect(mask[5]).toBe(1);
    expect(mask[30]).toBe(0);
    expect(mask[50]).toBe(1);
  });

  it('drops runs and closes gaps shorter than the minimum', () => {
    expect(Array.from(cleanRuns([1, 1, 1, 0, 1, 1, 1, 0, 0, 0, 1, 0, 0, 0], 2))).toEqual([1, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0, 0, 0, 0]);
  });
});

describe('compare: offset and rate', () => {
  it('maps the common clock to each take and back', () => {
    expect(takeTime(2, { offset: 0.5, rate: 1 })).toBeCloseTo(1.5);
    expect(takeTime(2, { offset: 0, rate: 2 })).toBeCloseTo(4);
    expect(globalTime(takeTime(3.3, { offset: -1, rate: 1.5 }), { offset: -1, rate: 1.5 })).toBeCloseTo(3.3);
    // Before its start a shifted take holds its first frame.
    expect(frameAt(takeTime(0.2, { offset: 0.5, rate: 1 }), 60, 30)).toBe(0);
    expect(frameAt(takeTime(1, { offset: 0.5, rate: 1 }), 60, 30)).toBe(15);
  });

  it('grows the loop to the latest end', () => {
    expect(compareDuration([{ frames: 60, fps: 30 }, { frames: 60, fps: 30, offset: 0.5, rate: 1 }])).toBeCloseTo(2.5);
    expect(compareDuration([{ frames: 60, fps: 30, offset: 0, rate: 2 }])).toBeCloseTo(1);
  });

  it('reads and writes the URL, clamping bad values', () => {
    expect(parseTiming('0,0.5', '1,2', 3)).toEqual([
      { offset: 0, rate: 1 },
      { offset: 0.5, rate: 2 },
      { offset: 0, rate: 1 },
    ]);
    expect(parseTiming('x', '-1', 1)).toEqual([{ offset: 0, rate: 1 }]);
    expect(formatTiming([{ offset: 0, rate: 1 }, { offset: 0.5, rate: 1 }])).toEqual({ offsets: '0,0.5', rates: null });
    expect(formatTiming([{ offset: 0, rate: 1 }])).toEqual({ offsets: null, rates: null });
  });
});

describe('framing that follows the body', () => {
  it('follows takes that travel far and frames the others whole', () => {
    const walk = { min: [-0.3, 0, -0.3], max: [0.3, 1.7, 6] };
    const wave = { min: [-0.5, 0, -0.3], max: [0.5, 1.8, 0.4] };
    expect(framingMode(walk, 1.7)).toBe('body');
    expect(framingMode(wave, 1.7)).toBe('all');
    expect(framingMode(walk, 1.7, 'pair')).toBe('all');
  });

  it('boxes the bodies where they are now, padded to a standing body', () => {
    const positions = new Float32Array([0, 0, 5, 0, 0.9, 5]); // a crouch, 0.9 tall, at z = 5
    const box = bodyBox([{ positions, frame: 0, points: 2, offset: [1, 0, 0] }], 1.7);
    expect(box.min[0]).toBeCloseTo(1 - 0.425);
    expect(box.max[1]).toBeCloseTo(1.7);
    expect(box.min[2]).toBeCloseTo(5 - 0.425);
  });

  it('puts the camera much closer to a walker than to its whole path', () => {
    const opts = { height: 1.7, fov: 40, aspect: 1.6 };
    const whole = framingPose({ min: [-0.3, 0, -0.3], max: [0.3, 1.7, 8] }, opts);
    const now = framingPose(bodyBox([{ positions: new Float32Array([0, 0, 4, 0, 1.7, 4]), frame: 0, points: 2, offset: [0, 0, 0] }], 1.7), opts);
    expect(now.distance).toBeLessThan(whole.distance * 0.6);
  });
});
