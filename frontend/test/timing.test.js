import { describe, expect, it } from 'vitest';
import { advance, frameAt, referenceTrack, takeDuration } from '../src/viewer/timing.js';

describe('frameAt', () => {
  it('shows floor(t * fps) clamped to the take', () => {
    expect(frameAt(0, 100, 30)).toBe(0);
    expect(frameAt(0.5, 100, 30)).toBe(15);
    expect(frameAt(10, 100, 30)).toBe(99);
    expect(frameAt(-1, 100, 30)).toBe(0);
  });

  it('lands on frame n at t = n / fps despite float rounding', () => {
    for (const fps of [24, 29.97, 30, 60, 120]) {
      for (let n = 0; n < 500; n += 7) expect(frameAt(n / fps, 1000, fps)).toBe(n);
    }
  });

  it('keeps takes of different rates on one clock', () => {
    const t = 1.25;
    expect(frameAt(t, 300, 30)).toBe(37);
    expect(frameAt(t, 300, 120)).toBe(150);
  });
});

describe('referenceTrack', () => {
  it('is the longest take in seconds, not in frames', () => {
    const a = { frames: 240, fps: 30 }; // 8 s
    const b = { frames: 420, fps: 60 }; // 7 s
    expect(referenceTrack([a, b])).toBe(a);
    expect(takeDuration(b.frames, b.fps)).toBe(7);
  });

  it('breaks ties by the higher frame rate', () => {
    const a = { frames: 30, fps: 30 };
    const b = { frames: 60, fps: 60 };
    expect(referenceTrack([a, b])).toBe(b);
  });
});

describe('advance', () => {
  it('wraps around the duration when looping', () => {
    const r = advance(7.9, 0.2, 8, 8 - 1 / 30, true);
    expect(r.time).toBeCloseTo(0.1);
    expect(r.ended).toBe(false);
  });

  it('stops on the last frame without looping', () => {
    const last = 8 - 1 / 30;
    expect(advance(7.9, 0.2, 8, last, false)).toEqual({ time: last, ended: true });
  });
});
