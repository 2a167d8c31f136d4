import { describe, expect, it } from 'vitest';
import { arrange, gridLabel, placeLabels, sceneUnits } from '../src/viewer/layout.js';
import { framed } from './framedView.js';

// Two survey takes of one performer: same height, different reach and placement (an
// extrapolated motion swings wider and drifts), as the Left / Right pair gets them.
const left = { min: [-0.3, 0, -0.2], max: [0.5, 1.75, 0.3], height: 1.7 };
const right = { min: [2.0, 0, 1.0], max: [3.4, 1.75, 1.9], height: 1.7 };


describe('survey pair framing', () => {
  it('draws Left and Right at the same size, each centred in its own half', () => {
    const [l, r] = framed([left, right], 'pair', 'front');
    expect(r.height / l.height).toBeCloseTo(1, 3);
    expect(l.x).toBeCloseTo(1248 - r.x, 1);
    expect(l.x).toBeLessThan(1248 / 2);
    expect(r.x).toBeGreaterThan(1248 / 2);
    expect(l.height).toBeGreaterThan(554 * 0.4); // and not lost in the distance
  });

  it('is symmetric whichever take is the wider one', () => {
    const [l, r] = framed([right, left], 'pair', 'front');
    expect(r.height / l.height).toBeCloseTo(1, 3);
    expect(l.x).toBeCloseTo(1248 - r.x, 1);
  });

  it('(the old framing: a row by widths seen from the right made Right ~25 % bigger)', () => {
    const [l, r] = framed([left, right], 'side', 'three-quarter');
    expect(r.height / l.height).toBeGreaterThan(1.1);
  });

  it('places a pair in equal slots mirrored about x = 0', () => {
    const [a, b] = arrange([left, right], 'pair');
    const ca = (left.min[0] + left.max[0]) / 2 + a[0];
    const cb = (right.min[0] + right.max[0]) / 2 + b[0];
    expect(ca).toBeCloseTo(-cb);
    expect(cb - ca).toBeGreaterThan(right.max[0] - right.min[0]); // no overlap
    expect(a[2]).toBeCloseTo(-0.05);
    expect(b[2]).toBeCloseTo(-1.45);
  });
});

describe('take labels', () => {
  const viewport = { width: 1280, height: 410 };
  const inside = (p, it) => p.y - it.h >= 0 && p.y <= viewport.height && p.x - it.w / 2 >= 0 && p.x + it.w / 2 <= viewport.width;
  const apart = (p, q, a, b) => Math.abs(p.x - q.x) >= (a.w + b.w) / 2 || p.y <= q.y - b.h || q.y <= p.y - a.h;

  it('keeps a tall label whole at the top of the stage instead of clipping it (spine page)', () => {
    // rigid and deformable heads near the top edge, labels wider than the gap between them
    const items = [
      { x: 705, y: 60, w: 270, h: 38 },
      { x: 985, y: 50, w: 390, h: 38 },
    ];
    const spots = placeLabels(items, viewport);
    spots.forEach((p, i) => expect(inside(p, items[i])).toBe(true));
    expect(apart(spots[0], spots[1], items[0], items[1])).toBe(true);
  });

  it('stacks overlaid labels above each other when there is room', () => {
    const items = [
      { x: 640, y: 200, w: 160, h: 34 },
      { x: 640, y: 200, w: 160, h: 34 },
    ];
    const [a, b] = placeLabels(items, viewport);
    expect(b.y).toBeLessThanOrEqual(a.y - 34);
    expect(b.x).toBe(a.x);
  });

  it('pulls labels at the side edges into the stage', () => {
    const [p] = placeLabels([{ x: 5, y: 100, w: 200, h: 30 }], viewport);
    expect(p.x - 100).toBeGreaterThanOrEqual(0);
  });
});

describe('grid readout', () => {
  it('reads well for metres, known units and unknown (BVH) units', () => {
    expect(gridLabel({ cell: 0.5, units: 'm' })).toBe('grid 50 cm');
    expect(gridLabel({ cell: 2, units: 'm' })).toBe('grid 2 m');
    expect(gridLabel({ cell: 50, units: 'unknown' })).toBe('grid 50 (file units)');
    expect(gridLabel({ cell: 50, units: '' })).toBe('grid 50 (file units)');
    expect(gridLabel({ cell: 0.30000000000000004, units: 'm' })).toBe('grid 30 cm');
  });
});

describe('grid readout of a scene mixing known and unknown units', () => {
  it('is metric once one take has a known unit and says which takes are not to scale', () => {
    // A Bandai Namco take (cm) beside a CMU cgspeed one (no unit): the world is metres.
    expect(sceneUnits(['cm', 'unknown'])).toEqual({ units: 'm', unknown: 1 });
    expect(gridLabel({ cell: 5, ...sceneUnits(['cm', 'unknown']) })).toBe('grid 5 m · 1 take of unknown units drawn as 1 unit = 1 m, not to scale');
    expect(gridLabel({ cell: 0.5, ...sceneUnits(['mm', 'cm']) })).toBe('grid 50 cm');
    expect(gridLabel({ cell: 5, ...sceneUnits(['unknown', '']) })).toBe('grid 5 (file units)');
  });
});
