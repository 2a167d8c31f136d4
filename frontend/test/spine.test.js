import { describe, expect, it } from 'vitest';
import {
  hasCapturedSpine,
  catmullRom,
  chainPaths,
  chartSeries,
  clampKnob,
  debounce,
  isNeutral,
  KNOB,
  knobDirection,
  knobLabel,
  knobPct,
  latestOnly,
  spineFrameAt,
  spinePositionsToViewer,
  timeChartModel,
  validateSpine,
  valueDomain,
} from '../src/ui/spine.js';
import { bestOf, jitterColumns, learnerRows, metricTables, otherMetrics, rangeRows, spineResultTake, tableColumns } from '../src/ui/spineJobs.js';

// A 3-frame, 4-point chain: pelvis -> T10 -> C7 plus a sternum branch off the pelvis.
function payload(overrides = {}) {
  const frame = (k) => [
    [0, 100, 0],
    [0, 120 + k, 0],
    [0, 150 + 2 * k, 1],
    [0, 130, 10],
  ];
  return {
    take: 5,
    rigid_take: 4,
    model: 2,
    frame_time: 1 / 120,
    frame_count: 3,
    c: 0.5,
    variant: 'stable',
    neutral_c: 0.5,
    points: { names: ['pelvis', 'T10', 'C7', 'STRN'], parents: [-1, 0, 1, 0] },
    positions: [frame(0), frame(1), frame(2)],
    segments: ['pelvis-T10', 'T10-C7', 'pelvis-STRN'],
    length_ratios: [
      [1, 1, 1],
      [1.05, 1.02, 1],
      [1.1, 1.04, 1],
    ],
    angles: [
      [0, Math.PI / 2, 0.1],
      [0.1, Math.PI / 4, 0.1],
      [0.2, 0, 0.1],
    ],
    ranges: { length_ratios: [], angles: [] },
    ...overrides,
  };
}

describe('validateSpine', () => {
  it('accepts the contract and adds T, K, S', () => {
    const s = validateSpine(payload());
    expect([s.T, s.K, s.S]).toEqual([3, 4, 3]);
  });

  it('names the first shape problem', () => {
    expect(() => validateSpine(payload({ points: { names: ['a', 'b'], parents: [-1] } }))).toThrow(/same/);
    expect(() => validateSpine(payload({ points: { names: ['a', 'b'], parents: [-1, 1] } }))).toThrow(/parents\[1\]/);
    const p = payload();
    p.positions[1] = p.positions[1].slice(0, 3);
    expect(() => validateSpine(p)).toThrow(/positions\[1\] has 3 points, expected 4/);
    expect(() => validateSpine(payload({ length_ratios: [[1, 1, 1]] }))).toThrow(/length_ratios must have one row per frame \(3\)/);
    expect(() => validateSpine(payload({ angles: [[0], [0], [0]] }))).toThrow(/angles\[0\] has 1 values, expected 3/);
    expect(() => validateSpine(payload({ frame_time: 0 }))).toThrow(/frame_time/);
    expect(() => validateSpine(null)).toThrow();
  });
});

describe('positions in viewer space', () => {
  it('converts cm to metres and keeps y up', () => {
    const out = spinePositionsToViewer(payload().positions, { units: 'cm', up: 'y' });
    expect(out.length).toBe(3 * 4 * 3);
    expect(Array.from(out.slice(0, 6)).map((v) => Number(v.toFixed(4)))).toEqual([0, 1, 0, 0, 1.2, 0]);
  });

  it('turns z-up into y-up like the skeleton actor', () => {
    const out = spinePositionsToViewer([[[1, 2, 3]]], { units: 'm', up: 'z' });
    expect(Array.from(out)).toEqual([1, 3, -2]);
  });

  it('keeps unknown units as they are and missing values as NaN', () => {
    const out = spinePositionsToViewer([[[1, null, 3]]], { units: 'furlong' });
    expect(out[0]).toBe(1);
    expect(Number.isNaN(out[1])).toBe(true);
  });
});

describe('chainPaths', () => {
  it('puts the longest root path first and each branch from its fork', () => {
    // pelvis(0) -> T10(1) -> C7(2) -> head(3); pelvis -> STRN(4) -> CLAV(5); T10 -> back(6)
    expect(chainPaths([-1, 0, 1, 2, 0, 4, 1])).toEqual([
      [0, 1, 2, 3],
      [0, 4, 5],
      [1, 6],
    ]);
  });

  it('covers every edge exactly once', () => {
    const parents = [-1, 0, 0, 1, 1, 2, 5, 5];
    const edges = chainPaths(parents).flatMap((p) => p.slice(1).map((c, i) => `${p[i]}-${c}`));
    const expected = parents.map((p, i) => `${p}-${i}`).filter((e) => !e.startsWith('-1'));
    expect(edges.sort()).toEqual(expected.sort());
  });

  it('draws nothing for a lone point', () => {
    expect(chainPaths([-1])).toEqual([]);
  });
});

describe('catmullRom', () => {
  it('passes through every control point', () => {
    const pts = [
      [0, 0, 0],
      [0, 1, 0.2],
      [0.1, 2.5, 0],
      [0, 3, -0.1],
    ];
    const out = catmullRom(pts, 6);
    expect(out.length).toBe(3 * 6 + 1);
    pts.forEach((p, i) => {
      const q = out[i * 6];
      p.forEach((v, k) => expect(q[k]).toBeCloseTo(v, 9));
    });
  });

  it('is straight for collinear points and stays between them (no overshoot)', () => {
    const out = catmullRom([[0, 0, 0], [0, 1, 0], [0, 3, 0]], 10);
    for (const [x, y, z] of out) {
      expect(x).toBeCloseTo(0, 12);
      expect(z).toBeCloseTo(0, 12);
      expect(y).toBeGreaterThanOrEqual(-1e-12);
      expect(y).toBeLessThanOrEqual(3 + 1e-12);
    }
    for (let i = 1; i < out.length; i += 1) expect(out[i][1]).toBeGreaterThanOrEqual(out[i - 1][1] - 1e-12);
  });

  it('skips missing points and handles short chains', () => {
    expect(catmullRom([[0, 0, 0], [NaN, 1, 0], [0, 2, 0]], 4).length).toBe(5);
    expect(catmullRom([[1, 2, 3]], 4)).toEqual([[1, 2, 3]]);
  });
});

describe('charts', () => {
  it('makes one series per segment, angles in degrees', () => {
    const s = validateSpine(payload());
    const ratios = chartSeries(s, 'length_ratios');
    expect(ratios.map((r) => r.name)).toEqual(['pelvis-T10', 'T10-C7', 'pelvis-STRN']);
    expect(ratios[0].values).toEqual([1, 1.05, 1.1]);
    const angles = chartSeries(s, 'angles');
    expect(angles[1].values.map((v) => Math.round(v))).toEqual([90, 45, 0]);
    expect(new Set(ratios.map((r) => r.color)).size).toBe(3);
  });

  it('takes the domain over neutral and preview together', () => {
    expect(valueDomain([{ values: [1, 2] }], [{ values: [0.5, NaN, 3] }])).toEqual([0.5, 3]);
    const [lo, hi] = valueDomain([{ values: [NaN] }]);
    expect(hi).toBeGreaterThan(lo);
  });

  it('lays out one path per series with time on x and the playhead scale', () => {
    const series = [
      { name: 'a', color: '#000', values: [1, 1.1, 0.9, 1] },
      { name: 'b', color: '#111', values: [1, NaN, 1.2, 1.1] },
    ];
    const m = timeChartModel(series, { width: 400, height: 160, frameTime: 0.5 });
    expect(m.paths.length).toBe(2);
    expect(m.duration).toBeCloseTo(1.5);
    expect(m.x(0)).toBe(m.margin.left);
    expect(m.x(m.duration)).toBeCloseTo(m.margin.left + m.plotWidth);
    expect(m.paths[0].d.match(/[ML]/g).length).toBe(4);
    // The gap splits series b into two runs.
    expect(m.paths[1].d.match(/M/g).length).toBe(2);
    expect(m.yDomain[0]).toBeLessThanOrEqual(0.9);
    expect(m.yDomain[1]).toBeGreaterThanOrEqual(1.2);
    expect(m.xLabels.at(-1).text).toMatch(/s$/);
  });

  it('decimates long series but keeps the peaks', () => {
    const values = Array.from({ length: 20000 }, (_, i) => (i === 12345 ? 5 : Math.sin(i / 100)));
    const m = timeChartModel([{ name: 'x', color: '#000', values }], { width: 300, height: 100, frameTime: 1 / 120 });
    const n = m.paths[0].d.match(/[ML]/g).length;
    expect(n).toBeLessThan(2000);
    const ys = [...m.paths[0].d.matchAll(/[ML][\d.-]+,([\d.-]+)/g)].map((r) => Number(r[1]));
    expect(Math.min(...ys)).toBeCloseTo(m.y(5), 0);
  });

  it('maps time to the spine frame', () => {
    expect(spineFrameAt(0, 1 / 120, 10)).toBe(0);
    expect(spineFrameAt(1 / 120, 1 / 120, 10)).toBe(1);
    expect(spineFrameAt(100, 1 / 120, 10)).toBe(9);
  });
});

describe('the knob', () => {
  it('snaps and clamps c', () => {
    expect(clampKnob(0.52)).toBe(0.5);
    expect(clampKnob(1.234)).toBe(1.25);
    expect(clampKnob(9)).toBe(KNOB.max);
    expect(clampKnob(-3)).toBe(KNOB.min);
    expect(clampKnob('x')).toBe(KNOB.neutral);
  });

  it('says which way it goes', () => {
    expect(knobDirection(0.5)).toBe('neutral');
    expect(knobDirection(1.2)).toBe('exaggerated');
    expect(knobDirection(0.2)).toBe('diminished');
    expect(knobLabel(1.2)).toBe('c = 1.2 · exaggerated');
    expect(isNeutral(0.5 + 1e-12)).toBe(true);
    expect(knobPct(KNOB.neutral)).toBeCloseTo(25);
    expect(knobPct(KNOB.max)).toBe(100);
  });
});

describe('debounce and latestOnly', () => {
  function fakeTimers() {
    const timers = new Map();
    let id = 0;
    return {
      setTimer: (fn) => {
        id += 1;
        timers.set(id, fn);
        return id;
      },
      clearTimer: (t) => timers.delete(t),
      fire: () => {
        const fns = [...timers.values()];
        timers.clear();
        fns.forEach((f) => f());
      },
      get size() {
        return timers.size;
      },
    };
  }

  it('runs once with the last arguments', () => {
    const t = fakeTimers();
    const calls = [];
    const d = debounce((x) => calls.push(x), 200, t);
    d(1);
    d(2);
    d(3);
    expect(t.size).toBe(1);
    expect(d.pending).toBe(true);
    t.fire();
    expect(calls).toEqual([3]);
    expect(d.pending).toBe(false);
  });

  it('flushes and cancels', () => {
    const t = fakeTimers();
    const calls = [];
    const d = debounce((x) => calls.push(x), 200, t);
    d('a');
    d.flush();
    expect(calls).toEqual(['a']);
    d.flush();
    expect(calls).toEqual(['a']);
    d('b');
    d.cancel();
    t.fire();
    expect(calls).toEqual(['a']);
  });

  it('lets only the newest request apply', () => {
    const g = latestOnly();
    const first = g.next();
    const second = g.next();
    expect(g.isCurrent(first)).toBe(false);
    expect(g.isCurrent(second)).toBe(true);
  });
});

describe('spine job results', () => {
  const metrics = {
    units: 'cm²',
    selected: 'ridge',
    train_mse: { final: 3, global_pca: 4, ridge: 1.5, mean: 10, nearest_neighbour: 0 },
    test_mse: { final: 4, global_pca: 5, ridge: 2.5, mean: 12, nearest_neighbour: 6 },
    jitter: { final: { none: 0.1, ukf: 0.02 }, ridge: { none: 0.05, ukf: 0.01, smoother: 0.008 } },
    filter: { ukf: { mse: 1 } },
    tables: { '8.1': [{ k: 10, d: 2, cv_mse: 3.1 }, { k: 20, d: 3, cv_mse: 2.9, note: 'best' }], empty: [], bad: 'x' },
  };

  it('sorts learners by test error and flags the selected one', () => {
    const rows = learnerRows(metrics);
    expect(rows.map((r) => r.name)).toEqual(['ridge', 'final', 'global_pca', 'nearest_neighbour', 'mean']);
    expect(rows[0].selected).toBe(true);
    expect(rows.filter((r) => r.selected).length).toBe(1);
    expect(rows[0].vsPca).toBeCloseTo(0.5);
    expect(rows.find((r) => r.name === 'global_pca').vsPca).toBe(null);
    expect(rows.find((r) => r.name === 'final').jitter).toEqual({ none: 0.1, ukf: 0.02 });
    expect(rows.find((r) => r.name === 'mean').jitter).toEqual({});
    expect(jitterColumns(rows)).toEqual(['none', 'ukf', 'smoother']);
    expect(jitterColumns(learnerRows({ test_mse: { a: 1 }, jitter: { a: 0.5 } }))).toEqual(['']);
    expect(otherMetrics(metrics)).toEqual({ filter: { ukf: { mse: 1 } } });
    expect(bestOf(rows, 'test')).toBe(2.5);
    expect(bestOf(rows, 'train')).toBe(0);
    expect(learnerRows(undefined)).toEqual([]);
  });

  it('turns tables into columns in first-seen order', () => {
    expect(tableColumns(metrics.tables['8.1'])).toEqual(['k', 'd', 'cv_mse', 'note']);
    const tables = metricTables(metrics);
    expect(tables.map((t) => t.name)).toEqual(['8.1']);
    expect(tables[0].rows.length).toBe(2);
  });

  it('finds the generated take of reconstruct and exaggerate jobs', () => {
    expect(spineResultTake({ type: 'spine_reconstruct', result: { take: 12 } })).toBe('12');
    expect(spineResultTake({ type: 'spine_exaggerate', result: { take: '7' } })).toBe('7');
    expect(spineResultTake({ type: 'spine_train', result: { take: 12 } })).toBe(null);
    expect(spineResultTake({ type: 'spine_exaggerate', result: {} })).toBe(null);
  });

  it('lays out exaggeration ranges per segment, angles in degrees', () => {
    const result = {
      segments: ['Hips-Spine', 'Neck-Head'],
      ranges: {
        length_ratios: [[0.9, 1.1], [1, 1]],
        angles: [[0, Math.PI / 9], [0, Math.PI / 18]],
        input: { length_ratios: [[0.95, 1.05], [1, 1]], angles: [[0, Math.PI / 18], [0, Math.PI / 18]] },
      },
    };
    const rows = rangeRows(result);
    expect(rows.map((r) => r.segment)).toEqual(['Hips-Spine', 'Neck-Head']);
    expect(rows[0].ratioGain).toBeCloseTo(2);
    expect(rows[0].angleOut[1]).toBeCloseTo(20);
    expect(rows[0].angleGain).toBeCloseTo(2);
    expect(rows[1].ratioGain).toBe(null); // a rigid segment has no range to widen
    expect(rows[1].angleGain).toBeCloseTo(1);
    expect(rows[0].axesGain).toBe(null); // no axis_angles in this result
    const withAxes = rangeRows({
      segments: ['a'],
      ranges: {
        length_ratios: [[1, 1]],
        angles: [[0.1, 0.2]],
        axis_angles: [[[0, 0.4], [-0.2, 0.2], [0, 0]]],
        input: { length_ratios: [[1, 1]], angles: [[0.1, 0.3]], axis_angles: [[[0, 0.2], [-0.1, 0.1], [0, 0]]] },
      },
    });
    expect(withAxes[0].angleGain).toBeCloseTo(0.5); // the bend angle narrowed ...
    expect(withAxes[0].axesGain).toEqual([2, 2]); // ... while both moving axes doubled
    expect(rangeRows({ ranges: { length_ratios: [[1, 2]], angles: [[0, 1]] } })[0].segment).toBe('segment 1');
    expect(rangeRows({})).toEqual([]);
    expect(rangeRows(null)).toEqual([]);
  });
});

describe('hasCapturedSpine', () => {
  it('recognises trunk markers and multi-joint BVH spines', () => {
    expect(hasCapturedSpine({ kind: 'markers', joints: ['LFWT', 'C7', 'T10', 'CLAV'] })).toBe(true);
    expect(hasCapturedSpine({ kind: 'markers', joints: ['Sub:C7', 'Sub:T10'] })).toBe(true);
    expect(hasCapturedSpine({ kind: 'markers', joints: ['LSHO', 'RSHO'] })).toBe(false);
    expect(hasCapturedSpine({ kind: 'skeleton', joints: ['Hips', 'LowerBack', 'Spine', 'Spine1', 'Neck'] })).toBe(true);
    expect(hasCapturedSpine({ kind: 'skeleton', joints: ['CC_Base_Pelvis', 'CC_Base_Spine02'] })).toBe(true);
    expect(hasCapturedSpine({ kind: 'skeleton', joints: ['Hips', 'Spine', 'Chest', 'Neck', 'Head'] })).toBe(false);
    expect(hasCapturedSpine(null)).toBe(false);
  });
});
