import { describe, expect, it } from 'vitest';
import { normalisePlot, SERIES_COLORS } from '../src/charts/plotData.js';
import { adaptJobPlots, thresholdFromNote } from '../src/ui/jobPlots.js';
import { classificationRows, hasGeneratedTakes, humanizeKey, resultTakeIds, takeIdOf } from '../src/ui/jobs.js';

// intensity_classify's result as workers/jobs/laban.py writes it.
const classify = {
  type: 'intensity_classify',
  result: {
    model: 1,
    takes: [
      { take: 12, label: 'high', high_fraction: 0.8333 },
      { take: 13, label: 'high', high_fraction: 0.6 },
      { take: 14, label: 'low', high_fraction: 0.1, n_moving: 40 },
    ],
  },
};

describe('result.takes in both shapes', () => {
  it('takes ids from a list of ids or of per-take records', () => {
    expect(resultTakeIds({ takes: [22, 23, '24'] })).toEqual(['22', '23', '24']);
    expect(resultTakeIds(classify.result)).toEqual(['12', '13', '14']);
    expect(resultTakeIds({ takes: [{ take: 5 }, { take: 5 }, { label: 'x' }, null, '[object Object]'] })).toEqual(['5']);
    expect(resultTakeIds({})).toEqual([]);
    expect(takeIdOf({ take: 7 })).toBe('7');
    expect(takeIdOf({})).toBeNull();
  });

  it('treats only a list of ids as generated takes', () => {
    expect(hasGeneratedTakes({ takes: [22, 23] })).toBe(true);
    expect(hasGeneratedTakes(classify.result)).toBe(false);
    expect(hasGeneratedTakes({ takes: [] })).toBe(false);
  });

  it('turns intensity_classify verdicts into table rows', () => {
    const rows = classificationRows(classify.result);
    expect(rows.map((r) => [r.take, r.label, r.highFraction, r.moving])).toEqual([
      ['12', 'high', 0.8333, null],
      ['13', 'high', 0.6, null],
      ['14', 'low', 0.1, 40],
    ]);
    expect(classificationRows({ takes: [1, 2] })).toEqual([]);
    expect(classificationRows({ takes: [{ take: 1, label: 'low', score: 0.2, extra: { a: 1 } }] })[0].extra).toEqual({ score: 0.2 });
  });
});

describe('humanised keys', () => {
  it('writes known abbreviations and units properly', () => {
    expect(humanizeKey('mse_train_cm2')).toBe('MSE train cm²');
    expect(humanizeKey('cv')).toBe('CV');
    expect(humanizeKey('ukf')).toBe('UKF');
    expect(humanizeKey('cv_accuracy')).toBe('CV accuracy');
    expect(humanizeKey('test_mse (final)')).toBe('Test MSE (final)');
    expect(humanizeKey('rts_smoother')).toBe('RTS smoother');
    expect(humanizeKey('pca_dims')).toBe('PCA dims');
    expect(humanizeKey('lda-dtw-nn')).toBe('LDA DTW NN');
    expect(humanizeKey('jitter_pelvis_frame')).toBe('Jitter pelvis frame');
    expect(humanizeKey('mean_abs_error')).toBe('Mean abs error');
    expect(humanizeKey('')).toBe('');
  });
});

describe('job plot adaptations', () => {
  const scores = {
    id: 'scores',
    kind: 'line',
    series: [
      { name: 'bow_active → high', x: [0, 1], y: [1, 2], color: '#e4572e' },
      { name: 'bow_normal → high', x: [0, 1], y: [2, 1], color: '#e4572e' },
      { name: 'bow_tired', x: [0, 1], y: [-1, -2], color: '#2e86ab' },
    ],
  };

  it('colours intensity_classify score lines per take, labels them and keeps the threshold', () => {
    const [p] = adaptJobPlots(classify, [scores]);
    expect(p.series.map((s) => s.color)).toEqual(SERIES_COLORS.slice(0, 3));
    expect(new Set(p.series.map((s) => s.color)).size).toBe(3);
    expect(p.series.map((s) => s.name)).toEqual(['bow_active → high', 'bow_normal → high', 'bow_tired (low)']);
    const n = normalisePlot(p);
    expect(n.refY).toBe(0);
    expect(n.refLabel).toMatch(/threshold/);
    expect(scores.series[0].color).toBe('#e4572e'); // the API data is not modified
  });

  it('draws the intensity_train projection threshold that only the note carries', () => {
    expect(thresholdFromNote('threshold 383')).toBe(383);
    expect(thresholdFromNote('threshold = -1.5e-3')).toBe(-0.0015);
    expect(thresholdFromNote('selected: final')).toBeNull();
    const projection = { id: 'projection', kind: 'line', note: 'threshold 383', series: [{ name: 'a', x: [0, 1], y: [420, 450] }] };
    const [p] = adaptJobPlots({ type: 'intensity_train' }, [projection]);
    const n = normalisePlot(p);
    expect(n.refY).toBe(383);
    expect(n.refLabel).toBe('threshold 383');
    // the axis reaches the threshold even when every line is above it
    expect(n.yDomain[0]).toBeLessThanOrEqual(383);
    // other jobs' plots are left alone
    expect(adaptJobPlots({ type: 'bands' }, [projection])[0]).toBe(projection);
  });
});
