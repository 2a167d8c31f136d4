/**
 * Span marking as a small state machine, shared by the key presses ([ / ] while the take
 * plays) and mouse drags on the timeline. Frames are integers; spans are [start, end)
 * with the end exclusive, as the API stores them.
 *
 *   idle --markStart(f)--> started{start} --markEnd(f)--> span{start, end}
 *   idle/span --dragStart(f)--> dragging{anchor, start, end} --dragMove(f)--> ... --dragEnd--> span
 *   any --cancel--> idle
 *
 * markEnd before the start swaps the two (marking backwards works). A span always covers at
 * least the frame it was marked on.
 */

export const IDLE = Object.freeze({ phase: 'idle', start: null, end: null, anchor: null });

function clampFrame(f, frameCount) {
  const n = Math.round(Number(f) || 0);
  return Math.min(Math.max(n, 0), Math.max(frameCount - 1, 0));
}

/** [a, b] inclusive frames in any order -> {start, end} with end exclusive. */
export function spanOf(a, b, frameCount) {
  const x = clampFrame(a, frameCount);
  const y = clampFrame(b, frameCount);
  return { start: Math.min(x, y), end: Math.max(x, y) + 1 };
}

/**
 * @param {{phase: string, start: number|null, end: number|null, anchor: number|null}} state
 * @param {{type: string, frame?: number, start?: number, end?: number}} action
 * @param {number} frameCount frames of the take
 */
export function markReducer(state, action, frameCount) {
  const s = state ?? IDLE;
  switch (action.type) {
    case 'markStart': {
      const f = clampFrame(action.frame, frameCount);
      return { phase: 'started', start: f, end: null, anchor: f };
    }
    case 'markEnd': {
      if (s.phase === 'started') return { phase: 'span', ...spanOf(s.anchor, action.frame, frameCount), anchor: null };
      if (s.phase === 'span') {
        // Pressing ] again moves the end of the open span (the start stays).
        return { phase: 'span', ...spanOf(s.start, action.frame, frameCount), anchor: null };
      }
      return s; // nothing started: ignored
    }
    case 'dragStart': {
      const f = clampFrame(action.frame, frameCount);
      return { phase: 'dragging', start: f, end: f + 1, anchor: f };
    }
    case 'dragMove': {
      if (s.phase !== 'dragging') return s;
      return { phase: 'dragging', ...spanOf(s.anchor, action.frame, frameCount), anchor: s.anchor };
    }
    case 'dragEnd': {
      if (s.phase !== 'dragging') return s;
      return { phase: 'span', start: s.start, end: s.end, anchor: null };
    }
    case 'set': {
      // Programmatic span (tests, selecting an existing annotation): end exclusive as given.
      const start = clampFrame(Math.min(action.start, action.end - 1), frameCount);
      const end = Math.min(Math.max(Math.round(action.end), start + 1), Math.max(frameCount, start + 1));
      return { phase: 'span', start, end, anchor: null };
    }
    case 'cancel':
      return IDLE;
    default:
      return s;
  }
}

/** The span to draw while marking: a started mark grows to the playhead. */
export function liveSpan(state, playhead, frameCount) {
  if (!state) return null;
  if (state.phase === 'started') return { ...spanOf(state.anchor, playhead, frameCount), open: true };
  if (state.phase === 'dragging' || state.phase === 'span') return { start: state.start, end: state.end, open: false };
  return null;
}

/**
 * The span typed into the editor's start / end inputs (end exclusive), checked rather than
 * clamped: a silently "fixed" span (start 120, end 50 -> [120, 121)) saves something the
 * annotator never meant. Returns {start, end} or {error} with a message for the editor.
 */
export function checkTypedSpan(startText, endText, frameCount) {
  const last = Math.max(frameCount - 1, 0);
  const whole = (text) => {
    const t = String(text ?? '').trim();
    return t !== '' && /^-?\d+$/.test(t) ? Number(t) : null;
  };
  const start = whole(startText);
  const end = whole(endText);
  if (start === null) return { error: 'The start must be a whole frame number.' };
  if (end === null) return { error: 'The end must be a whole frame number.' };
  if (start < 0 || start > last) return { error: `The start must be a frame from 0 to ${last}.` };
  if (end > frameCount) return { error: `The take has ${frameCount} frames: the end (exclusive) can be at most ${frameCount}.` };
  if (end <= start) return { error: `The end (${end}) must come after the start (${start}); the end is exclusive, so one frame at ${start} ends at ${start + 1}.` };
  return { start, end };
}
