/**
 * The timeline's view window, without the DOM: which frames [start, end) the tracks show, how
 * zoom (wheel, pinch, + / - keys) and scroll change it, where a frame lands on a track and
 * which frame boundary a pointer snaps to. Frames are cells: frame f spans [f, f + 1) of the
 * take's frameCount cells, so at the deepest zoom each frame is a visible block.
 */

/** The narrowest view: this many frames across the track (single frames are wide blocks). */
export const MIN_SPAN = 8;
/** One + / - key press or wheel notch zooms by this factor. */
export const ZOOM_STEP = 1.5;

/** The whole take. */
export function fullView(frameCount) {
  return { start: 0, end: Math.max(frameCount, 1) };
}

/** A view of `span` frames kept inside the take; the span is at least MIN_SPAN (or the take). */
export function clampView(view, frameCount) {
  const n = Math.max(frameCount, 1);
  const span = Math.min(Math.max(view.end - view.start, Math.min(MIN_SPAN, n)), n);
  const start = Math.min(Math.max(view.start, 0), n - span);
  return { start, end: start + span };
}

export function viewSpan(view) {
  return view.end - view.start;
}

export function isZoomed(view, frameCount) {
  return view.start > 0 || view.end < frameCount;
}

/**
 * Zoom by `factor` (> 1 zooms in) keeping frame position `anchor` (a frame coordinate, may be
 * fractional) at the same place on the track.
 */
export function zoomView(view, frameCount, factor, anchor = (view.start + view.end) / 2) {
  if (!(factor > 0)) return view;
  const span = viewSpan(view);
  const target = span / factor;
  const n = Math.max(frameCount, 1);
  const next = Math.min(Math.max(target, Math.min(MIN_SPAN, n)), n);
  const a = Math.min(Math.max(anchor, view.start), view.end);
  const t = span > 0 ? (a - view.start) / span : 0.5;
  return clampView({ start: a - t * next, end: a - t * next + next }, frameCount);
}

/** The view moved by `frames` (positive: later), kept inside the take. */
export function scrollView(view, frameCount, frames) {
  return clampView({ start: view.start + frames, end: view.end + frames }, frameCount);
}

/** The view of the same span centred on `frame` (the minimap's click and drag). */
export function centreView(view, frameCount, frame) {
  const span = viewSpan(view);
  return clampView({ start: frame - span / 2, end: frame + span / 2 }, frameCount);
}

/** A view showing exactly [start, end) (a selection to zoom to), with a little margin. */
export function viewOf(start, end, frameCount, margin = 0.05) {
  const span = Math.max(end - start, 1);
  const pad = span * margin;
  return clampView({ start: start - pad, end: end + pad }, frameCount);
}

/**
 * While playing, the view pages forward (or back) when the playhead leaves it, so the frame
 * being played is always on screen; a frame inside the view leaves it as it is.
 */
export function followFrame(view, frameCount, frame) {
  if (frame >= view.start && frame + 1 <= view.end) return view;
  const span = viewSpan(view);
  const start = frame < view.start ? frame + 1 - span : frame;
  return clampView({ start, end: start + span }, frameCount);
}

/** Frame coordinate (a cell edge or fraction) -> percentage of the track, unclamped. */
export function viewPct(f, view) {
  const span = viewSpan(view);
  return span > 0 ? ((f - view.start) / span) * 100 : 0;
}

/** Pointer x on a track of `width` px -> fractional frame coordinate under it. */
export function xToCoord(x, width, view) {
  if (!(width > 0)) return view.start;
  return view.start + (x / width) * viewSpan(view);
}

/** Pointer x -> the frame cell under it, in [0, frameCount). */
export function xToViewFrame(x, width, view, frameCount) {
  const f = Math.floor(xToCoord(x, width, view));
  return Math.min(Math.max(f, 0), Math.max(frameCount - 1, 0));
}

/**
 * Pointer x -> the nearest frame boundary, in [0, frameCount]: where a dragged edge snaps.
 * An edge is a boundary between cells, so a start edge at b means the span begins with frame
 * b and an end edge at b means it ends before frame b (end exclusive).
 */
export function snapEdge(x, width, view, frameCount) {
  const b = Math.round(xToCoord(x, width, view));
  return Math.min(Math.max(b, 0), frameCount);
}

/**
 * The span after dragging one of its edges to boundary `b`: the other edge stays and the span
 * keeps at least one frame (an edge dragged past the other stops one frame short of it).
 * @returns {{start_frame: number, end_frame: number}}
 */
export function dragEdge(span, edge, b, frameCount) {
  if (edge === 'start') {
    const start = Math.min(Math.max(b, 0), span.end_frame - 1);
    return { start_frame: start, end_frame: span.end_frame };
  }
  const end = Math.max(Math.min(b, frameCount), span.start_frame + 1);
  return { start_frame: span.start_frame, end_frame: end };
}

/** left/width of [start, end) in the view, clipped to the track, at least a hairline wide. */
export function spanStyle(start, end, view) {
  const l = Math.max(viewPct(start, view), -1);
  const r = Math.min(viewPct(end, view), 101);
  return `left:${l.toFixed(3)}%;width:${Math.max(r - l, 0.15).toFixed(3)}%`;
}

/** Whether [start, end) shows in the view at all. */
export function inView(start, end, view) {
  return end > view.start && start < view.end;
}

const STEPS = [1, 2, 5, 10, 15, 30, 60, 120, 150, 300, 600, 900, 1800, 3600, 7200, 18000, 36000, 72000, 180000];

/** Ruler ticks inside the view: a round frame step giving about `target` labelled ticks. */
export function viewTicks(view, fps, target = 12) {
  const span = viewSpan(view);
  if (span <= 1) return [];
  const raw = span / target;
  const step = STEPS.find((c) => c >= raw) ?? Math.ceil(raw / 180000) * 180000;
  const out = [];
  for (let f = Math.ceil(view.start / step) * step; f < view.end; f += step) out.push({ frame: f, seconds: f / (fps || 30) });
  return out;
}

/**
 * The minimap's window box over the whole take: left and width in percent of the minimap.
 */
export function minimapWindow(view, frameCount) {
  const n = Math.max(frameCount, 1);
  const l = (view.start / n) * 100;
  const w = ((view.end - view.start) / n) * 100;
  return { left: l, width: Math.max(w, 0.4) };
}

/** The next (dir 1) or previous (dir -1) annotation start from `frame`, or null. */
export function neighbourAnnotation(annotations, frame, dir) {
  const sorted = [...annotations].sort((a, b) => a.start_frame - b.start_frame || a.id - b.id);
  if (dir > 0) return sorted.find((a) => a.start_frame > frame) ?? null;
  return [...sorted].reverse().find((a) => a.start_frame < frame) ?? null;
}

/**
 * Loop playback over [start, end): the frame to jump to when the playhead reaches the end (or
 * has been moved out of the loop while it plays), else null.
 */
export function loopJump(loop, frame) {
  if (!loop) return null;
  if (frame >= loop.end || frame < loop.start) return loop.start;
  return null;
}
