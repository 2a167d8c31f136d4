import { describe, expect, it } from 'vitest';
import { niceTicks, normalisePlot } from '../src/charts/plotData.js';
import { plotSvg } from '../src/charts/svgChart.js';
import { dayRange, roleNotice, formatBytes, formatHours, headlineMetrics, jobsPerDayPlot, motionTile, storageSummary, surveyCompletion, takesBySourcePlot, workerStatus } from '../src/ui/dashboard.js';

describe('dashboard formatting', () => {
  it('formats bytes in binary units', () => {
    expect(formatBytes(0)).toBe('0 B');
    expect(formatBytes(1536)).toBe('1.5 KB');
    expect(formatBytes(3 * 1024 ** 3)).toBe('3.0 GB');
    expect(formatBytes(250e9)).toBe('233 GB');
    expect(formatBytes(null)).toBe('0 B');
    expect(formatBytes('x')).toBe('—');
  });
  it('formats hours', () => {
    expect(formatHours(0.5)).toBe('30 min');
    expect(formatHours(0.05)).toBe('3 min');
    expect(formatHours(10 / 3600)).toBe('10 s');
    expect(formatHours(6.372)).toBe('6.4 h');
    expect(formatHours(1234.5)).toBe('1,235 h');
  });
  it('counts only captured takes as motion captured', () => {
    const t = motionTile({ hours_of_motion: 0.038, hours_captured: 0.0185 });
    expect(t.label).toBe('Motion captured');
    expect(t.value).toBe('1 min');
    expect(t.sub).toBe('of 2 min in all takes');
    expect(motionTile({ hours_of_motion: 0.01 }).value).toBe('0 s'); // synthetic only
    expect(motionTile(undefined).sub).toBe('of 0 s in all takes');
  });
});

describe('dashboard plots', () => {
  it('fills a day range', () => {
    expect(dayRange('2024-03-02', 3)).toEqual(['2024-02-29', '2024-03-01', '2024-03-02']);
    expect(dayRange('nope')).toEqual([]);
  });
  it('builds a stacked per-day plot in state order with empty days', () => {
    const p = jobsPerDayPlot(
      [
        { day: '2024-05-01', state: 'failed', n: 2 },
        { day: '2024-05-01', state: 'succeeded', n: 3 },
        { day: '2024-05-03', state: 'succeeded', n: 1 },
        { day: '2024-05-03', state: 'weird', n: 1 },
      ],
      { today: '2024-05-04', days: 4 },
    );
    expect(p.stacked).toBe(true);
    expect(p.x_ticks).toEqual(['05-01', '05-02', '05-03', '05-04']);
    expect(p.series.map((s) => s.name)).toEqual(['succeeded', 'failed', 'weird']);
    expect(p.series[0].y).toEqual([3, 0, 1, 0]);
    expect(p.y_range).toEqual([0, 5]); // whole jobs: ticks 0..5, not 0.5, 1.0 ...
    const quiet = jobsPerDayPlot([{ day: '2024-05-01', state: 'succeeded', n: 3 }], { today: '2024-05-02', days: 2 });
    const domain = normalisePlot(quiet).yDomain;
    expect(domain).toEqual([0, 5]);
    expect(Number.isInteger(niceTicks(...domain, 5).step)).toBe(true);
    expect(p.series[1].y).toEqual([2, 0, 0, 0]);
    const n = normalisePlot(p);
    expect(n.stacked).toBe(true);
    expect(n.yDomain[1]).toBeGreaterThanOrEqual(5); // the stack, not the tallest piece
    const svg = plotSvg({ ...n, domId: 't' }, { width: 400, height: 200 });
    expect((svg.match(/<rect [^>]*><title>/g) || []).length).toBe(4); // zero pieces are not drawn
  });
  it('builds takes by source, largest first', () => {
    const p = takesBySourcePlot({ generated: 3, captured: 10, synthetic: 1 });
    expect(p.x_ticks).toEqual(['captured', 'generated', 'synthetic']);
    expect(p.series.map((s) => s.y[0])).toEqual([10, 3, 1]);
    expect(normalisePlot(p).empty).toBe(false);
    expect(normalisePlot(takesBySourcePlot({})).empty).toBe(true);
  });
});

describe('dashboard summaries', () => {
  it('picks headline metrics in order, else the first numbers', () => {
    expect(headlineMetrics({ cv_accuracy: 0.8, accuracy: 0.9, confusion: [[1]] })).toEqual([
      { key: 'accuracy', value: 0.9 },
      { key: 'cv_accuracy', value: 0.8 },
    ]);
    expect(headlineMetrics({ loss: 0.3, note: 'x' })).toEqual([{ key: 'loss', value: 0.3 }]);
    expect(headlineMetrics(null)).toEqual([]);
    // Per-learner errors (a spine model) are shown for the learner the model uses.
    expect(headlineMetrics({ selected: 'final', test_mse: { final: 25.5, mean: 92 }, train_mse: { final: 8.6 }, frames: { train: 900 } })).toEqual([
      { key: 'test_mse (final)', value: 25.5 },
      { key: 'train_mse (final)', value: 8.6 },
    ]);
    expect(headlineMetrics({ selected: 'ridge', test_mse: { final: 25.5 } })).toEqual([]);
  });
  it('reports worker health', () => {
    expect(workerStatus({ reachable: true, workers: ['a', 'b'], count: 2 })).toMatchObject({ ok: true, label: '2 workers' });
    expect(workerStatus({ reachable: true, workers: ['a'] }).label).toBe('1 worker');
    expect(workerStatus({ reachable: true, workers: [], count: 0 })).toMatchObject({ ok: false, label: 'no worker answered' });
    expect(workerStatus({ reachable: false, workers: [], error: 'OperationalError: refused' })).toMatchObject({ ok: false, detail: 'OperationalError: refused' });
  });
  it('summarises storage and survey completion', () => {
    const s = storageSummary({ media_bytes: 1024, disk_total: 100, disk_free: 25 });
    expect(s.media).toBe('1.0 KB');
    expect(s.usedFraction).toBeCloseTo(0.75);
    expect(storageSummary({}).usedFraction).toBeNull();
    expect(surveyCompletion({ questions: 10, experts: [{ answered: 10 }, { answered: 5 }] })).toBeCloseTo(0.75);
    expect(surveyCompletion({ questions: 0, experts: [] })).toBe(0);
  });
});

describe('dashboard role notice', () => {
  it('names the role a Laban expert has and links the pages they can use', () => {
    const n = roleNotice(['laban_expert']);
    expect(n.text).toBe('The dashboard is for researchers and admins; you are signed in as a Laban expert.');
    expect(n.links.map((l) => l.href)).toEqual(['/takes/', '/surveys/']);
    expect(roleNotice(['viewer']).text).toContain('signed in as a viewer');
    expect(roleNotice(['viewer']).links.map((l) => l.href)).toEqual(['/takes/']);
  });
  it('only an account without a role is sent to a lab admin', () => {
    expect(roleNotice([]).title).toBe('No role assigned');
    expect(roleNotice(undefined).kind).toBe('none');
    expect(roleNotice(['researcher']).kind).toBe('error');
  });
});
