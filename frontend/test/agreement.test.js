import { describe, expect, it } from 'vitest';
import { AGREEMENT_SCALES, agreementFigure, agreementLegend, agreementLevel, formatStat } from '../src/ui/agreement.js';

describe('the one agreement colour scale', () => {
  it('bands Krippendorff’s α at 0.667 and 0.8', () => {
    expect(agreementLevel(0.8)).toBe('high');
    expect(agreementLevel(0.7999)).toBe('mid');
    expect(agreementLevel(0.667)).toBe('mid');
    expect(agreementLevel(0.666)).toBe('low');
    expect(agreementLevel(-0.3)).toBe('low');
    expect(agreementLevel('0.9')).toBe('high');
  });
  it('bands r_wg at 0.7 and 0.9', () => {
    expect(agreementLevel(0.9, 'rwg')).toBe('high');
    expect(agreementLevel(0.85, 'rwg')).toBe('mid');
    expect(agreementLevel(0.7, 'rwg')).toBe('mid');
    expect(agreementLevel(0.69, 'rwg')).toBe('low');
  });
  it('has no band for a missing statistic', () => {
    for (const v of [null, undefined, '', 'x', Number.NaN, Infinity]) expect(agreementLevel(v)).toBe('none');
  });
  it('states its thresholds in the legend', () => {
    expect(agreementLegend()).toEqual([
      { level: 'high', text: 'α ≥ 0.8' },
      { level: 'mid', text: '0.667–0.8' },
      { level: 'low', text: '< 0.667' },
    ]);
    expect(agreementLegend('alpha', { ascending: true }).map((l) => l.text)).toEqual(['α < 0.667', '0.667–0.8', '≥ 0.8']);
    expect(agreementLegend('rwg')[0].text).toBe(`r ≥ ${AGREEMENT_SCALES.rwg.high}`);
  });
});

describe('agreementFigure', () => {
  it('shows α where it is defined', () => {
    expect(agreementFigure(0.85, 0.2, 3)).toEqual({ text: '0.85', level: 'high', title: 'Krippendorff’s α (interval), 3 annotators' });
    expect(agreementFigure(0.7, 0.99)).toMatchObject({ text: '0.70', level: 'mid' });
  });
  it('shows r_wg, marked "r" and on its own scale, where α is undefined', () => {
    const r = agreementFigure(null, 0.99, 3);
    expect(r).toMatchObject({ text: 'r 0.99', level: 'high' });
    expect(r.title).toMatch(/undefined/);
    expect(agreementFigure(null, 0.76).level).toBe('mid');
    expect(agreementFigure(undefined, 0.43).level).toBe('low');
  });
  it('shows a dash without either', () => {
    expect(agreementFigure(null, null)).toMatchObject({ text: '—', level: 'none' });
    expect(agreementFigure(undefined, undefined, 2).title).toBe('2 annotators');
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
