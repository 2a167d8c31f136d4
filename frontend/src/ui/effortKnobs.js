/**
 * The Effort knobs of the viewer page (issue 18), without the DOM: knob values, their query
 * string both ways, pole labels and readouts, the model's predicted before/after, the
 * effort_edit job's params, and the preview loop (debounce, abort the stale request, apply
 * only the newest answer). One knob unit is half a standard deviation of that factor over the
 * model's reference takes; 0 leaves the take unchanged and |v| > 1 extrapolates.
 */
import { FACTORS, FACTOR_KEYS, REGION_KEYS } from './effort.js';
import { formatProgress, jobPageUrl, splitError } from './jobs.js';

export const KNOB = { min: -2, max: 2, step: 0.1 };
export const PREVIEW_DELAY_MS = 120;
export const FEET_MODES = ['contact', 'free'];

/** Clamp to [-2, 2] and snap to 0.1; anything not a number is 0 (unchanged). */
export function clampKnobValue(v, knob = KNOB) {
  const n = typeof v === 'string' && v.trim() === '' ? NaN : Number(v);
  if (!Number.isFinite(n)) return 0;
  const clamped = Math.min(Math.max(n, knob.min), knob.max);
  const snapped = Math.round(Math.round(clamped / knob.step) * knob.step * 1000) / 1000;
  return Object.is(snapped, -0) ? 0 : snapped;
}

export function neutralKnobs() {
  return Object.fromEntries(FACTOR_KEYS.map((k) => [k, 0]));
}

/** Every factor present and clamped (missing ones 0). */
export function normalizeKnobs(values = {}) {
  return Object.fromEntries(FACTOR_KEYS.map((k) => [k, clampKnobValue(values?.[k])]));
}

export function isNeutralKnobs(values) {
  return FACTOR_KEYS.every((k) => clampKnobValue(values?.[k]) === 0);
}

export function sameKnobs(a, b) {
  if (!a || !b) return a === b;
  return FACTOR_KEYS.every((k) => clampKnobValue(a[k]) === clampKnobValue(b[k]));
}

/** 0.5 -> "0.5", -1 -> "-1", 0 -> "0": the shortest text for a snapped value. */
export function formatKnob(v) {
  return String(clampKnobValue(v));
}

/**
 * The preview endpoint's query: all four factors (so every request names the whole edit),
 * plus `model` and `region` when given.
 */
export function previewQuery(values, { model = null, region = null } = {}) {
  const q = Object.fromEntries(FACTOR_KEYS.map((k) => [k, formatKnob(values?.[k])]));
  if (model !== null && model !== undefined && String(model).trim() !== '') q.model = String(model).trim();
  if (region && region !== 'whole_body') q.region = region;
  return q;
}

/** Knob values back from a query (URLSearchParams or a plain object): previewQuery's inverse. */
export function knobsFromQuery(query) {
  const get = (k) => (typeof query?.get === 'function' ? query.get(k) : query?.[k]);
  return Object.fromEntries(FACTOR_KEYS.map((k) => [k, clampKnobValue(get(k) ?? 0)]));
}

/** "space:0.5,time:-1" for the viewer's own URL (only the turned knobs; '' when none). */
export function knobsToParam(values) {
  return FACTOR_KEYS.filter((k) => clampKnobValue(values?.[k]) !== 0)
    .map((k) => `${k}:${formatKnob(values[k])}`)
    .join(',');
}

/** knobsToParam's inverse; unknown factors and bad numbers are ignored. */
export function knobsFromParam(text) {
  const out = neutralKnobs();
  for (const part of String(text ?? '').split(',')) {
    const [k, v] = part.split(':').map((s) => s.trim());
    if (FACTOR_KEYS.includes(k)) out[k] = clampKnobValue(v);
  }
  return out;
}

/** {label: 'Space', left: 'Indirect', right: 'Direct'}: the slider's name and its ends. */
export function knobPoles(factor) {
  const f = FACTORS.find((x) => x.key === factor);
  if (!f) throw new Error(`unknown Effort factor ${JSON.stringify(factor)}`);
  return { key: f.key, label: f.label, left: f.negative, right: f.positive };
}

/** Where v sits on the track, 0..100 % (the fill from the centre and the thumb). */
export function knobPct(v, knob = KNOB) {
  return ((clampKnobValue(v, knob) - knob.min) / (knob.max - knob.min)) * 100;
}

/**
 * The readout beside a slider: "unchanged" at 0, else the pole it moves towards and by how
 * much, e.g. ('time', 1.5) -> "+1.5 more Sudden (extrapolated)", ('weight', -0.5) ->
 * "-0.5 more Light".
 */
export function knobReadout(factor, v) {
  const n = clampKnobValue(v);
  if (n === 0) return 'unchanged';
  const p = knobPoles(factor);
  const sign = n > 0 ? '+' : '−';
  return `${sign}${Math.abs(n)} more ${n > 0 ? p.right : p.left}${Math.abs(n) > 1 ? ' (extrapolated)' : ''}`;
}

function finite(v) {
  return typeof v === 'number' && Number.isFinite(v) ? v : null;
}

function fmt(v, digits = 2) {
  const n = finite(v);
  if (n === null) return '—';
  const t = n.toFixed(digits);
  return Number(t) === 0 ? (0).toFixed(digits) : t;
}

/**
 * The model's prediction per factor from the preview header's `effort.predicted`:
 * [{key, label, before, after, delta, text}] with text like "0.12 → 0.48 (+0.36)"; factors
 * the header does not give read "—".
 */
export function predictedRows(effort) {
  const before = effort?.predicted?.before ?? {};
  const after = effort?.predicted?.after ?? {};
  return FACTORS.map((f) => {
    const b = finite(before[f.key]);
    const a = finite(after[f.key]);
    const delta = b !== null && a !== null ? a - b : null;
    let text = '—';
    if (b !== null && a !== null) {
      const shown = Number(delta.toFixed(2));
      text = `${fmt(b)} → ${fmt(a)} (${shown > 0 ? '+' : shown < 0 ? '−' : '±'}${fmt(Math.abs(delta))})`;
    }
    else if (b !== null || a !== null) text = `${fmt(b)} → ${fmt(a)}`;
    return { key: f.key, label: f.label, before: b, after: a, delta, text };
  });
}

/** The model named in the header: "descriptor prior (#3)", or '' when none is named. */
export function modelLabel(effort) {
  const m = effort?.model;
  if (!m || typeof m !== 'object') return '';
  const name = m.name ? String(m.name) : '';
  const id = m.id === null || m.id === undefined || m.id === '' ? '' : `#${m.id}`;
  if (name && id) return `${name} (${id})`;
  return name || id;
}

/**
 * The edit summary of the header as short "key value" parts (numbers to 3 significant
 * figures, nested objects flattened one level as "key.sub", the edit's `parameters` without
 * a prefix), for the panel's "edit" line.
 */
export function editSummaryParts(edit, limit = 10) {
  if (!edit || typeof edit !== 'object') return [];
  const parts = [];
  const show = (v) => {
    if (typeof v === 'number') return Number.isFinite(v) ? String(Number(v.toPrecision(3))) : '—';
    if (typeof v === 'boolean') return v ? 'yes' : 'no';
    if (typeof v === 'string') return v;
    if (Array.isArray(v) && v.every((x) => typeof x === 'number')) return v.length <= 4 ? `[${v.map(show).join(', ')}]` : `${v.length} values`;
    return null;
  };
  for (const [k, v] of Object.entries(edit)) {
    if (v && typeof v === 'object' && !Array.isArray(v)) {
      // The edit's own parameters read without their parent's name.
      const prefix = k === 'parameters' || k === 'params' ? '' : `${k}.`;
      for (const [k2, v2] of Object.entries(v)) {
        const s = show(v2);
        if (s !== null) parts.push(`${prefix}${k2.replace(/_/g, ' ')} ${s}`);
      }
    } else {
      const s = show(v);
      if (s !== null) parts.push(`${k.replace(/_/g, ' ')} ${s}`);
    }
  }
  return parts.slice(0, limit);
}

/** The label subtitle while a preview is drawn: "preview · S+0.5 T−1". */
export function previewTag(values) {
  const parts = FACTORS.filter((f) => clampKnobValue(values?.[f.key]) !== 0).map((f) => {
    const n = clampKnobValue(values[f.key]);
    return `${f.label[0]}${n > 0 ? '+' : '−'}${Math.abs(n)}`;
  });
  return parts.length ? `preview · ${parts.join(' ')}` : '';
}

/**
 * The effort_edit job's params: {take, space, weight, time, flow[, model][, region][, feet]};
 * throws when nothing is turned (the job would copy the take).
 */
export function editJobParams(takeId, values, { model = null, region = null, feet = null } = {}) {
  const take = Number(takeId);
  if (!Number.isInteger(take) || take <= 0) throw new Error(`invalid take id ${JSON.stringify(takeId)}`);
  const knobs = normalizeKnobs(values);
  if (isNeutralKnobs(knobs)) throw new Error('Turn at least one knob: at 0 the take is unchanged.');
  const params = { take, ...knobs };
  if (model !== null && model !== undefined && String(model).trim() !== '') {
    const m = Number(model);
    params.model = Number.isInteger(m) ? m : String(model).trim();
  }
  if (region && REGION_KEYS.includes(region) && region !== 'whole_body') params.region = region;
  if (feet && FEET_MODES.includes(feet)) params.feet = feet;
  return params;
}

/**
 * The live preview loop: `request(values)` debounces for `delayMs`, then `load(values,
 * {signal})` runs with a fresh AbortController (the previous request, if still running, is
 * aborted); only the newest answer reaches `apply(result, values)`. Neutral values drop the
 * preview at once (`apply(null, values)`, no request); values equal to what is drawn send
 * nothing (unless `force`). `onChange(state)` follows every transition. Timers and controllers are injectable.
 *
 * state: {phase: 'idle' | 'waiting' | 'loading' | 'error', pending, loading, shown, error,
 *   requests, aborted}: `shown` is the values drawn (null: the take itself).
 */
export function previewLoop({
  load,
  apply,
  onChange = () => {},
  delayMs = PREVIEW_DELAY_MS,
  setTimer = globalThis.setTimeout,
  clearTimer = globalThis.clearTimeout,
  makeController = () => new AbortController(),
} = {}) {
  const state = { phase: 'idle', pending: null, loading: null, shown: null, error: null, requests: 0, aborted: 0 };
  let timer = null;
  let controller = null;
  let serial = 0;
  let force = false;

  const emit = () => onChange(state);
  const stopTimer = () => {
    if (timer !== null) clearTimer(timer);
    timer = null;
  };
  const abortInflight = () => {
    if (controller) {
      controller.abort();
      state.aborted += 1;
    }
    controller = null;
    state.loading = null;
  };

  async function fire() {
    timer = null;
    const values = state.pending;
    const forced = force;
    state.pending = null;
    force = false;
    if (values === null) return;
    abortInflight();
    serial += 1;
    const mine = serial;
    if (!forced && sameKnobs(values, state.shown ?? neutralKnobs())) {
      state.phase = 'idle';
      emit();
      return;
    }
    const ctl = makeController();
    controller = ctl;
    state.phase = 'loading';
    state.loading = values;
    state.error = null;
    state.requests += 1;
    emit();
    let result;
    try {
      result = await load(values, { signal: ctl.signal });
    } catch (err) {
      if (mine !== serial) return; // superseded: its abort was counted when the next one started
      controller = null;
      state.loading = null;
      if (err?.name === 'AbortError') {
        state.phase = 'idle';
      } else {
        state.phase = 'error';
        state.error = err;
      }
      emit();
      return;
    }
    if (mine !== serial) return;
    controller = null;
    state.loading = null;
    state.shown = values;
    state.phase = 'idle';
    apply(result, values);
    emit();
  }

  return {
    state,
    /** `force`: ask again even when these values are drawn (the region or model changed). */
    request(values, { force: again = false } = {}) {
      const v = normalizeKnobs(values);
      stopTimer();
      if (isNeutralKnobs(v)) {
        // Back to the take itself: nothing to ask the server.
        serial += 1;
        abortInflight();
        state.pending = null;
        force = false;
        state.error = null;
        state.phase = 'idle';
        if (state.shown !== null) {
          state.shown = null;
          apply(null, v);
        }
        emit();
        return;
      }
      state.pending = v;
      force = force || again;
      state.phase = state.loading ? 'loading' : 'waiting';
      timer = setTimer(fire, delayMs);
      emit();
    },
    /** Run a waiting request now (a slider's change event, a test). */
    flush() {
      if (timer === null) return Promise.resolve();
      stopTimer();
      return fire();
    },
    /** Drop what waits and what runs (page teardown). */
    cancel() {
      stopTimer();
      serial += 1;
      abortInflight();
      state.pending = null;
      state.phase = 'idle';
      emit();
    },
    get pending() {
      return timer !== null;
    },
  };
}

/** The knobs' part of the page state: one plain object (window.__viewer.effort reads it). */
export function initialEffortState({ takeId = null, values = null, model = null, region = 'whole_body' } = {}) {
  return {
    takeId,
    values: normalizeKnobs(values ?? {}),
    model,
    region: REGION_KEYS.includes(region) ? region : 'whole_body',
    feet: 'contact',
    phase: 'idle', // the preview loop's phase
    shown: null, // knob values of the preview drawn (null: the take itself)
    effort: null, // the last preview header's `effort`
    previewError: null,
    requests: 0,
    aborted: 0,
    creating: false,
    job: null, // the effort_edit job as last polled
    jobId: null,
    createdTake: null,
    createError: null,
  };
}

/**
 * What the panel shows for the state (pure): per knob its value text, readout, track
 * position and predicted line; the badge, the status line and the create button.
 */
export function effortPanelView(s) {
  const rows = predictedRows(s.effort);
  const previewing = s.shown !== null;
  // A prediction belongs to the values it was made for; while the knobs moved on it is stale.
  const stale = previewing && !sameKnobs(s.shown, s.values);
  const knobs = FACTORS.map((f, i) => {
    const v = clampKnobValue(s.values[f.key]);
    const p = knobPoles(f.key);
    return {
      key: f.key,
      label: p.label,
      left: p.left,
      right: p.right,
      value: v,
      valueText: v > 0 ? `+${formatKnob(v)}` : formatKnob(v).replace('-', '−'),
      readout: knobReadout(f.key, v),
      pct: knobPct(v),
      extrapolated: Math.abs(v) > 1,
      predicted: previewing && s.effort ? `model: ${rows[i].text}` : 'model: —',
    };
  });
  let status = { kind: 'idle', text: 'Move a knob to preview the edit on the first take.' };
  if (s.phase === 'waiting' || s.phase === 'loading') status = { kind: 'loading', text: 'Previewing…' };
  else if (s.previewError) status = { kind: 'error', text: `Preview failed: ${s.previewError}` };
  else if (previewing) {
    const model = modelLabel(s.effort);
    status = { kind: 'shown', text: `Preview drawn${model ? ` · model: ${model}` : ''}${stale ? ' (updating)' : ''}` };
  }
  const neutral = isNeutralKnobs(s.values);
  const job = s.job;
  const running = Boolean(job && (job.state === 'queued' || job.state === 'running'));
  return {
    knobs,
    previewing,
    badge: previewing ? 'preview' : '',
    status,
    summary: previewing ? editSummaryParts(s.effort?.edit).join(' · ') : '',
    summaryCount: previewing ? editSummaryParts(s.effort?.edit).length : 0,
    canReset: !neutral || previewing,
    canCreate: !neutral && !s.creating && !running,
    createTitle: neutral ? 'Turn at least one knob first' : 'Run effort_edit with these values and add the new take to the view',
  };
}

/**
 * The create line: {kind: 'none' | 'submitting' | 'running' | 'done' | 'error', text, progress
 * (0..1 or null), jobUrl, takeId}.
 */
export function effortJobView(s) {
  const jobUrl = s.jobId !== null && s.jobId !== undefined ? jobPageUrl(s.jobId) : null;
  if (s.createError) return { kind: 'error', text: s.createError, progress: null, jobUrl, takeId: null };
  if (s.creating) return { kind: 'submitting', text: 'Submitting effort_edit…', progress: null, jobUrl: null, takeId: null };
  const job = s.job;
  if (!job) {
    if (s.jobId !== null && s.jobId !== undefined) return { kind: 'running', text: `Job #${s.jobId} queued`, progress: 0, jobUrl, takeId: null };
    return { kind: 'none', text: '', progress: null, jobUrl: null, takeId: null };
  }
  const p = Math.min(Math.max(Number(job.progress) || 0, 0), 1);
  if (job.state === 'queued' || job.state === 'running') {
    const msg = job.message ? ` · ${job.message}` : '';
    return { kind: 'running', text: `Job #${s.jobId} ${job.state} ${formatProgress(p)}${msg}`, progress: p, jobUrl, takeId: null };
  }
  if (job.state === 'succeeded') {
    if (s.createdTake !== null && s.createdTake !== undefined) {
      return { kind: 'done', text: `Created take #${s.createdTake}: added to the view, side by side.`, progress: 1, jobUrl, takeId: s.createdTake };
    }
    return { kind: 'error', text: `Job #${s.jobId} succeeded but names no take.`, progress: 1, jobUrl, takeId: null };
  }
  const headline = splitError(job.error).headline;
  return { kind: 'error', text: `Job #${s.jobId} ${job.state}${headline ? `: ${headline}` : ''}`, progress: null, jobUrl, takeId: null };
}
