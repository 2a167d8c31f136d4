import { describe, expect, it } from 'vitest';
import { columnFormat, decimalsFor, formatClock, formatFixed, formatFps, formatGain, formatRange, parseIdList, repeatedParamKeys, sourceBadge, viewerUrl } from '../src/ui/format.js';
import { RANGE_RESOLUTION, rangeRows } from '../src/ui/spineJobs.js';

describe('format helpers', () => {
  it('formats durations as m:ss.s', () => {
    expect(formatClock(83.4)).toBe('1:23.4');
    expect(formatClock(0)).toBe('0:00.0');
    expect(formatClock(3723)).toBe('1:02:03.0');
    expect(formatClock(4.1, 2)).toBe('0:04.10');
  });

  it('carries a value that rounds up to the next minute or hour instead of showing :60', () => {
    // frame 1800 of a 30.00003 fps capture (Bandai Namco BVH frame time 0.0333333)
    expect(formatClock(1800 / 30.00003)).toBe('1:00.0');
    expect(formatClock(3599.97)).toBe('1:00:00.0');
    expect(formatClock(59.996, 2)).toBe('1:00.00');
    expect(formatClock(119.6, 0)).toBe('2:00');
    expect(formatClock(59.94)).toBe('0:59.9');
  });

  it('formats frame rates without trailing zeros', () => {
    expect(formatFps(30)).toBe('30');
    expect(formatFps(29.97)).toBe('29.97');
    expect(formatFps(59.9400)).toBe('59.94');
  });

  it('badges only non-captured sources', () => {
    expect(sourceBadge('captured')).toBe('');
    expect(sourceBadge('synthetic')).toBe('synthetic');
    expect(sourceBadge('generated')).toBe('generated');
  });

  it('parses the ?takes= list', () => {
    expect(parseIdList('1, 2,,2,x y,3')).toEqual(['1', '2', '3']);
    expect(viewerUrl(['1', '2'])).toBe('/viewer/?takes=1,2');
  });
});

describe('frame rates from float headers', () => {
  it('rounds binary noise away (the annotate header showed 30.000030000029998 fps)', () => {
    expect(formatFps(30.000030000029998)).toBe('30');
    expect(formatFps(119.88)).toBe('119.88');
    expect(formatFps(Number.NaN)).toBe('—');
  });
});

describe('result table numbers', () => {
  it('shows a value below its display precision as 0, never an exponent', () => {
    expect(formatFixed(6.437e-15, 0.001)).toBe('0.000');
    expect(formatFixed(-3e-6, 0.1, '°')).toBe('0.0°');
    expect(formatFixed(1.23456, 0.001)).toBe('1.235');
    expect(formatFixed(12.345, 0.1, '°')).toBe('12.3°');
    expect(formatFixed(null, 0.1)).toBe('—');
    expect(decimalsFor(0.001)).toBe(3);
    expect(decimalsFor(10)).toBe(0);
  });

  it('formats ranges with their unit and refuses a gain over a range narrower than its precision', () => {
    expect(formatRange([6.437e-15, 3.158e-6], 0.001)).toBe('0.000 – 0.000');
    expect(formatRange([0, 12.34], 0.1, '°')).toBe('0.0° – 12.3°');
    expect(formatRange(null, 0.1)).toBe('—');
    expect(formatGain(2.76, 3.158e-6, 0.001)).toBe('—');
    expect(formatGain(2.764, 0.2, 0.001)).toBe('2.76×');
    expect(formatGain(null, 0.2, 0.001)).toBe('—');
  });

  it('formats a column at one precision: noise beside real values reads 0', () => {
    const f = columnFormat([0.5123, 1e-15, 0.0123]);
    expect([0.5123, 1e-15, 0.0123].map(f)).toEqual(['0.5123', '0', '0.0123']);
    const big = columnFormat([1234.5678, 2.5]);
    expect(big(1234.5678)).toBe('1235');
    expect(big(2.5)).toBe('3');
    expect(columnFormat([3, 12000])(12000)).toBe('12,000');
    expect(columnFormat([0, 0])(0)).toBe('0');
    // A column of tiny values is tiny on purpose (an MSE in m²): exponents, all alike.
    const tiny = columnFormat([3.2e-8, 1.1e-7]);
    expect(tiny(3.2e-8)).toBe('3.200e-8');
    expect(tiny(1e-20)).toBe('0');
    expect(f(null)).toBe('—');
  });

  it('finds the result keys that only repeat the params', () => {
    const params = { low_take: 3, high_take: 4, alphas: [-1, 0.5, 2], timing: 'blend', feet: 'contact' };
    const result = { takes: [9, 10, 11], alphas: [-1.0, 0.5, 2.0], low_take: 3, high_take: 4, timing: 'blend', feet: { mode: 'contact' }, alignment: {} };
    expect(repeatedParamKeys(result, params).sort()).toEqual(['alphas', 'high_take', 'low_take', 'timing']);
    expect(repeatedParamKeys(result, null)).toEqual([]);
  });

  it('gives spine_exaggerate no gain for a rigid segment whose range is rounding noise', () => {
    const rows = rangeRows({
      segments: ['Hips-Spine'],
      ranges: {
        length_ratios: [[1 - 1e-6, 1 + 2e-6]],
        angles: [[0, 0.2]],
        input: { length_ratios: [[6.437e-15, 3.158e-6]], angles: [[0, 0.1]] },
      },
    });
    expect(rows[0].ratioGain).toBe(null);
    expect(rows[0].angleGain).toBeCloseTo(2);
    expect(RANGE_RESOLUTION.ratio).toBe(0.001);
  });
});

describe('column precision', () => {
  it('drops the trailing zeros every value of a column shares', () => {
    const alphas = columnFormat([-1.25, 0.5, 1.75, 2]);
    expect([-1.25, 0.5, 1.75, 2].map(alphas)).toEqual(['-1.25', '0.50', '1.75', '2.00']);
    const drop = columnFormat([0.0813, 0, 0.0235]);
    expect([0.0813, 0, 0.0235].map(drop)).toEqual(['0.0813', '0', '0.0235']);
  });
});
