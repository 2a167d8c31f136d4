import { describe, expect, it } from 'vitest';
import { gapStripLayout, gapSummary, stripRowHeight } from '../src/ui/gapStrip.js';

const report = {
  frame_count: 200,
  rate: 100,
  fraction_missing: 0.0275,
  markers: [
    { label: 'LFHD', fraction_missing: 0, gap_count: 0, longest_s: 0, gaps: [] },
    {
      label: 'RFHD',
      fraction_missing: 0.055,
      gap_count: 2,
      longest_s: 0.1,
      gaps: [
        { start: 50, length: 10, start_s: 0.5, length_s: 0.1, edge: false },
        { start: 199, length: 1, start_s: 1.99, length_s: 0.01, edge: true },
      ],
    },
  ],
};

describe('gap strip', () => {
  it('places each gap on its marker row, scaled to the strip width', () => {
    const layout = gapStripLayout(report, { width: 400, rowHeight: 4 });
    expect(layout.height).toBe(8);
    expect(layout.rects).toHaveLength(2);
    expect(layout.rects[0]).toMatchObject({ x: 100, y: 4, w: 20, h: 4, marker: 'RFHD', edge: false });
  });

  it('keeps a one-frame dropout at least one pixel wide', () => {
    const layout = gapStripLayout(report, { width: 100, rowHeight: 3 });
    expect(layout.rects[1].w).toBe(1);
    expect(layout.rects[1].edge).toBe(true);
  });

  it('summarises the report in one line', () => {
    expect(gapSummary(report)).toBe('1 of 2 markers have gaps · 2.8 % missing · longest 0.10 s (RFHD)');
    expect(gapSummary({ markers: [report.markers[0]] })).toBe('no gaps in 1 markers');
  });
});

describe('strip row height', () => {
  it('keeps tall marker sets within about 120 px and short ones readable', () => {
    expect(stripRowHeight(80)).toBe(1);
    expect(stripRowHeight(41)).toBe(2);
    expect(stripRowHeight(10)).toBe(4);
  });
});
