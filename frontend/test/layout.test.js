import { describe, expect, it } from 'vitest';
import { arrange, computeBounds, niceStep, sampleFrames, unitScale } from '../src/viewer/layout.js';

function standing(height, x = 0) {
  // two frames, two points: feet at y=0, head at y=height
  return new Float32Array([x, 0, 0, x, height, 0, x + 0.1, 0, 0, x + 0.1, height, 0]);
}

describe('layout helpers', () => {
  it('estimates the skeleton height from per-frame extents', () => {
    expect(computeBounds(standing(170), 2, 2).height).toBeCloseTo(170);
    expect(computeBounds(standing(1.7), 2, 2).height).toBeCloseTo(1.7);
  });

  it('ignores missing (NaN) samples', () => {
    const p = standing(1.7);
    p[0] = Number.NaN;
    const b = computeBounds(p, 2, 2);
    expect(b.min[0]).toBe(0);
    expect(b.height).toBeCloseTo(1.7);
  });

  it('picks 1-2-5 grid steps so cm and m both read well', () => {
    expect(niceStep(170 / 4)).toBe(50);
    expect(niceStep(1.7 / 4)).toBeCloseTo(0.5);
    expect(niceStep(0.25)).toBeCloseTo(0.2);
  });

  it('samples long takes evenly, including both ends', () => {
    const s = sampleFrames(100_000, 100);
    expect(s.length).toBe(100);
    expect(s[0]).toBe(0);
    expect(s.at(-1)).toBe(99_999);
  });

  it('places takes side by side without overlap, centred on the origin', () => {
    const b = [
      { min: [-0.5, 0, 0], max: [0.5, 1.7, 0], height: 1.7 },
      { min: [10, 0, 3], max: [11, 1.7, 5], height: 1.7 },
    ];
    const [o1, o2] = arrange(b, 'side');
    const right1 = b[0].max[0] + o1[0];
    const left2 = b[1].min[0] + o2[0];
    expect(left2).toBeGreaterThan(right1);
    expect(b[0].min[0] + o1[0]).toBeCloseTo(-(b[1].max[0] + o2[0]));
    expect(o2[2]).toBe(-4);
  });

  it('centres every take on the origin when overlaid', () => {
    const b = [{ min: [10, 0, 3], max: [11, 1.7, 5], height: 1.7 }];
    expect(arrange(b, 'overlay')[0]).toEqual([-10.5, 0, -4]);
  });

  it('converts known units to metres', () => {
    expect(unitScale('cm')).toBe(0.01);
    expect(unitScale('m')).toBe(1);
    expect(unitScale('furlong')).toBeNull();
  });
});
