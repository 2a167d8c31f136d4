import { describe, expect, it } from 'vitest';
import { arrange, framingPose, placeLabels, screenRight, skeletonLinks, VIEW_DIRECTIONS } from '../src/viewer/layout.js';
import { parseFrames, encodeFrames } from '../src/api/frames.js';
import { takeFacts } from '../src/ui/family.js';

// A stick body: 0 reference root, 1 hips, 2 head, 3 foot. The hips walk 3 m along z.
function walker({ T = 40, rootStill = true, stretch = 0 } = {}) {
  const P = 4;
  const pos = new Float32Array(T * P * 3);
  for (let f = 0; f < T; f += 1) {
    const z = (3 * f) / (T - 1);
    const set = (p, x, y, zz) => pos.set([x, y, zz], (f * P + p) * 3);
    set(0, 0, 0, rootStill ? 0 : z);
    set(1, 0, 0.95 + 0.02 * Math.sin(f), z);
    set(2, 0, 1.7 + stretch * Math.sin(f / 3), z);
    set(3, 0.1, 0.02 * (f % 2), z + 0.1);
  }
  return { positions: pos, frames: T, points: P, parents: [-1, 0, 1, 1] };
}

describe('skeletonLinks', () => {
  it('cuts the link from a static reference root to hips that walk away, and hides the root', () => {
    const w = walker();
    const out = skeletonLinks({ ...w, free: [false, true, false, false] });
    expect(out.bones).toEqual([[1, 2], [1, 3]]);
    expect(out.hidden).toEqual([true, false, false, false]);
    expect(out.roots).toEqual([1]);
  });

  it('does the same for an old stream without the free field (the data decide)', () => {
    const out = skeletonLinks({ ...walker(), free: null });
    expect(out.bones).toEqual([[1, 2], [1, 3]]);
    expect(out.hidden[0]).toBe(true);
  });

  it('keeps every bone when no joint below the root has moving position channels (CMU, CC rig)', () => {
    const out = skeletonLinks({ ...walker({ rootStill: true }), free: [false, false, false, false] });
    expect(out.bones).toHaveLength(3);
    expect(out.hidden.some(Boolean)).toBe(false);
    expect(out.roots).toEqual([0]);
  });

  it('keeps a stretching (squash-and-stretch) bone whose child has free translation', () => {
    const out = skeletonLinks({ ...walker({ rootStill: false }), free: [false, false, true, false], parents: [-1, 0, 1, 1] });
    const w = walker({ rootStill: false, stretch: 0.1 });
    const out2 = skeletonLinks({ ...w, free: [false, false, true, false] });
    expect(out.bones).toHaveLength(3);
    expect(out2.bones).toContainEqual([1, 2]);
  });

  it('treats marker sets (every point a root) as roots with no bones', () => {
    const out = skeletonLinks({ positions: new Float32Array(2 * 3 * 3), frames: 2, points: 3, parents: [-1, -1, -1], free: null });
    expect(out).toEqual({ bones: [], hidden: [false, false, false], roots: [0, 1, 2] });
  });
});

describe('frames header free field', () => {
  const header = { frames: 1, points: 2, fps: 30, names: ['a', 'b'], parents: [-1, 0], end_site: [false, false], layout: 'positions' };
  it('is optional: old streams parse with free = null', () => {
    expect(parseFrames(encodeFrames(header, new Float32Array(6))).free).toBeNull();
  });
  it('is read and checked when present', () => {
    expect(parseFrames(encodeFrames({ ...header, free: [false, true] }, new Float32Array(6))).free).toEqual([false, true]);
    expect(() => parseFrames(encodeFrames({ ...header, free: [true] }, new Float32Array(6)))).toThrow(/free/);
  });
});

describe('side-by-side lanes for walkers', () => {
  // Three takes walking 4 m towards the camera (along +z), each 0.6 m wide.
  const walk = (x) => ({ min: [x - 0.3, 0, -2], max: [x + 0.3, 1.7, 2], height: 1.7 });
  const right = screenRight(VIEW_DIRECTIONS['three-quarter']);

  it('keeps the whole-take boxes apart on screen (along the camera right), not only in x', () => {
    const b = [walk(0), walk(0), walk(0)];
    const offs = arrange(b, 'side', { right });
    const span = (bb, o) => {
      const xs = [bb.min[0] + o[0], bb.max[0] + o[0]];
      const zs = [bb.min[2] + o[2], bb.max[2] + o[2]];
      const v = xs.flatMap((x) => zs.map((z) => x * right[0] + z * right[1]));
      return [Math.min(...v), Math.max(...v)];
    };
    const s = b.map((bb, i) => span(bb, offs[i]));
    expect(s[1][0]).toBeGreaterThan(s[0][1]);
    expect(s[2][0]).toBeGreaterThan(s[1][1]);
    // centred on the origin
    expect(b[0].min[0] + offs[0][0]).toBeCloseTo(-(b[2].max[0] + offs[2][0]));
  });

  it('without a camera direction lays boxes by their x widths as before', () => {
    const offs = arrange([walk(0), walk(5)], 'side');
    expect(walk(5).min[0] + offs[1][0] - (walk(0).max[0] + offs[0][0])).toBeCloseTo(0.35 * 1.7);
  });

  it('screenRight is the camera right on the floor', () => {
    expect(screenRight([0, 0.3, 1])).toEqual([1, -0]);
    const [x, z] = screenRight(VIEW_DIRECTIONS['three-quarter']);
    expect(x).toBeGreaterThan(0.9);
    expect(z).toBeLessThan(0);
  });
});

describe('framingPose keeps the whole take in view', () => {
  it('puts every corner of a long walk inside the frustum (the near feet too)', () => {
    const box = { min: [-0.3, 0, -3], max: [0.3, 1.7, 3] };
    const fov = 40;
    const aspect = 970 / 350;
    const pose = framingPose(box, { height: 1.7, fov, aspect });
    const d = VIEW_DIRECTIONS['three-quarter'];
    const len = Math.hypot(...d);
    const f = d.map((v) => -v / len);
    const rr = [f[1] * 0 - f[2] * 1, f[2] * 0 - f[0] * 0, f[0] * 1 - f[1] * 0];
    const rl = Math.hypot(...rr);
    const r = rr.map((v) => v / rl);
    const u = [r[1] * f[2] - r[2] * f[1], r[2] * f[0] - r[0] * f[2], r[0] * f[1] - r[1] * f[0]];
    const tv = Math.tan((fov * Math.PI) / 360);
    for (const x of [box.min[0], box.max[0]]) for (const y of [box.min[1], box.max[1]]) for (const z of [box.min[2], box.max[2]]) {
      const c = [x - pose.position[0], y - pose.position[1], z - pose.position[2]];
      const depth = c[0] * f[0] + c[1] * f[1] + c[2] * f[2];
      expect(Math.abs(c[0] * u[0] + c[1] * u[1] + c[2] * u[2]) / depth).toBeLessThan(tv);
      expect(Math.abs(c[0] * r[0] + c[1] * r[1] + c[2] * r[2]) / depth).toBeLessThan(tv * aspect);
    }
  });
});

describe('labels stay off the figures', () => {
  const viewport = { width: 1000, height: 600 };
  const overlaps = (p, it, o) => p.x + it.w / 2 > o.x0 && p.x - it.w / 2 < o.x1 && p.y > o.y0 && p.y - it.h < o.y1;

  it('moves a wide label that would cover the neighbour figure above it', () => {
    const figures = [
      { x0: 380, y0: 200, x1: 440, y1: 420 },
      { x0: 470, y0: 150, x1: 540, y1: 430 },
    ];
    const items = [{ x: 410, y: 196, w: 240, h: 50 }];
    const [p] = placeLabels(items, { ...viewport, obstacles: figures });
    figures.forEach((o) => expect(overlaps(p, items[0], o)).toBe(false));
  });

  it('goes under the figure when the top of the stage has no room', () => {
    const figures = [{ x0: 100, y0: 10, x1: 300, y1: 400 }];
    const items = [{ x: 200, y: 8, w: 120, h: 30 }];
    const [p] = placeLabels(items, { ...viewport, obstacles: figures });
    expect(overlaps(p, items[0], figures[0])).toBe(false);
    expect(p.y - 30).toBeGreaterThanOrEqual(400);
  });
});

describe('legend facts', () => {
  it('names the fields instead of bare words', () => {
    expect(takeFacts({ performer: 'P1', content: 'walk', style: 'normal', intensity: 'low' })).toBe('P1 · walk · style: normal · intensity: low');
  });
  it('describes a generated take by the α in its provenance, not its intensity field', () => {
    expect(takeFacts({ source: 'generated', intensity: 'neutral', provenance: { alpha: 2 } })).toBe('α=2 (generated)');
    expect(takeFacts({ source: 'generated', intensity: 'neutral', provenance: {} })).toBe('intensity: neutral');
  });
});
