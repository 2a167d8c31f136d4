/**
 * The annotation timeline as data, without the DOM: the ruler, the segment tier, the
 * disagreement tier and one tier per body region, each block with its lane, colour, position
 * and tooltip. ui/annotate/timeline.js turns this into elements.
 */
import { capitalize, effortSummary, regionLabel } from '../effort.js';
import { formatClock } from '../format.js';
import { liveSpan } from '../marking.js';
import { annotatorColors, frameToPct, packLanes, rulerTicks, visibleRegions } from '../timeline.js';
import { activeRegion, isOwn } from './model.js';
import { newestSuggestion, suggestionLane } from './suggestion.js';

/** One colour per Effort factor: the sliders' tracks and the disagreement spans. */
export const FACTOR_COLORS = { space: '#2e90fa', weight: '#f04438', time: '#f79009', flow: '#12b76a' };

/** left/width of [start, end) on a track of frameCount cells, at least a hairline wide. */
export function pctStyle(start, end, frameCount) {
  const l = frameToPct(start, frameCount);
  const r = frameToPct(end, frameCount);
  return `left:${l.toFixed(3)}%;width:${Math.max(r - l, 0.15).toFixed(3)}%`;
}

/** Ruler ticks with their labels; a tick near the right end puts its label left of its line. */
export function rulerModel(frameCount, fps, target = 12) {
  return rulerTicks(frameCount, fps, target).map((t) => {
    const pct = frameToPct(t.frame, frameCount);
    const end = pct > 92;
    return { frame: t.frame, seconds: formatClock(t.seconds, 1), end, style: end ? `right:${100 - pct}%` : `left:${pct}%` };
  });
}

/** The span drawn while marking, or the unsaved draft's span; null when neither. */
export function liveModel(state, playhead) {
  const span = liveSpan(state.mark, playhead, state.frameCount) ?? (state.draft && state.draft.id === null ? { start: state.draft.start_frame, end: state.draft.end_frame } : null);
  return span ? { open: Boolean(span.open), style: pctStyle(span.start, span.end, state.frameCount) } : null;
}

/**
 * Everything the timeline shows for `state` with the playhead at `playhead`.
 * @returns {{ruler, segments, disagreements, regions, legend, summary, editingRegion,
 *   markRegion, othersHidden, empty}}
 */
export function timelineModel(state, playhead = 0) {
  const n = state.frameCount;
  const me = state.me?.username;
  const annotators = [...new Set(state.annotations.map((a) => a.annotator))];
  const colors = annotatorColors(annotators, me);
  const editingRegion = state.draft?.body_region ?? (state.mark.phase !== 'idle' ? state.region : null);
  const active = activeRegion(state);
  const regionKeys = visibleRegions(state.annotations, editingRegion);

  const segments = [...state.segments]
    .sort((a, b) => a.start_frame - b.start_frame)
    .map((s) => ({
      id: s.id,
      name: s.name,
      selected: state.selectedSegment === s.id,
      style: pctStyle(s.start_frame, s.end_frame, n),
      title: `${s.name}: frames ${s.start_frame}–${s.end_frame}${s.notes ? ` · ${s.notes}` : ''}`,
    }));

  const dis = (state.agreement?.disagreements ?? []).map((d, i) => ({ ...d, id: i }));
  const { lanes: disLanes, count: disCount } = packLanes(dis);
  const disagreements = {
    lanes: disCount,
    sub: state.agreementRegion === 'whole_body' ? '' : regionLabel(state.agreementRegion),
    items: dis.map((d) => ({
      label: capitalize(d.factor),
      style: `${pctStyle(d.start_frame, d.end_frame, n)};--c:${FACTOR_COLORS[d.factor] ?? '#f04438'};--lane:${disLanes.get(d.id) ?? 0}`,
      title: `${capitalize(d.factor)}: annotators disagree on frames ${d.start_frame}–${d.end_frame}`,
    })),
  };

  const regions = regionKeys.map((region) => {
    const items = state.annotations.filter((a) => a.body_region === region);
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
          selected: a.id === state.selectedId,
          text: effortSummary(a),
          style: `${pctStyle(a.start_frame, a.end_frame, n)};--lane:${lanes.get(a.id) ?? 0};--c:${colors.get(a.annotator)}`,
          title: `${a.annotator}${own ? ' (you)' : ''} · frames ${a.start_frame}–${a.end_frame} · ${effortSummary(a)}${a.comment ? ` · “${a.comment}”` : ''}`,
        };
      }),
    };
  });

  const legend = [...colors.entries()]
    .filter(([name]) => annotators.includes(name) || name === me)
    .map(([name, color]) => ({ name, color, label: name === me ? `${name} (you)` : name }));

  // The newest whole-body machine suggestion, under the expert tiers (never one of them).
  const suggestion = suggestionLane(newestSuggestion(state.suggestions ?? []), n, FACTOR_COLORS);

  return {
    ruler: rulerModel(n, state.fps),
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

/** The playhead's CSS left, over the track right of the label column. */
export function playheadLeft(frame, frameCount) {
  const frac = frameCount > 0 ? (frame + 0.5) / frameCount : 0;
  return `calc(var(--tl-label) + (100% - var(--tl-label)) * ${frac.toFixed(5)})`;
}
