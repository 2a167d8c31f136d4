import { describe, expect, it } from 'vitest';
import {
  expertEffectRows,
  formatAlpha,
  formatFixed,
  formatInterval,
  formatShift,
  intervalBar,
  intervalDomain,
  strengthRows,
  tieSentence,
} from '../src/ui/analysis.js';
import { surveyPlayUrl } from '../src/api/surveys.js';
import { PREVIEW_NOTICE, expertRowStatus, isPreview } from '../src/ui/survey.js';

const STRENGTHS = {
  model: 'davidson',
  tie_parameter: 0.4213,
  ties: 7,
  comparisons: 37,
  bootstrap_resamples: 300,
  levels: [
    { alpha: 2, strength: 0.81234, ci95: [0.2, 1.4], wald_ci95: [0.3, 1.3], wins: 9, losses: 2, ties: 1 },
    { alpha: -1, strength: -0.9, ci95: [-1.6, -0.31], wald_ci95: [-1.5, -0.3], wins: 1, losses: 8, ties: 3 },
    { alpha: 0.5, strength: 0.0000004, ci95: null, wald_ci95: [-0.5, 0.5], wins: 4, losses: 4, ties: 3 },
  ],
};

describe('strengths with ties', () => {
  it('rounds to two places without negative-zero noise', () => {
    expect(formatFixed(-0.0000004)).toBe('0.00');
    expect(formatFixed(1.005e-15)).toBe('0.00');
    expect(formatFixed(0.81234)).toBe('0.81');
    expect(formatFixed(null)).toBe('—');
    expect(formatShift(0.123)).toBe('+0.12');
    expect(formatShift(-0.3)).toBe('−0.30');
    expect(formatShift(-0.001)).toBe('0.00');
    expect(formatInterval([-0.414, 0.77])).toBe('[−0.41, 0.77]');
    expect(formatInterval(null)).toBe('—');
    expect(formatAlpha(-1)).toBe('−1');
    expect(formatAlpha(0.5)).toBe('0.5');
    expect(formatAlpha(1.0000000002)).toBe('1');
  });

  it('orders the levels by alpha and draws the bootstrap interval, else the Wald one', () => {
    const rows = strengthRows(STRENGTHS);
    expect(rows.map((r) => r.alpha)).toEqual([-1, 0.5, 2]);
    expect(rows[0]).toMatchObject({ interval: [-1.6, -0.31], method: 'bootstrap', wins: 1, losses: 8, ties: 3 });
    expect(rows[1]).toMatchObject({ interval: [-0.5, 0.5], method: 'wald' });
    expect(strengthRows(null)).toEqual([]);
  });

  it('puts every bar on one scale that holds zero, the estimates and the bounds', () => {
    const rows = strengthRows(STRENGTHS);
    const [lo, hi] = intervalDomain(rows);
    expect(lo).toBeLessThan(-1.6);
    expect(hi).toBeGreaterThan(1.4);
    const bar = intervalBar(rows[2].strength, rows[2].interval, [lo, hi]);
    expect(bar.left).toBeGreaterThan(bar.zero); // [0.2, 1.4] lies right of zero
    expect(bar.left).toBeLessThan(bar.mark);
    expect(bar.left + bar.width).toBeGreaterThan(bar.mark);
    expect(bar.left + bar.width).toBeLessThanOrEqual(100);
    // an estimate beyond the scale is clamped, and no interval draws no band
    expect(intervalBar(99, null, [-1, 1])).toEqual({ mark: 100, zero: 50, left: null, width: null });
    // all-equal values still make a scale
    const flat = intervalDomain([{ strength: 0, interval: [0, 0] }]);
    expect(flat[1] - flat[0]).toBeGreaterThan(1);
  });

  it('says what the tie parameter means, and when there were no ties', () => {
    expect(tieSentence(STRENGTHS)).toContain('ν = 0.42');
    expect(tieSentence(STRENGTHS)).toContain('7 of 37 comparisons were ties');
    expect(tieSentence({ tie_parameter: 0, ties: 0, comparisons: 12 })).toContain('plain Bradley-Terry');
    expect(tieSentence(null)).toBe('');
  });

  it('lists experts whose removal changes a conclusion first, with signed shifts', () => {
    const { controls, rows } = expertEffectRows({
      rows: [
        { expert: 'ann', comparisons: 20, max_strength_shift: 0.1234, max_shift_alpha: 2, strongest_alpha: 2, slopes: { high: { slope: 1.1, shift: -0.04, trend: 'increasing' } }, changes: [], flagged: false },
        { expert: 'zed', comparisons: 240, max_strength_shift: 1.5, max_shift_alpha: -1, strongest_alpha: 2, slopes: { high: { slope: 1.9, shift: 3.1, trend: 'increasing' }, low: { slope: null, shift: null, trend: null } }, changes: ['strongest alpha -1 → 2', 'high control slope decreasing → increasing'], flagged: true },
      ],
    });
    expect(controls).toEqual(['high', 'low']);
    expect(rows.map((r) => r.expert)).toEqual(['zed', 'ann']);
    expect(rows[0]).toMatchObject({ shift: '1.50 at α −1', strongest: '2', slopes: ['+3.10 (rises)', '—'], flagged: true });
    expect(rows[0].changes).toBe('strongest alpha -1 → 2; high control slope decreasing → increasing');
    expect(rows[1]).toMatchObject({ shift: '0.12 at α 2', slopes: ['−0.04 (rises)', '—'], changes: 'none' });
    expect(expertEffectRows({ rows: [], note: 'needs answers from two or more experts' }).rows).toEqual([]);
  });
});

describe('an expert\'s own progress on the surveys list', () => {
  const survey = (state, answered, total, finished = false) => ({ state, questions: total, my_progress: { answered, total, finished } });

  it('offers Continue part-way, Start at none, nothing once finished or closed', () => {
    expect(expertRowStatus(survey('ready', 10, 34))).toEqual({ text: '10 / 34 answered', action: 'continue', finished: false });
    expect(expertRowStatus(survey('ready', 0, 34))).toMatchObject({ text: '0 / 34 answered', action: 'start' });
    expect(expertRowStatus(survey('ready', 34, 34, true))).toEqual({ text: 'Finished · 34 / 34', action: null, finished: true });
    expect(expertRowStatus(survey('closed', 34, 34, true))).toMatchObject({ text: 'Finished · 34 / 34', action: null });
    expect(expertRowStatus(survey('closed', 0, 34))).toMatchObject({ text: 'Closed', action: null });
    expect(expertRowStatus(survey('closed', 5, 34))).toMatchObject({ text: 'Closed · 5 / 34 answered', action: null });
    expect(expertRowStatus(survey('generating', 0, 0))).toMatchObject({ action: null });
  });
});

describe('a researcher\'s preview', () => {
  it('is a preview for researchers, and for admins who ask; never for experts', () => {
    expect(isPreview(['researcher'], '')).toBe(true);
    expect(isPreview(['admin'], '')).toBe(false);
    expect(isPreview(['admin'], '?preview=1')).toBe(true);
    expect(isPreview(['laban_expert'], '?preview=1')).toBe(false);
    expect(isPreview(['laban_expert', 'researcher'], '')).toBe(false);
    expect(isPreview(['laban_expert', 'researcher'], '?preview=1')).toBe(true);
    expect(isPreview([], '?preview=1')).toBe(false);
    expect(PREVIEW_NOTICE).toBe('Preview — answers are not recorded');
  });

  it('links to the player in preview', () => {
    expect(surveyPlayUrl(3, { preview: true })).toBe('/survey/3/?preview=1');
    expect(surveyPlayUrl(3)).toBe('/survey/3/');
  });
});
