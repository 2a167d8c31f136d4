/**
 * One global clock in seconds for all takes. Each take shows floor(t * fps), clamped to
 * its last frame; the loop length is the longest take. Pure functions, no three.js.
 */

// Guards floor() against t = n / fps landing a hair below n after float rounding.
const EPS = 1e-7;

export function takeDuration(frames, fps) {
  return frames > 0 && fps > 0 ? frames / fps : 0;
}

export function frameAt(time, frames, fps) {
  if (frames <= 0) return 0;
  const f = Math.floor(time * fps + EPS);
  return Math.min(Math.max(f, 0), frames - 1);
}

/** Time at which `frame` of a take starts. */
export function timeOfFrame(frame, fps) {
  return frame / fps;
}

/**
 * The reference track sets the scrubber's frame numbers: the longest take (ties go to the
 * higher frame rate so stepping never skips frames of any take of that length).
 * @param {{frames:number, fps:number}[]} tracks
 */
export function referenceTrack(tracks) {
  let best = null;
  for (const track of tracks) {
    const d = takeDuration(track.frames, track.fps);
    const bd = best ? takeDuration(best.frames, best.fps) : -1;
    if (d > bd + EPS || (Math.abs(d - bd) <= EPS && track.fps > best.fps)) best = track;
  }
  return best;
}

/**
 * Advance the clock. The last instant shown is the start of the reference's last frame:
 * without looping, playback stops there; with looping, it wraps to 0 after the full
 * duration (so the last frame is shown for its full 1/fps).
 * @returns {{time:number, ended:boolean}}
 */
export function advance(time, delta, duration, lastFrameTime, loop) {
  if (duration <= 0) return { time: 0, ended: true };
  let next = time + delta;
  if (loop) {
    next %= duration;
    if (next < 0) next += duration;
    return { time: next, ended: false };
  }
  if (next >= lastFrameTime) return { time: lastFrameTime, ended: delta > 0 };
  if (next < 0) return { time: 0, ended: false };
  return { time: next, ended: false };
}

/**
 * Compare: a take's own clock at global time `time` when it starts `offset` seconds later
 * (negative: earlier) and plays at `rate` times its speed. Pure mapping; frameAt clamps it.
 */
export function takeTime(time, { offset = 0, rate = 1 } = {}) {
  const r = rate > 0 ? rate : 1;
  return (time - (Number(offset) || 0)) * r;
}

/** Global time at which a take's own time `local` is shown (takeTime's inverse). */
export function globalTime(local, { offset = 0, rate = 1 } = {}) {
  const r = rate > 0 ? rate : 1;
  return local / r + (Number(offset) || 0);
}

/**
 * Loop length for takes with offsets and rates: the latest end of any take on the global
 * clock (a take shifted to start later lengthens the loop).
 * @param {{frames: number, fps: number, offset?: number, rate?: number}[]} tracks
 */
export function compareDuration(tracks) {
  let d = 0;
  for (const t of tracks) d = Math.max(d, globalTime(takeDuration(t.frames, t.fps), t));
  return d;
}

/** Offsets and rates from the URL (`offsets=0,0.5&rates=1,1.2`): one entry per take. */
export function parseTiming(offsets, rates, count) {
  const list = (text) => String(text ?? '').split(',').map((v) => Number(v.trim()));
  const o = list(offsets);
  const r = list(rates);
  return Array.from({ length: count }, (_, i) => ({
    offset: Number.isFinite(o[i]) ? Math.min(Math.max(o[i], -3600), 3600) : 0,
    rate: Number.isFinite(r[i]) && r[i] > 0 ? Math.min(Math.max(r[i], 0.1), 10) : 1,
  }));
}

/** The URL's text for offsets and rates, or null when every take is at 0 and 1. */
export function formatTiming(timing) {
  const round = (v) => String(Number(v.toFixed(3)));
  if (timing.every((t) => t.offset === 0 && t.rate === 1)) return { offsets: null, rates: null };
  return {
    offsets: timing.some((t) => t.offset !== 0) ? timing.map((t) => round(t.offset)).join(',') : null,
    rates: timing.some((t) => t.rate !== 1) ? timing.map((t) => round(t.rate)).join(',') : null,
  };
}
