import { describe, expect, it } from 'vitest';
import { arrange, gridLabel, sceneUnits, unitFit, unitNote } from '../src/viewer/layout.js';
import { framed } from './framedView.js';
import { SkeletonActor, toViewerSpace } from '../src/viewer/SkeletonActor.js';
import { spinePositionsToViewer } from '../src/ui/spine.js';

/**
 * A stick figure walking along z: 0 hips, 1 head, 2 left foot, 3 right foot, `height` tall
 * in its own units (1.7 m as 170 cm, or 27 "units" as a CMU cgspeed BVH stands).
 */
function walkerFrames({ height, units, T = 30, stride = 0.6 }) {
  const P = 4;
  const positions = new Float32Array(T * P * 3);
  const s = height / 1.7;
  for (let f = 0; f < T; f += 1) {
    const z = stride * f * 0.1 * s;
    const set = (p, x, y, zz) => positions.set([x * s, y * s, zz], (f * P + p) * 3);
    set(0, 0, 0.95, z);
    set(1, 0, 1.7, z);
    set(2, -0.1, 0.02 * (f % 2), z + 0.1 * s);
    set(3, 0.1, 0.02 * ((f + 1) % 2), z - 0.1 * s);
  }
  return { names: ['hips', 'head', 'footL', 'footR'], parents: [-1, 0, 0, 0], endSite: [false, true, false, false], frames: T, points: P, fps: 30, units, up: 'y', positions, free: [true, false, false, false] };
}

/** What MotionViewer._fitUnits does for a scene: fit every actor, return the fit. */
function fitScene(actors) {
  const fit = unitFit(actors.map((a) => ({ units: a.units, height: a.fileHeight })));
  actors.forEach((a, i) => a.setUnitToWorld(fit.scales[i], fit.fitted[i]));
  return fit;
}

/** Projected standing heights (px) of the actors as the viewer lays out and frames them. */
function screenHeights(actors, layout = 'side') {
  return framed(actors.map((a) => a.bounds), layout, 'three-quarter').map((r) => r.height);
}

describe('unitFit: one scale per take', () => {
  it('scales a take of unknown units to the median height of the known-unit takes', () => {
    // Bandai Namco (cm, 1.65 m), a C3D capture (mm, 1.75 m) and a CMU cgspeed walk (27 units).
    const fit = unitFit([
      { units: 'cm', height: 165 },
      { units: 'unknown', height: 27 },
      { units: 'mm', height: 1750 },
    ]);
    expect(fit.scales[0]).toBe(0.01);
    expect(fit.scales[2]).toBe(0.001);
    expect(fit.scales[1] * 27).toBeCloseTo(1.7, 9); // median of 1.65 and 1.75
    expect(fit.fitted).toEqual([false, true, false]);
    expect(fit.reference).toBeCloseTo(1.7, 9);
  });

  it('uses the median, so one odd known take does not decide', () => {
    const fit = unitFit([
      { units: 'm', height: 1.6 },
      { units: 'm', height: 1.8 },
      { units: 'm', height: 0.4 }, // a crawl, or a child
      { units: '', height: 50 },
    ]);
    expect(fit.scales[3] * 50).toBeCloseTo(1.6, 9);
  });

  it('keeps takes that are all of unknown units at 1:1, so they stay mutually consistent', () => {
    const fit = unitFit([
      { units: 'unknown', height: 27 },
      { units: '', height: 13 },
    ]);
    expect(fit).toEqual({ scales: [1, 1], fitted: [false, false], reference: null });
  });

  it('leaves a single take alone, and known units as unitScale says', () => {
    expect(unitFit([{ units: 'unknown', height: 27 }])).toEqual({ scales: [1], fitted: [false], reference: null });
    expect(unitFit([{ units: 'cm', height: 170 }])).toEqual({ scales: [0.01], fitted: [false], reference: null });
    expect(unitFit([])).toEqual({ scales: [], fitted: [], reference: null });
  });

  it('does not fit a take whose height is unusable', () => {
    const fit = unitFit([
      { units: 'cm', height: 170 },
      { units: 'unknown', height: 0 },
    ]);
    expect(fit.scales).toEqual([0.01, 1]);
    expect(fit.fitted).toEqual([false, false]);
    expect(fit.reference).toBeNull();
  });
});

describe('SkeletonActor at the scene scale', () => {
  it('rescales positions, bounds and joint sizes together, from the file units', () => {
    const frames = walkerFrames({ height: 27, units: 'unknown' });
    const actor = new SkeletonActor(frames, { color: '#fff' });
    expect(actor.unitToWorld).toBe(1);
    expect(actor.fileHeight).toBeCloseTo(27, 4);
    const radius = actor.jointRadius;
    const head = actor.point(5, 1).y;
    expect(actor.setUnitToWorld(1.7 / 27, true)).toBe(true);
    expect(actor.fitted).toBe(true);
    expect(actor.bounds.height).toBeCloseTo(1.7, 4);
    expect(actor.point(5, 1).y).toBeCloseTo((head * 1.7) / 27, 4);
    expect(actor.jointRadius).toBeCloseTo((radius * 1.7) / 27, 6);
    actor.joints.geometry.computeBoundingSphere();
    expect(actor.joints.geometry.boundingSphere.radius).toBeCloseTo(actor.jointRadius, 6);
    expect(actor.fileHeight).toBeCloseTo(27, 4); // the fit's input does not drift
    expect(actor.frame).toBe(-1); // redrawn on the next frame
    expect(actor.setUnitToWorld(1.7 / 27, true)).toBe(false); // same scale: nothing to do
    // Back to 1:1 (the known take was unloaded): the parsed array is used as is again.
    actor.setUnitToWorld(1, false);
    expect(actor.positions).toBe(frames.positions);
    expect(actor.bounds.height).toBeCloseTo(27, 4);
    actor.dispose();
  });

  it('converts with an explicit scale, z-up included', () => {
    const { positions } = toViewerSpace({ positions: new Float32Array([1, 2, 3]), units: 'unknown', up: 'z' }, 0.5);
    expect(Array.from(positions)).toEqual([0.5, 1.5, -1]);
  });

  it('draws a cm take and a cgspeed-sized take of unknown units at the same height on screen', () => {
    const known = new SkeletonActor(walkerFrames({ height: 170, units: 'cm' }), { color: '#fff' });
    const unknown = new SkeletonActor(walkerFrames({ height: 27, units: 'unknown' }), { color: '#fff' });
    // Before: the unknown take is 27 "m" tall, the other a dot beside it.
    const [k0, u0] = screenHeights([known, unknown]);
    expect(u0 / k0).toBeGreaterThan(10);
    const fit = fitScene([known, unknown]);
    expect(fit.fitted).toEqual([false, true]);
    expect(unknown.bounds.height).toBeCloseTo(known.bounds.height, 4);
    for (const layout of ['side', 'overlay', 'pair']) {
      const [k, u] = screenHeights([known, unknown], layout);
      expect(u / k).toBeGreaterThan(0.75);
      expect(u / k).toBeLessThan(1.33);
    }
    // The unknown take is laid out at its new size: no overlap side by side.
    const [o1, o2] = arrange([known.bounds, unknown.bounds], 'side');
    expect(unknown.bounds.min[0] + o2[0]).toBeGreaterThan(known.bounds.max[0] + o1[0]);
    known.dispose();
    unknown.dispose();
  });
});

describe('saying which takes are scaled', () => {
  it('names the fitted take and the height it was given in the grid readout', () => {
    const info = { cell: 0.5, ...sceneUnits(['cm', 'unknown']), fitted: 1, fittedNames: ['walking_136_743'], reference: 1.7 };
    expect(gridLabel(info)).toBe("grid 50 cm · 1 take of unknown units (walking_136_743) scaled to the others' median height, 1.70 m: size not measured");
  });

  it('counts them when there are many, and keeps the old note for takes that could not be fitted', () => {
    const names = ['a', 'b', 'c'];
    expect(gridLabel({ cell: 0.5, units: 'm', unknown: 3, fitted: 3, fittedNames: names, reference: 1.65 })).toBe("grid 50 cm · 3 takes of unknown units scaled to the others' median height, 1.65 m: size not measured");
    expect(gridLabel({ cell: 0.5, units: 'm', unknown: 2, fitted: 1, fittedNames: ['a'], reference: 1.65 })).toBe("grid 50 cm · 1 take of unknown units (a) scaled to the others' median height, 1.65 m: size not measured · 1 take of unknown units drawn as 1 unit = 1 m, not to scale");
    // All of unknown units: file units, nothing scaled.
    expect(gridLabel({ cell: 5, ...sceneUnits(['unknown', '']), fitted: 0, reference: null })).toBe('grid 5 (file units)');
  });

  it('gives the legend a line for a fitted take only', () => {
    expect(unitNote({ fitted: true, unitToWorld: 1.7 / 27, bounds: { height: 1.7 } })).toBe("units unknown · scaled ×0.063 to the others' median height, 1.70 m (not measured)");
    expect(unitNote({ fitted: false, unitToWorld: 0.01, bounds: { height: 1.7 } })).toBeNull();
    expect(unitNote(undefined)).toBeNull();
  });
});

describe('the spine overlay follows the actor scale', () => {
  it('uses the scale it is given over the unit (a fitted take of unknown units)', () => {
    const out = spinePositionsToViewer([[[0, 27, 2.7]]], { units: 'unknown', up: 'y', scale: 1.7 / 27 });
    expect(Array.from(out).map((v) => Number(v.toFixed(5)))).toEqual([0, 1.7, 0.17]);
    // Without a scale: as before, metres for a known unit, else as is.
    expect(Array.from(spinePositionsToViewer([[[0, 170, 0]]], { units: 'cm' }))[1]).toBeCloseTo(1.7, 5);
  });
});
