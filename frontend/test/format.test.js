import { describe, expect, it } from 'vitest';
import { formatClock, formatFps, parseIdList, sourceBadge, viewerUrl } from '../src/ui/format.js';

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
