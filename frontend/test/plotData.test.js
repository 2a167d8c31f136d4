import { describe, expect, it } from 'vitest';
import { finiteRuns, formatTick, luminance, niceDomain, niceTicks, normalisePlot, stepDecimals, viridis } from '../src/charts/plotData.js';

describe('scale helpers', () => {
  it('picks nice ticks inside the domain', () => {
    expect(niceTicks(0, 10, 5).ticks).toEqual([0, 2, 4, 6, 8, 10]);
    expect(niceTicks(-0.5, 1.5, 8).ticks).toEqual([-0.5, -0.25, 0, 0.25, 0.5, 0.75, 1, 1.25, 1.5]);
    expect(niceTicks(0.1, 0.3, 2).ticks).toEqual([0.1, 0.2, 0.3]);
    expect(niceTicks(5, 5).ticks.length).toBeGreaterThan(1); // degenerate domain widened
  });

  it('expands domains to whole steps', () => {
    expect(niceDomain(0.13, 0.97)).toEqual([0, 1]);
    expect(niceDomain(-3.2, 7.9)).toEqual([-4, 8]);
  });

  it('writes ticks with the decimals the step needs', () => {
    expect(stepDecimals(0.25)).toBe(2);
    expect(stepDecimals(2.5)).toBe(1);
    expect(stepDecimals(5)).toBe(0);
    expect(formatTick(0.25, 0.25)).toBe('0.25');
    expect(formatTick(7.5, 2.5)).toBe('7.5');
    expect(formatTick(1, 0.25)).toBe('1.00');
    expect(formatTick(1e-17, 0.1)).toBe('0');
    expect(formatTick(20000, 5000)).toBe('20,000');
    expect(formatTick(2e7, 1e7)).toBe('2e+7');
  });

  it('maps viridis ends and picks readable ink', () => {
    expect(viridis(0)).toBe('#440154');
    expect(viridis(1)).toBe('#fde725');
    expect(viridis(-3)).toBe('#440154');
    expect(luminance('#fde725')).toBeGreaterThan(0.5);
    expect(luminance('#440154')).toBeLessThan(0.1);
  });

  it('splits runs at gaps', () => {
    const v = [1, NaN, 2, 3, NaN];
    expect(finiteRuns(v.length, (i) => Number.isFinite(v[i]))).toEqual([[0, 0], [2, 3]]);
  });
});

describe('normalisePlot', () => {
  it('normalises a line plot with a band and default colours', () => {
    const p = normalisePlot({
      id: 'speed',
      title: 'Speed',
      kind: 'line',
      x_label: 't',
      y_label: 'v',
      series: [{ name: 'a', x: [0, 1, 2], y: [1, 2, 3], band: { lower: [0.5, 1.5, 2.5], upper: [1.5, 2.5, 3.6] } }],
    });
    expect(p.kind).toBe('line');
    expect(p.xDomain).toEqual([0, 2]);
    expect(p.yDomain[0]).toBeLessThanOrEqual(0.5);
    expect(p.yDomain[1]).toBeGreaterThanOrEqual(3.6);
    expect(p.series[0].color).toMatch(/^#/);
    expect(p.series[0].band.upper).toEqual([1.5, 2.5, 3.6]);
    expect(p.warnings).toEqual([]);
    expect(p.empty).toBe(false);
  });

  it('turns bad samples into gaps and truncates mismatched lengths with a warning', () => {
    const p = normalisePlot({ kind: 'scatter', series: [{ name: 's', x: [0, 1, 2, 3], y: [1, null, 'x', 4, 5] }] });
    expect(p.series[0].n).toBe(4);
    expect(Number.isNaN(p.series[0].y[1])).toBe(true);
    expect(Number.isNaN(p.series[0].y[2])).toBe(true);
    expect(p.warnings[0]).toMatch(/lengths 4\/5/);
    expect(p.xDomain[0]).toBeLessThan(0); // scatter pads
  });

  it('uses indices when x is missing and falls back to a line for unknown kinds', () => {
    const p = normalisePlot({ kind: 'pie', series: [{ y: [3, 4] }] }, 2);
    expect(p.kind).toBe('line');
    expect(p.series[0].x).toEqual([0, 1]);
    expect(p.id).toBe('plot-3');
    expect(p.warnings[0]).toMatch(/unknown kind/);
  });

  it('builds bar categories from x_ticks and includes zero', () => {
    const p = normalisePlot({ kind: 'bar', x_ticks: ['a', 'b'], series: [{ name: 'n', x: [0, 1], y: [3, 5] }] });
    expect(p.categories.map((c) => c.label)).toEqual(['a', 'b']);
    expect(p.yDomain[0]).toBe(0);
    expect(p.xDomain).toEqual([-0.5, 1.5]);
  });

  it('reads heatmaps: ragged rows padded, z range, tick count warnings', () => {
    const p = normalisePlot({ kind: 'heatmap', z: [[1, 2], [3]], x_ticks: ['a', 'b'], y_ticks: ['r1'] });
    expect(p.z).toHaveLength(2);
    expect(Number.isNaN(p.z[1][1])).toBe(true);
    expect(p.zDomain).toEqual([1, 3]);
    expect(p.warnings).toEqual(['1 y ticks for 2 rows']);
    expect(normalisePlot({ kind: 'heatmap', z: [] }).empty).toBe(true);
  });

  it('never throws on junk', () => {
    expect(normalisePlot(null).empty).toBe(true);
    expect(normalisePlot({ series: 'nope' }).series).toEqual([]);
  });
});
