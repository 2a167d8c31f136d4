import { describe, expect, it } from 'vitest';
import { AGREEMENT_SCALE, AGREEMENT_SCALES, AGREEMENT_STATS, agreementExplanation, agreementFigures, agreementLegend, agreementLevel, formatStat } from '../src/ui/agreement.js';
import { agreementRowStats } from '../src/ui/dashboard.js';

describe('the one agreement colour scale', () => {
  it('bands every statistic at Krippendorff’s 0.667 and 0.8', () => {
    expect(AGREEMENT_SCALE).toEqual({ mid: 0.667, high: 0.8 });
    expect(agreementLevel(0.8)).toBe('high');
    expect(agreementLevel(0.7999)).toBe('mid');
    expect(agreementLevel(0.667)).toBe('mid');
    expect(agreementLevel(0.666)).toBe('low');
    expect(agreementLevel(-0.56)).toBe('low');
    expect(agreementLevel('0.9')).toBe('high');
  });
  it('is one scale whatever statistic a caller names', () => {
    for (const scale of Object.values(AGREEMENT_SCALES)) expect(scale).toBe(AGREEMENT_SCALE);
    expect(AGREEMENT_SCALES.alpha.high).toBe(0.8); // the survey analysis reads it so
  });
  it('has no band for a missing statistic', () => {
    for (const v of [null, undefined, '', 'x', Number.NaN, Infinity]) expect(agreementLevel(v)).toBe('none');
  });
  it('states its thresholds in the legend', () => {
    expect(agreementLegend().map(({ level, text }) => ({ level, text }))).toEqual([
      { level: 'high', text: '≥ 0.8' },
      { level: 'mid', text: '0.667–0.8' },
      { level: 'low', text: '< 0.667' },
    ]);
    expect(agreementLegend({ ascending: true }).map((l) => l.text)).toEqual(['< 0.667', '0.667–0.8', '≥ 0.8']);
    expect(agreementLegend()[1].title).toMatch(/tentative/);
  });
});

describe('agreementFigures', () => {
  it('shows α, AC2 and r_wg together, each on the one scale', () => {
    // The paradox: experts who all rate Space Direct get a negative α but high AC2 and r_wg.
    const figures = agreementFigures({ alpha: -0.56, ac2: 0.93, rwg: 0.81 }, 3);
    expect(figures.map(({ key, label, text, level }) => ({ key, label, text, level }))).toEqual([
      { key: 'alpha', label: 'α', text: '-0.56', level: 'low' },
      { key: 'ac2', label: 'AC2', text: '0.93', level: 'high' },
      { key: 'rwg', label: 'r', text: '0.81', level: 'high' },
    ]);
    expect(figures[0].title).toBe('Krippendorff’s α -0.560, low: chance-corrected over frames, can be low or negative when ratings crowd one pole · 3 annotators');
    expect(figures[1].title).toMatch(/^Gwet’s AC2 0\.930, good: .*stable when ratings crowd one pole/);
    expect(figures[2].title).toMatch(/^r_wg 0\.810, good: within-group agreement/);
  });
  it('keeps the other statistics where α is undefined', () => {
    const [alpha, ac2, rwg] = agreementFigures({ alpha: null, ac2: 0.7, rwg: 0.76 });
    expect(alpha).toMatchObject({ text: '—', level: 'none' });
    expect(alpha.title).toMatch(/undefined: every frame holds the same values/);
    expect(ac2).toMatchObject({ text: '0.70', level: 'mid' });
    expect(rwg).toMatchObject({ text: '0.76', level: 'mid' });
    expect(rwg.title).not.toMatch(/annotators$/);
  });
  it('shows dashes without statistics', () => {
    expect(agreementFigures(undefined).map((f) => [f.text, f.level])).toEqual([
      ['—', 'none'],
      ['—', 'none'],
      ['—', 'none'],
    ]);
  });
  it('explains every statistic in one line', () => {
    const line = agreementExplanation();
    expect(line.split('\n')).toHaveLength(1);
    expect(line).toBe(
      'α (Krippendorff’s α): chance-corrected over frames, can be low or negative when ratings crowd one pole · AC2 (Gwet’s AC2): chance-corrected too, and stable when ratings crowd one pole · r (r_wg): within-group agreement of the annotators’ values against uniform ratings.',
    );
    expect(AGREEMENT_STATS.map((s) => s.key)).toEqual(['alpha', 'ac2', 'rwg']);
  });
});

describe('the dashboard’s agreement rows', () => {
  it('read one factor’s α, AC2 and r_wg, null where missing', () => {
    const row = { alpha: { space: -0.56, time: null }, ac2: { space: 0.93 }, rwg: { space: 0.81, time: 0.5 } };
    expect(agreementRowStats(row, 'space')).toEqual({ alpha: -0.56, ac2: 0.93, rwg: 0.81 });
    expect(agreementRowStats(row, 'time')).toEqual({ alpha: null, ac2: null, rwg: 0.5 });
    expect(agreementRowStats(undefined, 'flow')).toEqual({ alpha: null, ac2: null, rwg: null });
  });
});

describe('formatStat', () => {
  it('formats statistics without a negative zero', () => {
    expect(formatStat(-0.001)).toBe('0.00');
    expect(formatStat(-0.004)).toBe('0.00');
    expect(formatStat(-0)).toBe('0.00');
    expect(formatStat(-0.005)).toBe('-0.01');
    expect(formatStat(0.2)).toBe('0.20');
    expect(formatStat(-0.49)).toBe('-0.49');
    expect(formatStat(-0.04, 1)).toBe('0.0');
    expect(formatStat(null)).toBe('—');
    expect(formatStat('x')).toBe('—');
  });
});
