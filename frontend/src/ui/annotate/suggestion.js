/**
 * Machine Effort suggestions on the annotate page (issue 18), without the DOM: which
 * suggestion the lane shows, the lane as drawable data (one curve per factor), and the mean
 * suggested value per factor over a span, which "Copy into my annotation" puts in the editor
 * for the expert to correct and save. A suggestion is the model's, never an expert annotation:
 * it is not saved, listed or counted in agreement unless the expert saves their own.
 *
 * A suggestion (GET /api/takes/{id}/effort/): {id, model, model_name, job, created_at, values:
 * {factor: number|null}, frames, frame_step, curves: {factor: [number|null, ...]}}; curve
 * sample i is frame i * frame_step, values in [-1, 1], null where undefined.
 */
import { FACTORS, effortSummary } from '../effort.js';
import { frameToPct } from '../timeline.js';

function finite(v) {
  return typeof v === 'number' && Number.isFinite(v) ? v : null;
}

function regionOf(s) {
  return s?.region ?? s?.body_region ?? 'whole_body';
}

/** The newest suggestion for `region` (the API lists newest first; created_at decides ties). */
export function newestSuggestion(list, region = 'whole_body') {
  const items = (Array.isArray(list) ? list : []).filter((s) => s && typeof s === 'object' && regionOf(s) === region);
  if (items.length === 0) return null;
  const time = (s) => {
    const t = Date.parse(s.created_at ?? '');
    return Number.isFinite(t) ? t : -Infinity;
  };
  // Stable: equal (or missing) times keep the API's order, which is newest first.
  return items.map((s, i) => ({ s, i })).sort((a, b) => time(b.s) - time(a.s) || a.i - b.i)[0].s;
}

export function modelName(s) {
  if (s?.model_name) return String(s.model_name);
  if (s?.model !== null && s?.model !== undefined) return `model #${s.model}`;
  return 'unnamed model';
}

/** The lane's label: whose suggestion it is, and that it is not an expert's. */
export function suggestionLabel(s) {
  return `Model suggestion (${modelName(s)}) — not an expert annotation`;
}

function stepOf(s) {
  const k = Math.round(Number(s?.frame_step));
  return k >= 1 ? k : 1;
}

/** Round to 0.1 within [-1, 1] (no −0): the value the editor is pre-filled with. */
export function roundTenth(v) {
  const n = Math.round(Math.min(Math.max(v, -1), 1) * 10) / 10;
  return Object.is(n, -0) ? 0 : n;
}

/**
 * Mean suggested value per factor over [start, end) (end exclusive), rounded to 0.1: the
 * samples whose frame (i * frame_step) lies in the span; a span shorter than the step takes
 * the sample nearest its middle. null for a factor with no defined sample there.
 * @returns {{space: number|null, weight: number|null, time: number|null, flow: number|null}}
 */
export function spanMeans(s, start, end) {
  const k = stepOf(s);
  const lo = Math.max(0, Math.floor(Number(start) || 0));
  const hi = Math.max(lo + 1, Math.floor(Number(end) || 0));
  const out = {};
  for (const f of FACTORS) {
    const curve = Array.isArray(s?.curves?.[f.key]) ? s.curves[f.key] : [];
    let sum = 0;
    let n = 0;
    for (let i = Math.ceil(lo / k); i * k < hi && i < curve.length; i += 1) {
      const v = finite(curve[i]);
      if (v !== null) {
        sum += v;
        n += 1;
      }
    }
    if (n === 0) {
      const mid = Math.round((lo + hi - 1) / 2 / k);
      const v = mid < curve.length ? finite(curve[mid]) : null;
      if (v !== null && Math.abs(mid * k - (lo + hi - 1) / 2) <= k) {
        sum = v;
        n = 1;
      }
    }
    out[f.key] = n ? roundTenth(sum / n) : null;
  }
  return out;
}

/**
 * The span "Copy into my annotation" reads: the draft's (a new mark or an own annotation
 * open in the editor), else the selected annotation's, else the suggestion's whole take.
 * @returns {{start, end, source: 'draft' | 'selection' | 'take', values, missing: string[]}}
 */
export function copyPlan(state, s) {
  const selected = state.annotations?.find((a) => a.id === state.selectedId) ?? null;
  let span;
  if (state.draft) span = { start: state.draft.start_frame, end: state.draft.end_frame, source: 'draft' };
  else if (selected) span = { start: selected.start_frame, end: selected.end_frame, source: 'selection' };
  else {
    const frames = Math.round(Number(s?.frames)) || state.frameCount;
    span = { start: 0, end: Math.min(frames, state.frameCount || frames), source: 'take' };
  }
  const values = spanMeans(s, span.start, span.end);
  return { ...span, values, missing: FACTORS.filter((f) => values[f.key] === null).map((f) => f.key) };
}

const VIEW_W = 1000;
const VIEW_H = 100;

/** y in the lane's SVG for a value in [-1, 1]: +1 at the top, 0 in the middle. */
export function valueToY(v) {
  return VIEW_H / 2 - Math.min(Math.max(v, -1), 1) * (VIEW_H / 2 - 6);
}

/**
 * One SVG path per factor in a 1000 x 100 box (stretched over the track): x at the middle of
 * the frames each sample stands for, on the same scale as the annotation blocks; a null
 * breaks the line; a lone sample is a short dash.
 */
export function curvePath(curve, step, frameCount) {
  const n = frameCount > 0 ? frameCount : 1;
  const parts = [];
  let run = [];
  const flush = () => {
    if (run.length === 1) {
      const [x, y] = run[0];
      parts.push(`M${Math.max(x - 2, 0).toFixed(1)} ${y.toFixed(1)}H${Math.min(x + 2, VIEW_W).toFixed(1)}`);
    } else if (run.length > 1) {
      parts.push(run.map(([x, y], i) => `${i ? 'L' : 'M'}${x.toFixed(1)} ${y.toFixed(1)}`).join(''));
    }
    run = [];
  };
  (Array.isArray(curve) ? curve : []).forEach((raw, i) => {
    const v = finite(raw);
    const f0 = i * step;
    if (v === null || f0 >= n) {
      flush();
      return;
    }
    const mid = Math.min(f0 + step / 2, n);
    run.push([(frameToPct(mid, n) / 100) * VIEW_W, valueToY(v)]);
  });
  flush();
  return parts.join('');
}

/**
 * The lane as data, or null when there is no suggestion to show; `colors` by factor (the
 * timeline passes its FACTOR_COLORS).
 * @returns {{id, label, model, summary, viewBox, zeroY, curves: [{key, label, color, d}],
 *   legend: [{key, label, color}], title}|null}
 */
export function suggestionLane(s, frameCount, colors = {}, view = null) {
  if (!s) return null;
  // The curves are drawn over the whole take; a zoomed timeline shows the view's part of them.
  const n = frameCount > 0 ? frameCount : 1;
  const x0 = view ? (Math.max(view.start, 0) / n) * VIEW_W : 0;
  const x1 = view ? (Math.min(view.end, n) / n) * VIEW_W : VIEW_W;
  const k = stepOf(s);
  const curves = FACTORS.map((f) => ({ key: f.key, label: f.label, color: colors[f.key] ?? '#667085', d: curvePath(s.curves?.[f.key], k, frameCount) }));
  const values = s.values ?? {};
  const whole = FACTORS.some((f) => finite(values[f.key]) !== null) ? effortSummary(Object.fromEntries(FACTORS.map((f) => [f.key, finite(values[f.key]) ?? 0]))) : '';
  return {
    id: s.id,
    label: suggestionLabel(s),
    model: modelName(s),
    summary: whole ? `whole take: ${whole}` : '',
    viewBox: `${x0.toFixed(3)} 0 ${Math.max(x1 - x0, 1e-3).toFixed(3)} ${VIEW_H}`,
    zeroY: valueToY(0),
    curves: curves.filter((c) => c.d),
    legend: FACTORS.map((f) => ({ key: f.key, label: f.label, color: colors[f.key] ?? '#667085' })),
    title: `${suggestionLabel(s)} · +1 at the top (${FACTORS.map((f) => f.positive).join(', ')}), −1 at the bottom · sampled every ${k} frame${k === 1 ? '' : 's'}${s.created_at ? ` · ${String(s.created_at).slice(0, 16).replace('T', ' ')}` : ''}`,
  };
}

/** "S+0.3 W−0.1 T+0.5" for the copy notice: the values put in the editor. */
export function copySummary(values) {
  return FACTORS.filter((f) => values[f.key] !== null && values[f.key] !== undefined)
    .map((f) => `${f.label[0]}${values[f.key] >= 0 ? '+' : '−'}${Math.abs(values[f.key]).toFixed(1)}`)
    .join(' ');
}
