import { describe, expect, it } from 'vitest';
import { contrastOnWhite, formatSignificant, labelLines, MIN_CONTRAST, normalisePlot, readableOnWhite, readableSeriesColors, SERIES_COLORS } from '../src/charts/plotData.js';
import { plotSvg } from '../src/charts/svgChart.js';

const draw = (raw, size = { width: 520, height: 280 }) => {
  const plot = normalisePlot(raw);
  plot.domId = 't';
  return plotSvg(plot, size);
};
const texts = (svg, cls) => [...svg.matchAll(new RegExp(`<text[^>]*class="${cls}"[^>]*>(.*?)</text>`, 'g'))].map((m) => m[1]);

describe('significant-digit labels', () => {
  it('keeps small values readable instead of "0.00"', () => {
    expect(formatSignificant(0.0003328)).toBe('3.3e-4');
    expect(formatSignificant(0.001447)).toBe('0.0014');
    expect(formatSignificant(0.02463)).toBe('0.025');
    expect(formatSignificant(0.0001)).toBe('1e-4');
    expect(formatSignificant(3)).toBe('3');
    expect(formatSignificant(1234.5)).toBe('1,235');
    expect(formatSignificant(0.8333, 3)).toBe('0.833');
    expect(formatSignificant(0)).toBe('0');
  });

  it('prints band energies of 1e-4..1e-3 in heatmap cells as non-zero numbers', () => {
    const svg = draw({ kind: 'heatmap', z: [[0.0003328, 0.001447, 0.007772], [0.0001816, 0.0007065, 0.02463]], x_ticks: ['L0', 'L1', 'L2'], y_ticks: ['a', 'b'] }, { width: 520, height: 300 });
    const cells = [...svg.matchAll(/dominant-baseline="central"[^>]*>([^<]+)</g)].map((m) => m[1]);
    expect(cells).toHaveLength(6);
    expect(cells).not.toContain('0.00');
    expect(cells).toContain('3.3e-4');
    expect(cells).toContain('0.025');
  });

  it('still prints confusion-matrix counts as integers', () => {
    const svg = draw({ kind: 'heatmap', z: [[3, 0], [0, 3]] });
    const cells = [...svg.matchAll(/dominant-baseline="central"[^>]*>([^<]+)</g)].map((m) => m[1]);
    expect(cells).toEqual(['3', '0', '0', '3']);
  });
});

describe('series colours on white', () => {
  it('has a palette where every colour reaches 3:1 contrast', () => {
    for (const c of SERIES_COLORS) expect(contrastOnWhite(c)).toBeGreaterThanOrEqual(MIN_CONTRAST);
    expect(new Set(SERIES_COLORS).size).toBe(SERIES_COLORS.length);
  });

  it('darkens or replaces pale data colours (the bands plot: L3 was #cae9ff) and keeps good ones', () => {
    const bands = ['#1b4965', '#5fa8d3', '#62b6cb', '#cae9ff', '#f4a259', '#e76f51', '#111111'];
    const out = readableSeriesColors(bands);
    for (const c of out) expect(contrastOnWhite(c)).toBeGreaterThanOrEqual(MIN_CONTRAST);
    expect(out[0]).toBe('#1b4965');
    expect(out[5]).toBe('#e76f51');
    expect(out[6]).toBe('#111111');
    expect(new Set(out).size).toBe(bands.length);
    expect(readableOnWhite('#cae9ff')).not.toBe('#cae9ff');
    expect(readableOnWhite('red')).toBe('red');
  });

  it('keeps equal colours equal (a plot coloured by class on purpose)', () => {
    const out = readableSeriesColors(['#f4a259', '#f4a259', '#2e86ab']);
    expect(out[0]).toBe(out[1]);
    expect(out[2]).toBe('#2e86ab');
  });

  it('applies to line plots but leaves bar colours (job states) alone', () => {
    const line = normalisePlot({ kind: 'line', series: [{ name: 'L3', y: [1, 2], color: '#cae9ff' }] });
    expect(contrastOnWhite(line.series[0].color)).toBeGreaterThanOrEqual(MIN_CONTRAST);
    const bar = normalisePlot({ kind: 'bar', series: [{ name: 'queued', x: [0], y: [1], color: '#d0d5dd' }] });
    expect(bar.series[0].color).toBe('#d0d5dd');
  });
});

describe('axis titles that are longer than the axis', () => {
  it('wraps a take name + "frame" at "_" / "-" and keeps every character when it fits on two lines', () => {
    const label = 'dataset-2_raise-up-both-hands_active_001 frame';
    const lines = labelLines(label, 230);
    expect(lines).toHaveLength(2);
    expect(lines.join('')).toBe(label);
    for (const l of lines) expect(l.length * 12 * 0.56).toBeLessThanOrEqual(230);
  });

  it('shortens the middle of what does not fit, keeping the start and the unit', () => {
    const [line] = labelLines('mean squared control-point error (cm² for metres)', 120, { maxLines: 1 });
    expect(line).toContain('…');
    expect(line.startsWith('mean')).toBe(true);
    expect(line.endsWith('metres)')).toBe(true);
    expect(line.length * 12 * 0.56).toBeLessThanOrEqual(120);
  });

  it('draws a long y title on two lines inside the plot height, with the full text as a tooltip', () => {
    const yLabel = 'mean squared control-point error (cm² for metres)';
    const svg = draw({ kind: 'bar', x_ticks: ['mean', 'ridge'], y_label: yLabel, x_label: 'learner', series: [{ name: 'test', x: [0, 1], y: [90, 50] }] }, { width: 520, height: 280 });
    const title = svg.match(/<text class="y-title"[^>]*>(.*?)<\/text>/)[1];
    expect(title).toContain(`<title>${yLabel}</title>`);
    const spans = [...title.matchAll(/<tspan[^>]*>(.*?)<\/tspan>/g)].map((m) => m[1]);
    expect(spans.length).toBe(2);
    expect(spans.join(' ').replace(/\s+/g, ' ')).toBe(yLabel);
    // the plot area starts right of both title lines and the tick labels
    const left = Number(svg.match(/<rect x="(\d+)" y="10"/)[1]);
    expect(left).toBeGreaterThan(12 + 14 + 20);
  });

  it('keeps a short y title on one line as before', () => {
    const svg = draw({ kind: 'line', y_label: 'score', series: [{ y: [1, 2, 3] }] });
    expect([...svg.matchAll(/<tspan/g)]).toHaveLength(1);
    expect(texts(svg, 'y-title')[0]).toContain('score');
  });
});

describe('threshold rules', () => {
  it('draws a labelled horizontal rule at the threshold', () => {
    const svg = draw({ kind: 'line', threshold: 383, series: [{ name: 'a', x: [0, 1, 2], y: [300, 450, 320] }] });
    const rule = svg.match(/<line class="ref-rule"[^>]*y1="([\d.]+)" y2="([\d.]+)"/);
    expect(rule).not.toBeNull();
    expect(rule[1]).toBe(rule[2]);
    expect(texts(svg, 'ref-label')).toEqual(['threshold 383']);
  });

  it('keeps the plain dotted ref_y line of the survey analysis unlabelled', () => {
    const svg = draw({ kind: 'line', ref_y: 0.5, y_range: [0, 1], series: [{ y: [0.2, 0.8] }] });
    expect(svg).not.toContain('ref-rule');
    expect(svg).toContain('stroke-dasharray="2 3"');
  });
});
