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
