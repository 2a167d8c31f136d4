/**
 * The annotation timeline as data, without the DOM: the ruler, the segment tier, the
 * disagreement tier and one tier per body region, each block with its lane, colour, position
 * and tooltip. ui/annotate/timeline.js turns this into elements.
 */
import { capitalize, effortSummary, regionLabel } from '../effort.js';
import { formatClock } from '../format.js';
import { liveSpan } from '../marking.js';
import { annotatorColors, packLanes, visibleRegions } from '../timeline.js';
import { curvesLane } from './curves.js';
import { activeRegion, editable, isOwn } from './model.js';
import { canEditSegment } from './segments.js';
import { newestSuggestion, suggestionLane } from './suggestion.js';
import { fullView, inView, isZoomed, minimapWindow, spanStyle, viewPct, viewTicks } from './view.js';

/** A view window ({start, end}) from a view or a frame count (the whole take). */
function asView(v) {
  return typeof v === 'number' ? fullView(v) : v;
}

/** One colour per Effort factor: the sliders' tracks and the disagreement spans. */
export const FACTOR_COLORS = { space: '#2e90fa', weight: '#f04438', time: '#f79009', flow: '#12b76a' };

/**
 * left/width of [start, end) on a track showing `view` (a view window, or a frame count for
 * the whole take), at least a hairline wide.
 */
export function pctStyle(start, end, view) {
  return spanStyle(start, end, asView(view));
}

/** Ruler ticks with their labels; a tick near the right end puts its label left of its line. */
export function rulerModel(frameCount, fps, target = 12, view = fullView(frameCount)) {
  return viewTicks(view, fps, target).map((t) => {
    const pct = viewPct(t.frame, view);
    const end = pct > 92;
    return { frame: t.frame, seconds: formatClock(t.seconds, 1), end, style: end ? `right:${100 - pct}%` : `left:${pct}%` };
  });
}

/** A record as drawn: while one of its edges is being dragged, with the dragged span. */
export function shownSpan(state, kind, rec) {
  const d = state.edgeDrag;
  return d && d.kind === kind && d.id === rec.id ? { ...rec, start_frame: d.span.start_frame, end_frame: d.span.end_frame } : rec;
}

/** The span drawn while marking, or the unsaved draft's span; null when neither. */
export function liveModel(state, playhead) {
  const span = liveSpan(state.mark, playhead, state.frameCount) ?? (state.draft && state.draft.id === null ? { start: state.draft.start_frame, end: state.draft.end_frame } : null);
  return span ? { open: Boolean(span.open), style: pctStyle(span.start, span.end, state.view ?? state.frameCount) } : null;
}

/**
 * Everything the timeline shows for `state` with the playhead at `playhead`.
 * @returns {{ruler, segments, disagreements, regions, legend, summary, editingRegion,
 *   markRegion, othersHidden, empty}}
 */
export function timelineModel(state, playhead = 0) {
  const n = state.frameCount;
  const view = state.view ?? fullView(n);
  const me = state.me?.username;
  const annotators = [...new Set(state.annotations.map((a) => a.annotator))];
  const colors = annotatorColors(annotators, me);
  const editingRegion = state.draft?.body_region ?? (state.mark.phase !== 'idle' ? state.region : null);
  const active = activeRegion(state);
  const regionKeys = visibleRegions(state.annotations, editingRegion);

  const segments = [...state.segments]
    .map((x) => shownSpan(state, 'segment', x))
    .sort((a, b) => a.start_frame - b.start_frame)
    .map((s) => ({
      id: s.id,
      name: s.name,
      selected: state.selectedSegment === s.id,
      style: pctStyle(s.start_frame, s.end_frame, view),
      start: s.start_frame,
      end: s.end_frame,
      visible: inView(s.start_frame, s.end_frame, view),
      editable: Boolean(state.canSegment && canEditSegment(s, state.me)),
      looped: Boolean(state.loop && state.loop.start === s.start_frame && state.loop.end === s.end_frame),
      title: `${s.name}: frames ${s.start_frame}–${s.end_frame}${s.notes ? ` · ${s.notes}` : ''}`,
    }));

  const dis = (state.agreement?.disagreements ?? []).map((d, i) => ({ ...d, id: i }));
  const { lanes: disLanes, count: disCount } = packLanes(dis);
  const disagreements = {
    lanes: disCount,
    sub: state.agreementRegion === 'whole_body' ? '' : regionLabel(state.agreementRegion),
    items: dis.map((d) => ({
      label: capitalize(d.factor),
      style: `${pctStyle(d.start_frame, d.end_frame, view)};--c:${FACTOR_COLORS[d.factor] ?? '#f04438'};--lane:${disLanes.get(d.id) ?? 0}`,
      title: `${capitalize(d.factor)}: annotators disagree on frames ${d.start_frame}–${d.end_frame}`,
    })),
  };

  const regions = regionKeys.map((region) => {
    const items = state.annotations.filter((a) => a.body_region === region).map((a) => shownSpan(state, 'annotation', a));
    const { lanes, count } = packLanes(items, me);
    return {
      region,
      label: regionLabel(region),
      active: region === active,
      lanes: count,
      sub: items.length ? `${items.length}` : '',
      live: region === editingRegion ? liveModel(state, playhead) : null,
      blocks: items.map((a) => {
        const own = isOwn(state, a);
        return {
          id: a.id,
          own,
          visible: inView(a.start_frame, a.end_frame, view),
          editable: editable(state, a),
          selected: a.id === state.selectedId,
          text: effortSummary(a),
          style: `${pctStyle(a.start_frame, a.end_frame, view)};--lane:${lanes.get(a.id) ?? 0};--c:${colors.get(a.annotator)}`,
          title: `${a.annotator}${own ? ' (you)' : ''} · frames ${a.start_frame}–${a.end_frame} · ${effortSummary(a)}${a.comment ? ` · “${a.comment}”` : ''}`,
        };
      }),
    };
  });

  const legend = [...colors.entries()]
    .filter(([name]) => annotators.includes(name) || name === me)
    .map(([name, color]) => ({ name, color, label: name === me ? `${name} (you)` : name }));

  // The newest whole-body machine suggestion, under the expert tiers (never one of them).
  const suggestion = suggestionLane(newestSuggestion(state.suggestions ?? []), n, FACTOR_COLORS, view);

  return {
    view,
    zoom: zoomModel(view, n),
    minimap: minimapModel(state, view),
    curves: curvesLane(state.curveData, view, playhead),
    loop: state.loop ? { start: state.loop.start, end: state.loop.end, style: pctStyle(state.loop.start, state.loop.end, view), label: `Loop ${state.loop.start}–${state.loop.end}` } : null,
    ruler: rulerModel(n, state.fps, 12, view),
    suggestion: suggestion ? { ...suggestion, canCopy: Boolean(state.canAnnotate && !state.lock?.blocked) } : null,
    segments,
    segmentsEmpty: state.canSegment ? 'No segments yet — split the take at the playhead (Segments panel)' : 'No segments',
    disagreements,
    regions,
    empty: state.canAnnotate ? 'No annotations yet. Play the take and press [ … ] to mark a span, or drag on a row.' : 'No annotations on this take.',
    legend,
    summary: `${state.annotations.length} on ${regions.length} region${regions.length === 1 ? '' : 's'}`,
    editingRegion,
    markRegion: state.draft?.body_region ?? state.region,
    othersHidden: annotators.length <= 1 && state.annotations.length > 0 && annotators[0] === me,
  };
}

/** What the zoom readout says: the frames in view and how many frames a screen shows. */
export function zoomModel(view, frameCount) {
  const first = Math.floor(view.start);
  const last = Math.max(Math.ceil(view.end) - 1, first);
  const span = view.end - view.start;
  return {
    zoomed: isZoomed(view, frameCount),
    first,
    last,
    span,
    label: isZoomed(view, frameCount) ? `frames ${first}–${last} of ${frameCount} (${span < 100 ? span.toFixed(1) : Math.round(span)} in view)` : `whole take (${frameCount} frames)`,
  };
}

/** The minimap: the whole take with every annotation as a tick row and the view's box. */
export function minimapModel(state, view) {
  const n = Math.max(state.frameCount, 1);
  const win = minimapWindow(view, n);
  return {
    window: `left:${win.left.toFixed(3)}%;width:${win.width.toFixed(3)}%`,
    marks: state.annotations.map((a) => ({ id: a.id, style: pctStyle(a.start_frame, a.end_frame, n), own: isOwn(state, a) })),
    segments: state.segments.map((x) => ({ id: x.id, style: pctStyle(x.start_frame, x.end_frame, n) })),
  };
}

/**
 * The playhead's CSS left, over the track right of the label column, for a view window (or a
 * frame count: the whole take); null when the frame is outside the view.
 */
export function playheadLeft(frame, view) {
  const v = asView(view);
  if (typeof view === 'number' && view <= 0) return 'calc(var(--tl-label) + (100% - var(--tl-label)) * 0.00000)';
  if (frame < v.start || frame >= v.end) return null;
  const frac = viewPct(frame + 0.5, v) / 100;
  return `calc(var(--tl-label) + (100% - var(--tl-label)) * ${frac.toFixed(5)})`;
}
