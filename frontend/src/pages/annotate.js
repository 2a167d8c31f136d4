import '../styles/annotate.css';
import {
  annotationExportUrl,
  createAnnotation,
  createSegment,
  deleteAnnotation,
  deleteSegment,
  getAgreement,
  getFrames,
  getMe,
  getTake,
  importAnnotations,
  listAnnotations,
  listPanels,
  listSegments,
  updateAnnotation,
  updateSegment,
} from '../api/index.js';
import { el, setChildren } from '../ui/dom.js';
import {
  BODY_REGIONS,
  DRIVES,
  FACTORS,
  STATES,
  capitalize,
  describeValue,
  effortSummary,
  nudgeValue,
  regionLabel,
  snapValue,
  valueToPct,
} from '../ui/effort.js';
import { formatClock, formatCount, formatFps } from '../ui/format.js';
import { IDLE, checkTypedSpan, liveSpan, markReducer } from '../ui/marking.js';
import { OTHER_COLORS, OWN_COLOR, frameToPct, nextSegmentName, packLanes, rulerTicks, splitPlan, visibleRegions, xToFrame } from '../ui/timeline.js';
import { MotionViewer } from '../viewer/MotionViewer.js';
import { panelLock, panelName } from '../ui/panels.js';
import { mountViewControls } from '../ui/viewControls.js';

/**
 * Annotation page (/annotate/<take>/): the take in a MotionViewer, a timeline of Effort
 * annotation tiers (one row per body region, segments and disagreement spans as their own
 * tiers), real-time span marking with [ and ] while the take plays, an editor for the
 * four signed Effort factors, state/drive, confidence and comment, segment tools, the
 * agreement table and import/export. Editing needs the laban_expert (or admin) role.
 */

const SPEEDS = [0.1, 0.25, 0.5, 0.75, 1, 1.25, 1.5, 2];
const FACTOR_COLORS = { space: '#2e90fa', weight: '#f04438', time: '#f79009', flow: '#12b76a' };
const EDITABLE_FIELDS = ['start_frame', 'end_frame', 'body_region', 'space', 'weight', 'time', 'flow', 'state_drive', 'confidence', 'comment'];

const state = {
  takeId: null,
  take: null,
  frames: null,
  frameCount: 0,
  fps: 30,
  me: null,
  canAnnotate: false,
  canSegment: false,
  annotations: [],
  segments: [],
  panels: [],
  lock: { blocked: null, frozen: new Map() },
  agreement: null,
  agreementRegion: 'whole_body',
  agreementError: null,
  mark: IDLE,
  draft: null,
  selectedId: null,
  selectedSegment: null,
  activeFactor: 'space',
  region: 'whole_body',
  saving: false,
  error: null,
  ready: false,
  loadError: null,
};

let viewer = null;
const $ = (id) => document.getElementById(id);

// ---- pure helpers (exported for tests) -----------------------------------------------------

/** Form controls where Backspace/Delete edit the control and must never delete the annotation. */
export function isFormControl(t) {
  if (!t || typeof t !== 'object') return false;
  if (t.isContentEditable) return true;
  return ['INPUT', 'SELECT', 'TEXTAREA'].includes(String(t.tagName || '').toUpperCase());
}

/** Backspace/Delete act as the delete shortcut only outside form controls. */
export function isDeleteShortcut(e) {
  return (e?.key === 'Delete' || e?.key === 'Backspace') && !e.ctrlKey && !e.metaKey && !e.altKey && !isFormControl(e.target);
}

/** A statistic with `d` decimals; values that round to zero read "0.00", never "-0.00". */
export function formatStat(v, d = 2) {
  if (v === null || v === undefined || v === '' || !Number.isFinite(Number(v))) return '—';
  const s = Number(v).toFixed(d);
  return /^-0(\.0*)?$/.test(s) ? s.slice(1) : s;
}

/**
 * What a factor's agreement cell shows: Krippendorff's α, or, where α is undefined (every
 * frame holds the same values, e.g. one span per expert), r_wg marked "r" (the backend's
 * single-target agreement: 1 exact, 0 as if random).
 */
export function agreementCell(x = {}, annotators) {
  const who = annotators !== undefined ? `${annotators} annotators` : '';
  if (x.alpha !== null && x.alpha !== undefined) {
    return { text: formatStat(x.alpha), cls: alphaClass(x.alpha), title: `Krippendorff’s α (interval)${who ? `, ${who}` : ''}` };
  }
  if (x.rwg !== null && x.rwg !== undefined && Number.isFinite(Number(x.rwg))) {
    const r = Number(x.rwg);
    const cls = r >= 0.9 ? 'ag-good' : r >= 0.7 ? 'ag-ok' : 'ag-poor';
    return { text: `r ${formatStat(r)}`, cls, title: `r_wg: α is undefined here (every frame holds the same values), so this is the single-target agreement of the annotators' values${who ? `, ${who}` : ''}` };
  }
  return { text: '—', cls: 'ag-na', title: who };
}

/**
 * Whether the signed-in user may rename or delete a segment: researchers and admins any;
 * a Laban expert only the ones they made (the server also refuses while a panel is open).
 */
export function canEditSegment(segment, me) {
  const roles = new Set(me?.roles ?? []);
  if (roles.has('researcher') || roles.has('admin')) return true;
  return roles.has('laban_expert') && Boolean(me?.username) && segment?.created_by === me.username;
}

export function alphaClass(a) {
  const n = Number(a);
  if (a === null || a === undefined || !Number.isFinite(n)) return 'ag-na';
  if (n >= 0.8) return 'ag-good';
  if (n >= 0.667) return 'ag-ok';
  return 'ag-poor';
}

/** FNV-1a 32-bit hash of a string: stable across browsers and sessions. */
export function hashName(name) {
  let h = 0x811c9dc5;
  for (const ch of String(name)) {
    h ^= ch.codePointAt(0);
    h = Math.imul(h, 0x01000193) >>> 0;
  }
  return h >>> 0;
}

/** Own annotations in the accent colour; everyone else by a hash of their username, so a
 * given annotator has the same colour for every viewer whatever else is visible. */
export function annotatorColor(name, me = null) {
  if (me && name === me) return OWN_COLOR;
  return OTHER_COLORS[hashName(name) % OTHER_COLORS.length];
}

export function stableAnnotatorColors(annotators, me = null) {
  const map = new Map();
  for (const name of [...new Set(annotators)].sort()) map.set(name, annotatorColor(name, me));
  if (me && !map.has(me)) map.set(me, OWN_COLOR);
  return map;
}

/**
 * Names for the segments a split creates (plan.create, in time order): the typed name goes
 * to the first created piece — the one that starts earliest, i.e. frames 0..playhead when the
 * take has no segments yet — and the others get the next free default names.
 */
export function splitNames(plan, segments, typed = '') {
  const clean = String(typed ?? '').trim();
  const taken = [...segments];
  return (plan?.create ?? []).map((c, i) => {
    const name = i === 0 && clean ? clean : nextSegmentName(taken);
    taken.push({ name });
    return name;
  });
}

/** The piece of the take a split at `frame` would name, for the name field's placeholder. */
export function splitTarget(segments, frame, frameCount) {
  const plan = splitPlan(segments, frame, frameCount);
  if (plan.error) return null;
  return plan.create[0] ?? null;
}

/** The status line after an import: how many were stored, and rows already there. */
export function importSummary(res, fileName) {
  const n = res?.imported ?? 0;
  const dup = Array.isArray(res?.duplicates) ? res.duplicates.length : 0;
  const again = dup ? ` ${dup} row${dup === 1 ? ' was' : 's were'} already stored and skipped.` : '';
  return `Imported ${n} annotation${n === 1 ? '' : 's'} from ${fileName}.${again}`;
}

/** Download file name for the annotation export of a take. */
export function exportFileName(take, format) {
  return `annotations-take-${take}.${format === 'json' ? 'json' : 'csv'}`;
}

function describeError(err) {
  const fields = err?.fields && typeof err.fields === 'object' ? Object.entries(err.fields) : [];
  const detail = fields.map(([k, v]) => `${k}: ${Array.isArray(v) ? v.join(' ') : typeof v === 'object' ? JSON.stringify(v) : v}`).join('; ');
  return `${err?.message || String(err)}${detail ? ` (${detail})` : ''}`;
}

function isOwn(a) {
  return Boolean(a && state.me && a.annotator === state.me.username);
}

/** The closed panel that made this annotation read-only for the signed-in expert, if any. */
function frozenBy(a) {
  return a ? (state.lock.frozen.get(a.id) ?? null) : null;
}

function editable(a) {
  return Boolean(a && isOwn(a) && state.canAnnotate && !frozenBy(a));
}

function refreshLock() {
  state.lock = panelLock({ panels: state.panels, takeId: state.takeId, me: state.me, annotations: state.annotations });
}

function selected() {
  return state.annotations.find((a) => a.id === state.selectedId) ?? null;
}

function secondsOf(frames) {
  return frames / (state.fps || 30);
}

// ---- drafts -----------------------------------------------------------------------------

function newDraft(start, end, region = state.region) {
  return { id: null, start_frame: start, end_frame: end, body_region: region, space: 0, weight: 0, time: 0, flow: 0, state_drive: '', confidence: null, comment: '' };
}

function draftFromAnnotation(a) {
  const d = { id: a.id };
  for (const k of EDITABLE_FIELDS) d[k] = a[k];
  for (const f of FACTORS) d[f.key] = snapValue(a[f.key]);
  d.state_drive = a.state_drive || '';
  d.comment = a.comment || '';
  return d;
}

/** Span marking transitions; a finished span opens in the editor. */
function dispatchMark(action) {
  if (!state.canAnnotate) return;
  if (state.lock.blocked) {
    flash(`${panelName(state.lock.blocked)} is closed: no new annotations on this take.`);
    return;
  }
  const before = state.mark;
  state.mark = markReducer(state.mark, action, state.frameCount);
  if (state.mark.phase === 'span' && (before !== state.mark)) {
    const { start, end } = state.mark;
    if (state.draft && state.draft.id === null) {
      state.draft.start_frame = start;
      state.draft.end_frame = end;
    } else {
      state.selectedId = null;
      state.draft = newDraft(start, end, state.draft?.body_region ?? state.region);
    }
    state.error = null;
  }
  renderMarkStatus();
  renderTimeline();
  renderEditor();
}

function cancelEditing() {
  // A mark in progress is cancelled first; an open span / draft goes with the next Esc.
  if (state.mark.phase === 'started' || state.mark.phase === 'dragging') state.mark = IDLE;
  else if (state.draft || state.mark.phase === 'span') {
    state.mark = IDLE;
    state.draft = null;
    state.selectedId = null;
  } else state.selectedId = null;
  state.error = null;
  renderMarkStatus();
  renderTimeline();
  renderEditor();
}

function select(id) {
  state.selectedId = id;
  state.mark = IDLE;
  state.error = null;
  const a = selected();
  state.draft = editable(a) ? draftFromAnnotation(a) : null;
  if (a) state.region = a.body_region;
  renderMarkStatus();
  renderTimeline();
  renderEditor();
}

function segmentFor(start, end) {
  return state.segments.find((s) => s.start_frame <= start && end <= s.end_frame) ?? null;
}

/** The typed-span error of this draft, if its start / end inputs hold a refused span. */
function spanErrorFor(draft) {
  return draft && state.spanError?.draft === draft ? state.spanError.message : null;
}

async function save() {
  const d = state.draft;
  if (!d || state.saving || !state.canAnnotate) return null;
  const typed = spanErrorFor(d);
  if (typed) {
    state.error = null;
    renderEditor();
    editorEls.start?.focus();
    return null;
  }
  if (!(d.end_frame > d.start_frame)) {
    state.error = 'The span is empty: its end must come after its start.';
    renderEditor();
    return null;
  }
  state.saving = true;
  state.error = null;
  renderEditor();
  try {
    let saved;
    if (d.id === null) {
      const body = { take: Number(state.takeId) };
      for (const k of EDITABLE_FIELDS) body[k] = d[k];
      const seg = segmentFor(d.start_frame, d.end_frame);
      if (seg) body.segment = seg.id;
      saved = await createAnnotation(body);
      state.annotations.push(saved);
    } else {
      const original = state.annotations.find((a) => a.id === d.id);
      const patch = {};
      for (const k of EDITABLE_FIELDS) if (!original || original[k] !== d[k]) patch[k] = d[k];
      saved = Object.keys(patch).length ? await updateAnnotation(d.id, patch) : original;
      state.annotations = state.annotations.map((a) => (a.id === saved.id ? saved : a));
    }
    state.saving = false;
    state.mark = IDLE;
    state.selectedId = saved.id;
    state.draft = draftFromAnnotation(saved);
    state.region = saved.body_region;
    flash(`Saved ${regionLabel(saved.body_region).toLowerCase()} ${saved.start_frame}–${saved.end_frame}`);
    renderAll();
    loadAgreement();
    return saved;
  } catch (err) {
    state.saving = false;
    state.error = describeError(err);
    renderEditor();
    return null;
  }
}

async function removeSelected() {
  const a = selected();
  if (!editable(a) || state.saving) return false;
  state.saving = true;
  renderEditor();
  try {
    await deleteAnnotation(a.id);
    state.annotations = state.annotations.filter((x) => x.id !== a.id);
    state.selectedId = null;
    state.draft = null;
    state.saving = false;
    renderAll();
    showUndo(a);
    loadAgreement();
    return true;
  } catch (err) {
    state.saving = false;
    state.error = describeError(err);
    renderEditor();
    return false;
  }
}

// ---- undo toast ---------------------------------------------------------------------------

const UNDO_MS = 8000;
let undoTimer = null;

function hideUndo() {
  clearTimeout(undoTimer);
  const box = $('an-undo');
  if (box) box.remove();
}

/** "Annotation deleted · Undo" for a few seconds; Undo re-creates it with the same values. */
function showUndo(a) {
  hideUndo();
  const box = el(
    'div',
    { class: 'an-undo', id: 'an-undo', role: 'status', 'aria-live': 'polite' },
    el('span', { text: `Deleted ${regionLabel(a.body_region).toLowerCase()} ${a.start_frame}–${a.end_frame}` }),
    el('button', { type: 'button', class: 'btn btn-small', id: 'an-undo-btn', text: 'Undo', onclick: () => undoDelete(a) }),
    el('button', { type: 'button', class: 'an-undo-close', 'aria-label': 'Dismiss', text: '×', onclick: () => hideUndo() }),
  );
  document.body.append(box);
  undoTimer = setTimeout(hideUndo, UNDO_MS);
}

async function undoDelete(a) {
  hideUndo();
  const body = { take: Number(state.takeId) };
  for (const k of EDITABLE_FIELDS) body[k] = a[k];
  if (a.segment) body.segment = a.segment;
  try {
    const restored = await createAnnotation(body);
    state.annotations.push(restored);
    state.selectedId = restored.id;
    state.draft = draftFromAnnotation(restored);
    state.region = restored.body_region;
    state.error = null;
    renderAll();
    flash('Annotation restored');
    loadAgreement();
  } catch (err) {
    state.error = `Undo failed: ${describeError(err)}`;
    renderEditor();
  }
}

let flashTimer = null;
function flash(text) {
  const box = $('mark-status');
  box.textContent = text;
  box.className = 'an-mark-status is-flash';
  box.hidden = false;
  clearTimeout(flashTimer);
  flashTimer = setTimeout(() => renderMarkStatus(), 1600);
}

function renderMarkStatus() {
  const box = $('mark-status');
  clearTimeout(flashTimer);
  const m = state.mark;
  if (m.phase === 'started') {
    box.className = 'an-mark-status is-marking';
    box.replaceChildren(el('span', { class: 'rec-dot' }), `Marking from frame ${m.start} — press `, el('kbd', { text: ']' }), ' to close the span');
    box.hidden = false;
  } else if (m.phase === 'dragging') {
    box.className = 'an-mark-status is-marking';
    box.textContent = `Selecting frames ${m.start}–${m.end}`;
    box.hidden = false;
  } else box.hidden = true;
}

// ---- timeline ---------------------------------------------------------------------------

function pctStyle(start, end) {
  const l = frameToPct(start, state.frameCount);
  const r = frameToPct(end, state.frameCount);
  return `left:${l.toFixed(3)}%;width:${Math.max(r - l, 0.15).toFixed(3)}%`;
}

function trackRow(kind, label, children, { region = null, lanes = 1, sub = '' } = {}) {
  return el(
    'div',
    { class: `tl-row tl-${kind}${region && region === activeRegion() ? ' is-active' : ''}`, dataset: region ? { region } : {}, style: `--lanes:${lanes}` },
    el('div', { class: 'tl-label' }, el('span', { class: 'tl-label-text', text: label }), sub ? el('span', { class: 'tl-label-sub', text: sub }) : null),
    el('div', { class: 'tl-track', dataset: { kind, ...(region ? { region } : {}) } }, ...children),
  );
}

function activeRegion() {
  return state.draft?.body_region ?? (selected()?.body_region || null);
}

function renderTimeline() {
  const root = $('timeline');
  if (!state.frames) return;
  const annotators = [...new Set(state.annotations.map((a) => a.annotator))];
  const colors = stableAnnotatorColors(annotators, state.me?.username);
  const editingRegion = state.draft?.body_region ?? (state.mark.phase !== 'idle' ? state.region : null);
  const regions = visibleRegions(state.annotations, editingRegion);

  const ticks = rulerTicks(state.frameCount, state.fps, 12).map((t) => {
    const pct = frameToPct(t.frame, state.frameCount);
    // A tick near the right end puts its label to the left of its line, inside the track.
    const place = pct > 92 ? { class: 'tl-tick tl-tick-end', style: `right:${100 - pct}%` } : { class: 'tl-tick', style: `left:${pct}%` };
    return el('div', place, el('span', { text: `${t.frame}` }), el('span', { class: 'tl-tick-s', text: `${formatClock(t.seconds, 1)}` }));
  });
  const rows = [trackRow('ruler', 'Frame', ticks)];

  const segs = [...state.segments].sort((a, b) => a.start_frame - b.start_frame).map((s) =>
    el(
      'button',
      {
        type: 'button',
        class: `tl-seg${state.selectedSegment === s.id ? ' is-selected' : ''}`,
        style: pctStyle(s.start_frame, s.end_frame),
        title: `${s.name}: frames ${s.start_frame}–${s.end_frame}${s.notes ? ` · ${s.notes}` : ''}`,
        dataset: { segment: String(s.id) },
        tabindex: '-1',
      },
      el('span', { text: s.name }),
    ),
  );
  rows.push(trackRow('segments', 'Segments', segs.length ? segs : [el('span', { class: 'tl-empty', text: state.canSegment ? 'No segments yet — split the take at the playhead (Segments panel)' : 'No segments' })]));

  const dis = (state.agreement?.disagreements ?? []).map((d, i) => ({ ...d, id: i }));
  if (dis.length) {
    const { lanes: disLanes, count: disCount } = packLanes(dis);
    rows.push(
      trackRow(
        'disagree',
        'Disagreement',
        dis.map((d) =>
          el('div', {
            class: 'tl-dis',
            style: `${pctStyle(d.start_frame, d.end_frame)};--c:${FACTOR_COLORS[d.factor] ?? '#f04438'};--lane:${disLanes.get(d.id) ?? 0}`,
            title: `${capitalize(d.factor)}: annotators disagree on frames ${d.start_frame}–${d.end_frame}`,
          }, el('span', { text: capitalize(d.factor) })),
        ),
        { lanes: disCount, sub: state.agreementRegion === 'whole_body' ? '' : regionLabel(state.agreementRegion) },
      ),
    );
  }

  for (const region of regions) {
    const items = state.annotations.filter((a) => a.body_region === region);
    const { lanes, count } = packLanes(items, state.me?.username);
    const blocks = items.map((a) => {
      const own = isOwn(a);
      const lane = lanes.get(a.id) ?? 0;
      return el(
        'button',
        {
          type: 'button',
          tabindex: '-1',
          class: `tl-ann${own ? ' is-own' : ' is-other'}${a.id === state.selectedId ? ' is-selected' : ''}`,
          style: `${pctStyle(a.start_frame, a.end_frame)};--lane:${lane};--c:${colors.get(a.annotator)}`,
          dataset: { annotation: String(a.id) },
          title: `${a.annotator}${own ? ' (you)' : ''} · frames ${a.start_frame}–${a.end_frame} · ${effortSummary(a)}${a.comment ? ` · “${a.comment}”` : ''}`,
        },
        el('span', { class: 'tl-ann-text', text: effortSummary(a) }),
      );
    });
    const live = region === editingRegion ? liveElement() : null;
    rows.push(trackRow('region', regionLabel(region), [...blocks, live], { region, lanes: count, sub: items.length ? `${items.length}` : '' }));
  }
  if (regions.length === 0) {
    rows.push(el('div', { class: 'tl-row tl-placeholder' }, el('div', { class: 'tl-label' }), el('div', { class: 'tl-track tl-empty', text: state.canAnnotate ? 'No annotations yet. Play the take and press [ … ] to mark a span, or drag on a row.' : 'No annotations on this take.' })));
  }

  const legendItems = [...colors.entries()].filter(([name]) => annotators.includes(name) || name === state.me?.username);
  const head = el(
    'div',
    { class: 'tl-head' },
    el('h2', { text: 'Annotations' }),
    el('span', { class: 'muted', text: `${state.annotations.length} on ${regions.length} region${regions.length === 1 ? '' : 's'}` }),
    el('ul', { class: 'tl-legend' }, legendItems.map(([name, c]) => el('li', {}, el('span', { class: 'tl-swatch', style: `--c:${c}` }), name === state.me?.username ? `${name} (you)` : name))),
    el('span', { class: 'spacer' }),
    state.canAnnotate
      ? el(
          'label',
          { class: 'field' },
          el('span', { class: 'field-label', text: 'Mark on' }),
          el(
            'select',
            {
              id: 'mark-region',
              'aria-label': 'Body region for new marks',
              onchange: (e) => {
                state.region = e.target.value;
                if (state.draft) state.draft.body_region = state.region;
                renderTimeline();
                renderEditor();
              },
            },
            BODY_REGIONS.map((r) => el('option', { value: r.key, text: r.label, selected: r.key === (state.draft?.body_region ?? state.region) })),
          ),
        )
      : null,
  );
  const othersHidden = annotators.length <= 1 && state.annotations.length > 0 && annotators[0] === state.me?.username;
  setChildren(
    root,
    head,
    el('div', { class: 'tl-body', id: 'tl-body' }, ...rows, el('div', { class: 'tl-playhead', id: 'tl-playhead' })),
    othersHidden ? el('p', { class: 'tl-note muted', text: 'Only your own annotations are shown: nobody else has annotated this take yet, or a panel you sit on is open and keeps the others’ hidden (blind annotation).' }) : null,
    lockNote(),
  );
  updatePlayhead();
}

/** Why the signed-in expert's annotations here are read-only, if a closed panel froze them. */
function lockNote() {
  if (!state.canAnnotate) return null;
  const { blocked, frozen } = state.lock;
  const panel = blocked ?? frozen.values().next().value ?? null;
  if (!panel) return null;
  const text = blocked
    ? `${panelName(panel)} froze its results: your annotations on this take are read-only and no new ones can be added.`
    : `${panelName(panel)} froze the ${frozen.size} annotation${frozen.size === 1 ? '' : 's'} you made under it: ${frozen.size === 1 ? 'it is' : 'they are'} read-only.`;
  return el('p', { class: 'tl-note tl-locked', id: 'tl-locked', role: 'status', text });
}

function liveElement() {
  const span = liveSpan(state.mark, viewer?.frame ?? 0, state.frameCount) ?? (state.draft && state.draft.id === null ? { start: state.draft.start_frame, end: state.draft.end_frame } : null);
  if (!span) return null;
  return el('div', { class: `tl-live${span.open ? ' is-open' : ''}`, id: 'tl-live', style: pctStyle(span.start, span.end) });
}

function updatePlayhead() {
  const head = $('tl-playhead');
  if (!head || !viewer) return;
  const f = viewer.frame;
  const frac = state.frameCount > 0 ? (f + 0.5) / state.frameCount : 0;
  head.style.left = `calc(var(--tl-label) + (100% - var(--tl-label)) * ${frac.toFixed(5)})`;
  if (state.mark.phase === 'started') {
    const live = $('tl-live');
    const span = liveSpan(state.mark, f, state.frameCount);
    if (live && span) live.setAttribute('style', pctStyle(span.start, span.end));
    else renderTimeline();
  }
}

function bindTimeline() {
  const root = $('timeline');
  let drag = null;
  // The timeline re-renders while dragging, so frames come from the rect taken at pointerdown.
  const frameAt = (rect, e) => xToFrame(e.clientX - rect.left, rect.width, state.frameCount);
  const onMove = (e) => {
    if (!drag) return;
    const frame = frameAt(drag.rect, e);
    if (drag.kind === 'region' && state.canAnnotate) {
      if (!drag.moved && Math.abs(e.clientX - drag.x) < 4) return;
      if (!drag.moved) {
        drag.moved = true;
        state.region = drag.region;
        if (state.draft && state.draft.id !== null) {
          state.draft = null;
          state.selectedId = null;
        }
        if (state.draft) state.draft.body_region = drag.region;
        dispatchMark({ type: 'dragStart', frame: drag.frame });
      }
      dispatchMark({ type: 'dragMove', frame });
    } else {
      viewer.setFrame(frame);
    }
  };
  const onUp = (e) => {
    window.removeEventListener('pointermove', onMove);
    window.removeEventListener('pointerup', onUp);
    window.removeEventListener('pointercancel', onUp);
    if (!drag) return;
    const d = drag;
    drag = null;
    if (d.kind !== 'region' || !state.canAnnotate) return;
    if (d.moved) {
      if (state.draft && state.draft.id === null) state.draft.body_region = d.region;
      else state.draft = null;
      state.region = d.region;
      dispatchMark({ type: 'dragEnd' });
    } else {
      viewer.pause();
      viewer.setFrame(frameAt(d.rect, e));
    }
  };
  root.addEventListener('pointerdown', (e) => {
    if (e.button !== 0 || !state.frames) return;
    const ann = e.target.closest('.tl-ann');
    if (ann) {
      select(Number(ann.dataset.annotation));
      return;
    }
    const seg = e.target.closest('.tl-seg');
    if (seg) {
      state.selectedSegment = Number(seg.dataset.segment);
      const s = state.segments.find((x) => x.id === state.selectedSegment);
      if (s) viewer.setFrame(s.start_frame);
      renderTimeline();
      renderSegments();
      return;
    }
    const track = e.target.closest('.tl-track');
    if (!track || !track.dataset.kind) return;
    e.preventDefault();
    const rect = track.getBoundingClientRect();
    const frame = frameAt(rect, e);
    drag = { rect, x: e.clientX, frame, region: track.dataset.region, kind: track.dataset.kind, moved: false };
    window.addEventListener('pointermove', onMove);
    window.addEventListener('pointerup', onUp);
    window.addEventListener('pointercancel', onUp);
    if (drag.kind !== 'region' || !state.canAnnotate) {
      viewer.pause();
      viewer.setFrame(frame);
    }
  });
}

// ---- editor -----------------------------------------------------------------------------

const editorEls = {};

function buildEditor() {
  const root = $('editor');
  const factorRows = FACTORS.map((f, i) => {
    const input = el('input', {
      type: 'range',
      min: '-1',
      max: '1',
      step: '0.05',
      value: '0',
      class: 'effort-slider',
      id: `f-${f.key}`,
      dataset: { factor: f.key },
      'aria-label': `${f.label}: ${f.negative} (−1) to ${f.positive} (+1), 0 not exhibited`,
    });
    input.addEventListener('input', () => {
      if (!state.draft) return;
      state.draft[f.key] = snapValue(input.value);
      state.activeFactor = f.key;
      renderEditor();
    });
    input.addEventListener('focus', () => {
      state.activeFactor = f.key;
      renderEditorFocus();
    });
    input.addEventListener('dblclick', () => {
      if (!state.draft) return;
      state.draft[f.key] = 0;
      renderEditor();
    });
    const value = el('span', { class: 'effort-value' });
    const row = el(
      'div',
      { class: 'effort-row', dataset: { factor: f.key }, style: `--fc:${FACTOR_COLORS[f.key]}` },
      el('div', { class: 'effort-head' }, el('kbd', { text: String(i + 1) }), el('label', { for: `f-${f.key}`, class: 'effort-name', text: f.label }), value),
      el(
        'div',
        { class: 'effort-track' },
        el('span', { class: 'pole pole-neg', text: f.negative }),
        el('div', { class: 'effort-slider-wrap' }, el('div', { class: 'effort-fill' }), el('div', { class: 'effort-zero', title: '0 = not exhibited' }), input),
        el('span', { class: 'pole pole-pos', text: f.positive }),
      ),
      el('div', { class: 'effort-zero-label', text: 'not exhibited' }),
    );
    editorEls[f.key] = { input, value, row };
    return row;
  });
  const region = el('select', { id: 'ed-region', 'aria-label': 'Body region' }, BODY_REGIONS.map((r) => el('option', { value: r.key, text: r.label })));
  region.addEventListener('change', () => {
    if (!state.draft) return;
    state.draft.body_region = region.value;
    state.region = region.value;
    renderTimeline();
  });
  const sd = el(
    'select',
    { id: 'ed-state-drive', 'aria-label': 'State or drive' },
    el('option', { value: '', text: '— none —' }),
    el('optgroup', { label: 'States (two factors)' }, STATES.map((s) => el('option', { value: s, text: capitalize(s) }))),
    el('optgroup', { label: 'Drives (three factors)' }, DRIVES.map((s) => el('option', { value: s, text: capitalize(s) }))),
  );
  sd.addEventListener('change', () => {
    if (state.draft) state.draft.state_drive = sd.value;
  });
  const confOn = el('input', { type: 'checkbox', id: 'ed-conf-on' });
  const conf = el('input', { type: 'range', min: '0', max: '1', step: '0.05', value: '0.5', id: 'ed-confidence', 'aria-label': 'Confidence' });
  const confValue = el('span', { class: 'effort-value', id: 'ed-conf-value' });
  confOn.addEventListener('change', () => {
    if (!state.draft) return;
    state.draft.confidence = confOn.checked ? Number(conf.value) : null;
    renderEditor();
  });
  conf.addEventListener('input', () => {
    if (!state.draft) return;
    state.draft.confidence = Math.round(Number(conf.value) * 100) / 100;
    renderEditor();
  });
  const comment = el('textarea', { id: 'ed-comment', rows: '2', placeholder: 'Comment (Ctrl+Enter saves)', 'aria-label': 'Comment' });
  comment.addEventListener('input', () => {
    if (state.draft) state.draft.comment = comment.value;
  });
  const start = el('input', { type: 'number', id: 'ed-start', min: '0', step: '1', 'aria-label': 'Start frame' });
  const endIn = el('input', { type: 'number', id: 'ed-end', min: '1', step: '1', 'aria-label': 'End frame (exclusive)' });
  const onSpan = () => {
    if (!state.draft) return;
    // A bad span is refused with a message (and Save stays refused) instead of being clamped
    // into a span nobody typed; the error belongs to this draft only.
    const span = checkTypedSpan(start.value, endIn.value, state.frameCount);
    if (span.error) {
      state.spanError = { draft: state.draft, message: span.error };
      renderEditor();
      return;
    }
    state.spanError = null;
    state.draft.start_frame = span.start;
    state.draft.end_frame = span.end;
    renderTimeline();
    renderEditor();
  };
  start.addEventListener('change', onSpan);
  endIn.addEventListener('change', onSpan);
  const saveBtn = el('button', { type: 'button', class: 'btn btn-primary', id: 'ed-save', onclick: () => save() }, 'Save ', el('kbd', { text: 'Enter' }));
  const delBtn = el('button', { type: 'button', class: 'btn btn-danger', id: 'ed-delete', onclick: () => removeSelected() }, 'Delete');
  const cancelBtn = el('button', { type: 'button', class: 'btn', id: 'ed-cancel', onclick: () => cancelEditing() }, 'Cancel ', el('kbd', { text: 'Esc' }));
  const playSpan = el('button', {
    type: 'button',
    class: 'btn btn-small',
    id: 'ed-play-span',
    title: 'Jump to the span start and play',
    text: 'Go',
    onclick: () => {
      const d = state.draft ?? selected();
      if (!d) return;
      viewer.setFrame(d.start_frame);
      viewer.play();
    },
  });
  Object.assign(editorEls, { region, sd, confOn, conf, confValue, comment, start, end: endIn, saveBtn, delBtn, cancelBtn, playSpan });

  const title = el('h2', { id: 'editor-title', text: 'Annotation' });
  const sub = el('div', { class: 'editor-sub', id: 'editor-sub' });
  const empty = el('div', { class: 'editor-empty', id: 'editor-empty' });
  const form = el(
    'div',
    { class: 'editor-form', id: 'editor-form' },
    el('div', { class: 'editor-grid' },
      el('div', { class: 'ed-field' }, el('span', { class: 'field-label', text: 'Span (frames)', title: 'Start and end frame; the end is exclusive' }), el('span', { class: 'span-inputs' }, start, '–', endIn, playSpan)),
      el('label', { class: 'ed-field' }, el('span', { class: 'field-label', text: 'Body region' }), region),
    ),
    el('div', { class: 'effort-rows' }, factorRows),
    el('div', { class: 'editor-grid' },
      el('label', { class: 'ed-field' }, el('span', { class: 'field-label', text: 'State / drive' }), sd),
      el('div', { class: 'ed-field ed-conf' }, el('label', { class: 'toggle conf-toggle' }, confOn, el('span', { class: 'field-label', text: 'Confidence' }), confValue), conf),
    ),
    comment,
    el('div', { class: 'notice notice-error', id: 'editor-error', role: 'alert', hidden: true }),
    el('div', { class: 'editor-actions' }, saveBtn, cancelBtn, el('span', { class: 'spacer' }), delBtn),
  );
  root.replaceChildren(el('div', { class: 'panel-head' }, title, el('span', { class: 'spacer' }), sub), empty, form);
}

function renderEditorFocus() {
  for (const f of FACTORS) editorEls[f.key].row.classList.toggle('is-active', f.key === state.activeFactor);
}

function renderEditor() {
  if (!editorEls.region) return;
  const d = state.draft;
  const a = selected();
  const readonly = !d;
  const view = d ?? (a ? draftFromAnnotation(a) : null);
  $('editor-empty').hidden = Boolean(view);
  $('editor-form').hidden = !view;
  $('editor').classList.toggle('is-readonly', readonly && Boolean(view));
  if (!view) {
    $('editor-title').textContent = 'Annotation';
    $('editor-sub').textContent = '';
    $('editor-empty').replaceChildren(
      ...(state.canAnnotate && state.lock.blocked
        ? [
            el('p', { id: 'editor-locked', text: `${panelName(state.lock.blocked)}: its results are frozen, so your annotations on this take are read-only and no new ones can be added.` }),
            el('p', { class: 'muted', text: 'A researcher may open a new panel on this take. Click an annotation on the timeline to see its values.' }),
          ]
        : state.canAnnotate
        ? [
            el('p', {}, 'Play the take and press ', el('kbd', { text: '[' }), ' at the start of a movement quality and ', el('kbd', { text: ']' }), ' at its end, or drag across a timeline row.'),
            el('p', { class: 'muted', text: 'Click an annotation on the timeline to edit it.' }),
          ]
        : [el('p', { class: 'muted', text: state.me ? 'Read-only: annotating needs the Laban expert role. Click an annotation on the timeline to see its values.' : 'Loading…' })]),
    );
    return;
  }
  const title = d ? (d.id === null ? 'New annotation' : `Annotation #${d.id}`) : `Annotation #${a.id}`;
  $('editor-title').textContent = title;
  const frozen = frozenBy(a);
  $('editor-sub').textContent = a && !isOwn(a) ? `by ${a.annotator} · read-only` : frozen ? 'by you · read-only (panel closed)' : d && d.id === null ? 'unsaved' : a ? `by you · ${regionLabel(a.body_region)}` : '';
  const e = editorEls;
  const spanError = spanErrorFor(d);
  if (!spanError) {
    // Keep a refused span as typed, so the annotator sees what to correct.
    e.start.value = String(view.start_frame);
    e.end.value = String(view.end_frame);
  }
  e.start.classList.toggle('is-invalid', Boolean(spanError));
  e.end.classList.toggle('is-invalid', Boolean(spanError));
  e.start.max = String(state.frameCount - 1);
  e.end.max = String(state.frameCount);
  e.region.value = view.body_region;
  for (const f of FACTORS) {
    const v = snapValue(view[f.key]);
    const { input, value, row } = e[f.key];
    if (document.activeElement !== input || Number(input.value) !== v) input.value = String(v);
    value.textContent = describeValue(f.key, v);
    value.classList.toggle('is-zero', v === 0);
    const frac = valueToPct(v) / 100;
    row.style.setProperty('--from', String(Math.min(frac, 0.5)));
    row.style.setProperty('--to', String(Math.max(frac, 0.5)));
    row.classList.toggle('is-active', f.key === state.activeFactor);
  }
  e.sd.value = view.state_drive || '';
  const hasConf = view.confidence !== null && view.confidence !== undefined;
  e.confOn.checked = hasConf;
  e.conf.disabled = readonly || !hasConf;
  if (hasConf) e.conf.value = String(view.confidence);
  e.confValue.textContent = hasConf ? Number(view.confidence).toFixed(2) : '—';
  if (document.activeElement !== e.comment) e.comment.value = view.comment || '';
  for (const c of [e.start, e.end, e.region, e.sd, e.confOn, e.comment, ...FACTORS.map((f) => e[f.key].input)]) c.disabled = readonly || state.saving || (c === e.conf && !hasConf);
  e.saveBtn.hidden = readonly;
  e.cancelBtn.hidden = readonly;
  e.delBtn.hidden = readonly || d.id === null;
  e.saveBtn.disabled = state.saving;
  e.delBtn.disabled = state.saving;
  const err = $('editor-error');
  const message = spanError || state.error;
  err.hidden = !message;
  err.textContent = message || '';
}

// ---- segments ---------------------------------------------------------------------------

async function splitAtPlayhead() {
  const frame = viewer.frame;
  const plan = splitPlan(state.segments, frame, state.frameCount);
  const status = $('seg-status');
  if (plan.error) {
    status.textContent = plan.error;
    return;
  }
  const nameInput = $('seg-name');
  const typed = nameInput.value.trim();
  try {
    for (const p of plan.patch) {
      const updated = await updateSegment(p.id, { end_frame: p.end_frame });
      state.segments = state.segments.map((s) => (s.id === updated.id ? updated : s));
    }
    const names = splitNames(plan, state.segments, typed);
    for (const [i, c] of plan.create.entries()) {
      const name = names[i];
      const created = await createSegment({ take: Number(state.takeId), name, ...c });
      state.segments.push(created);
      state.selectedSegment = created.id;
    }
    nameInput.value = '';
    status.textContent = `Split at frame ${frame}.`;
  } catch (err) {
    status.textContent = describeError(err);
  }
  renderTimeline();
  renderSegments();
  renderSplitHint();
  loadAgreement();
}

async function renameSegment(seg, name) {
  const clean = name.trim();
  if (!clean || clean === seg.name) return;
  try {
    const updated = await updateSegment(seg.id, { name: clean });
    state.segments = state.segments.map((s) => (s.id === updated.id ? updated : s));
    $('seg-status').textContent = `Renamed to “${clean}”.`;
  } catch (err) {
    $('seg-status').textContent = describeError(err);
  }
  renderTimeline();
  renderSegments();
  loadAgreement();
}

async function removeSegment(seg) {
  try {
    await deleteSegment(seg.id);
    state.segments = state.segments.filter((s) => s.id !== seg.id);
    if (state.selectedSegment === seg.id) state.selectedSegment = null;
    $('seg-status').textContent = `Deleted “${seg.name}”.`;
  } catch (err) {
    $('seg-status').textContent = describeError(err);
  }
  renderTimeline();
  renderSegments();
  renderSplitHint();
  loadAgreement();
}

function renderSegments() {
  const root = $('segments-panel');
  const sorted = [...state.segments].sort((a, b) => a.start_frame - b.start_frame);
  const status = $('seg-status')?.textContent ?? '';
  const rows = sorted.map((s) =>
    el(
      'li',
      { class: `seg-item${state.selectedSegment === s.id ? ' is-selected' : ''}`, dataset: { segment: String(s.id) } },
      canEditSegment(s, state.me)
        ? el('input', {
            type: 'text',
            class: 'seg-name-input',
            value: s.name,
            'aria-label': `Name of segment ${s.start_frame}–${s.end_frame}`,
            onchange: (e) => renameSegment(s, e.target.value),
            onkeydown: (e) => {
              if (e.key === 'Enter') e.target.blur();
            },
          })
        : el('span', { class: 'seg-name', text: s.name }),
      el('button', {
        type: 'button',
        class: 'btn btn-small seg-range',
        title: 'Go to the segment start',
        text: `${s.start_frame}–${s.end_frame}`,
        onclick: () => {
          state.selectedSegment = s.id;
          viewer.setFrame(s.start_frame);
          renderTimeline();
          renderSegments();
        },
      }),
      canEditSegment(s, state.me) ? el('button', { type: 'button', class: 'btn btn-small btn-danger', 'aria-label': `Delete segment ${s.name}`, title: 'Delete segment', text: '×', onclick: () => removeSegment(s) }) : null,
    ),
  );
  setChildren(
    root,
    el('div', { class: 'panel-head' }, el('h2', { id: 'segments-title', text: 'Segments' }), el('span', { class: 'muted', text: `${sorted.length} phrase component${sorted.length === 1 ? '' : 's'}` })),
    rows.length ? el('ul', { class: 'seg-list' }, rows) : el('p', { class: 'muted seg-empty', text: 'The take has no segments.' }),
    state.canSegment
      ? el(
          'div',
          { class: 'seg-tools' },
          el('input', { type: 'text', id: 'seg-name', placeholder: nextSegmentName(state.segments), 'aria-label': 'Name of the new segment', 'aria-describedby': 'seg-name-hint' }),
          el('button', { type: 'button', class: 'btn btn-small', id: 'seg-split', title: 'Split the take (or the segment under the playhead) at the current frame', onclick: () => splitAtPlayhead() }, `Split at frame ${viewer?.frame ?? 0}`),
        )
      : null,
    state.canSegment ? el('div', { class: 'seg-name-hint muted', id: 'seg-name-hint' }) : null,
    el('div', { class: 'muted seg-status', id: 'seg-status', role: 'status', text: status }),
  );
}

// ---- agreement --------------------------------------------------------------------------

const fmt = formatStat;

function renderAgreement() {
  const body = $('agreement-body');
  const info = $('agreement-info');
  const ag = state.agreement;
  if (state.agreementError) {
    body.replaceChildren(el('div', { class: 'notice notice-error', text: state.agreementError }));
    info.textContent = '';
    return;
  }
  if (!ag) {
    body.replaceChildren(el('div', { class: 'muted', text: 'Loading agreement…' }));
    return;
  }
  info.textContent = `${ag.annotators?.length ?? 0} annotator${ag.annotators?.length === 1 ? '' : 's'}${ag.annotators?.length ? `: ${ag.annotators.join(', ')}` : ''}${ag.frame_step ? ` · every ${ag.frame_step} frames` : ''}`;
  const segs = Array.isArray(ag.segments) ? ag.segments : [];
  if (segs.length === 0) {
    body.replaceChildren(el('div', { class: 'muted', text: 'No agreement yet: it needs annotations from at least two annotators.' }));
    return;
  }
  const head = el(
    'thead',
    {},
    el('tr', {}, el('th', { rowspan: '2', text: 'Segment' }), el('th', { rowspan: '2', class: 'num', text: 'Frames' }), FACTORS.map((f) => el('th', { colspan: '3', class: 'ag-group', text: f.label })), el('th', { colspan: '3', class: 'ag-group', text: 'State / drive' })),
    el('tr', {}, FACTORS.map(() => [el('th', { class: 'num', text: 'mean' }), el('th', { class: 'num', title: 'median', text: 'med.' }), el('th', { class: 'num ag-greek', text: 'α' })]), el('th', { class: 'num ag-greek', text: 'κ' }), el('th', { class: 'num ag-greek', text: 'α nom.' }), el('th', { text: 'consensus' })),
  );
  const rows = segs.map((s, i) =>
    el(
      'tr',
      { class: i === 0 ? 'ag-whole' : '' },
      el('th', { scope: 'row', text: i === 0 ? `${s.name || 'Whole take'}` : s.name }),
      el('td', { class: 'num', text: `${s.start_frame}–${s.end_frame}` }),
      FACTORS.map((f) => {
        const x = s.factors?.[f.key] ?? {};
        const cell = agreementCell(x, x.annotators);
        return [
          el('td', { class: 'num', title: describeValue(f.key, x.mean ?? 0), text: fmt(x.mean) }),
          el('td', { class: 'num', text: fmt(x.median) }),
          el('td', { class: `num ag-alpha ${cell.cls}`, title: cell.title, text: cell.text }),
        ];
      }),
      el('td', { class: 'num', text: fmt(s.state_drive?.fleiss_kappa) }),
      el('td', { class: `num ${alphaClass(s.state_drive?.alpha_nominal)}`, text: fmt(s.state_drive?.alpha_nominal) }),
      el('td', { text: s.state_drive?.consensus ? capitalize(s.state_drive.consensus) : '—' }),
    ),
  );
  const dis = ag.disagreements ?? [];
  body.replaceChildren(
    el('div', { class: 'table-wrap' }, el('table', { class: 'data-table ag-table' }, head, el('tbody', {}, rows))),
    el(
      'p',
      { class: 'ag-legend muted' },
      'Krippendorff’s α (interval) per factor over frames; “r” where α is undefined (every frame holds the same values): r_wg, the agreement of the annotators’ values (1 exact, 0 as if random). Fleiss’ κ for state/drive. ',
      el('span', { class: 'ag-chip ag-good', text: 'α ≥ 0.8' }), ' ',
      el('span', { class: 'ag-chip ag-ok', text: '0.667–0.8' }), ' ',
      el('span', { class: 'ag-chip ag-poor', text: '< 0.667' }),
      dis.length ? ` · ${dis.length} disagreement span${dis.length === 1 ? '' : 's'} marked on the timeline.` : '',
    ),
  );
}

let agreementSerial = 0;

/** Reloaded after every change to annotations or segments; only the latest answer is shown. */
async function loadAgreement() {
  const mine = ++agreementSerial;
  const btn = $('agreement-refresh');
  btn.disabled = true;
  let agreement = null;
  let error = null;
  try {
    agreement = await getAgreement(state.takeId, { body_region: state.agreementRegion });
  } catch (err) {
    error = `Agreement unavailable: ${describeError(err)}`;
  }
  if (mine !== agreementSerial) return;
  state.agreement = agreement;
  state.agreementError = error;
  btn.disabled = false;
  renderAgreement();
  renderTimeline();
}

// ---- import / export ----------------------------------------------------------------------

function bindIo() {
  for (const format of ['csv', 'json']) {
    const link = $(`export-${format}`);
    link.href = annotationExportUrl(state.takeId, format);
    link.download = exportFileName(state.takeId, format);
    // The server names the CSV "annotations.csv" (Content-Disposition wins over `download`),
    // so fetch the file and save it under our name.
    link.addEventListener('click', (e) => {
      if (e.button !== 0 || e.ctrlKey || e.metaKey || e.shiftKey) return;
      e.preventDefault();
      downloadExport(format);
    });
  }
  $('import-label').hidden = !state.canAnnotate || Boolean(state.lock.blocked);
  $('import-file').addEventListener('change', async (e) => {
    const file = e.target.files?.[0];
    if (!file) return;
    const status = $('io-status');
    status.textContent = `Importing ${file.name}…`;
    try {
      const res = await importAnnotations(file);
      status.textContent = importSummary(res, file.name);
      state.annotations = await listAnnotations(state.takeId);
      refreshLock();
      renderTimeline();
      loadAgreement();
    } catch (err) {
      status.textContent = `Import failed: ${describeError(err)}`;
    }
    e.target.value = '';
  });
}

async function downloadExport(format) {
  const status = $('io-status');
  const name = exportFileName(state.takeId, format);
  try {
    const res = await fetch(annotationExportUrl(state.takeId, format), { credentials: 'same-origin' });
    if (!res.ok) throw new Error(`HTTP ${res.status}`);
    const url = URL.createObjectURL(await res.blob());
    const a = el('a', { href: url, download: name, hidden: true });
    document.body.append(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(url), 10000);
    status.textContent = `Exported ${name}.`;
  } catch (err) {
    status.textContent = `Export failed: ${describeError(err)}`;
  }
}

// ---- playback & keys ----------------------------------------------------------------------

function renderTransport() {
  const playing = viewer.playing;
  const btn = $('btn-play');
  btn.querySelector('.label').textContent = playing ? 'Pause' : 'Play';
  btn.querySelector('.icon-play').toggleAttribute('hidden', playing);
  btn.querySelector('.icon-pause').toggleAttribute('hidden', !playing);
  btn.classList.toggle('is-playing', playing);
  btn.setAttribute('aria-pressed', String(playing));
  const last = Math.max(state.frameCount - 1, 0);
  const digits = String(last).length;
  $('frame-readout').textContent = `${String(viewer.frame).padStart(digits, '\u2007')} / ${last}`;
  $('time-readout').textContent = `${formatClock(viewer.time, 2)} / ${formatClock(viewer.duration, 2)}`;
  const split = $('seg-split');
  if (split) split.textContent = `Split at frame ${viewer.frame}`;
  renderSplitHint();
}

/** Tell the user which frames the typed name will label. */
function renderSplitHint() {
  const hint = $('seg-name-hint');
  const input = $('seg-name');
  if (!hint || !input || !viewer) return;
  const target = splitTarget(state.segments, viewer.frame, state.frameCount);
  const text = target ? `The name goes to the new segment ${target.start_frame}–${target.end_frame}.` : '';
  if (hint.textContent !== text) hint.textContent = text;
  const ph = target ? `Name for frames ${target.start_frame}–${target.end_frame}` : nextSegmentName(state.segments);
  if (input.placeholder !== ph) input.placeholder = ph;
}

function isTyping(t) {
  return t instanceof HTMLElement && (t.isContentEditable || t.tagName === 'TEXTAREA' || t.tagName === 'SELECT' || (t.tagName === 'INPUT' && !['range', 'checkbox', 'file'].includes(t.type)));
}

function bindKeys() {
  window.addEventListener('keydown', (e) => {
    if (e.defaultPrevented || e.altKey || !state.frames) return;
    const t = e.target;
    if ((e.key === 'Delete' || e.key === 'Backspace') && !isDeleteShortcut(e)) return; // editing a control
    const inEditor = t instanceof Node && $('editor').contains(t);
    if (e.key === 'Escape') {
      if (isTyping(t)) t.blur();
      cancelEditing();
      return;
    }
    if (isTyping(t)) {
      if (e.key === 'Enter' && (e.ctrlKey || e.metaKey) && inEditor) {
        e.preventDefault();
        save();
      }
      return;
    }
    if (e.ctrlKey || e.metaKey) return;
    const factorSlider = t instanceof HTMLInputElement && t.classList.contains('effort-slider');
    switch (e.key) {
      case ' ':
        e.preventDefault();
        viewer.toggle();
        return;
      case '[':
      case 'i':
        e.preventDefault();
        dispatchMark({ type: 'markStart', frame: viewer.frame });
        return;
      case ']':
      case 'o':
        e.preventDefault();
        dispatchMark({ type: 'markEnd', frame: viewer.frame });
        return;
      case 'Enter':
        if (t instanceof HTMLButtonElement || t instanceof HTMLAnchorElement) return;
        if (state.draft) {
          e.preventDefault();
          save();
        }
        return;
      case 'Delete':
      case 'Backspace':
        if (isDeleteShortcut(e) && editable(selected())) {
          e.preventDefault();
          removeSelected();
        }
        return;
      case '1':
      case '2':
      case '3':
      case '4': {
        const f = FACTORS[Number(e.key) - 1];
        state.activeFactor = f.key;
        if (state.draft) {
          e.preventDefault();
          editorEls[f.key].input.focus();
        }
        renderEditorFocus();
        return;
      }
      case '0':
        if (inEditor && state.draft) {
          e.preventDefault();
          state.draft[state.activeFactor] = 0;
          renderEditor();
        }
        return;
      case 'ArrowLeft':
      case 'ArrowRight': {
        const dir = e.key === 'ArrowLeft' ? -1 : 1;
        const otherRange = t instanceof HTMLInputElement && t.type === 'range' && !factorSlider;
        if (inEditor && state.draft && !otherRange) {
          e.preventDefault();
          const key = factorSlider ? t.dataset.factor : state.activeFactor;
          state.activeFactor = key;
          state.draft[key] = nudgeValue(state.draft[key], dir * (e.shiftKey ? 5 : 1));
          renderEditor();
          return;
        }
        if (inEditor) return;
        e.preventDefault();
        viewer.step(dir * (e.shiftKey ? 10 : 1));
        return;
      }
      case 'Home':
        if (inEditor) return;
        e.preventDefault();
        viewer.setFrame(0);
        return;
      case 'End':
        if (inEditor) return;
        e.preventDefault();
        viewer.setFrame(state.frameCount - 1);
        return;
      default:
    }
  });
  window.addEventListener('keyup', (e) => {
    if (e.key === ' ' && e.target instanceof HTMLButtonElement) e.preventDefault();
  });
}

function bindTransport() {
  $('btn-play').addEventListener('click', () => viewer.toggle());
  $('btn-back').addEventListener('click', () => viewer.step(-1));
  $('btn-fwd').addEventListener('click', () => viewer.step(1));
  $('btn-mark-in').addEventListener('click', () => dispatchMark({ type: 'markStart', frame: viewer.frame }));
  $('btn-mark-out').addEventListener('click', () => dispatchMark({ type: 'markEnd', frame: viewer.frame }));
  const speed = $('speed');
  speed.replaceChildren(...SPEEDS.map((s) => el('option', { value: String(s), text: `${s}×`, selected: s === 1 })));
  speed.addEventListener('change', () => viewer.setSpeed(Number(speed.value)));
  const region = $('agreement-region');
  region.replaceChildren(...BODY_REGIONS.map((r) => el('option', { value: r.key, text: r.label })));
  region.addEventListener('change', () => {
    state.agreementRegion = region.value;
    loadAgreement();
  });
  $('agreement-refresh').addEventListener('click', () => loadAgreement());
}

function renderAll() {
  renderTimeline();
  renderEditor();
  renderSegments();
  renderSplitHint();
  renderMarkStatus();
}

function showMessage(kind, title, lines = []) {
  const box = $('an-message');
  box.replaceChildren(el('div', { class: 'viewer-message-title', text: title }), ...lines.map((l) => el('div', { text: l })));
  box.className = `viewer-message viewer-message-${kind}`;
  box.hidden = false;
}

function exposeHooks() {
  window.__annotate = {
    get ready() {
      return state.ready;
    },
    get take() {
      return state.take;
    },
    get annotations() {
      return state.annotations.slice();
    },
    /** Open [start, end) (end exclusive) in the editor as a new annotation. */
    mark(start, end) {
      state.selectedId = null;
      state.draft = null;
      dispatchMark({ type: 'set', start, end });
      return state.draft ? { start: state.draft.start_frame, end: state.draft.end_frame } : null;
    },
    save: () => save(),
    remove: () => removeSelected(),
    select: (id) => select(id),
    state,
    viewer: () => viewer,
  };
}

async function main() {
  exposeHooks();
  const m = window.location.pathname.match(/\/annotate\/(\d+)\/?/);
  if (!m) {
    showMessage('error', 'No take', ['Open this page as /annotate/<take id>/.']);
    return;
  }
  state.takeId = m[1];
  viewer = new MotionViewer($('an-stage'), { labels: false });
  // The viewer's Follow root / Reset view, so the feet stay in view while the walker travels.
  mountViewControls(viewer, document.querySelector('.an-transport'), { before: document.querySelector('.an-transport .spacer'), idPrefix: 'an-view' });
  bindTransport();
  buildEditor();
  renderEditor();
  bindKeys();
  bindTimeline();
  viewer.on('frame', () => {
    renderTransport();
    updatePlayhead();
  });
  viewer.on('state', () => renderTransport());

  let take;
  let frames;
  try {
    [take, frames] = await Promise.all([getTake(state.takeId), getFrames(state.takeId)]);
  } catch (err) {
    state.loadError = describeError(err);
    showMessage('error', `Take #${state.takeId} could not be loaded`, [state.loadError]);
    return;
  }
  state.take = take;
  state.frames = frames;
  state.frameCount = frames.frames;
  state.fps = frames.fps;
  document.title = `Annotate ${take.name || `take ${state.takeId}`} · Expressive Motion Studio`;
  $('an-take-title').replaceChildren(
    el('div', { class: 'an-take-name', text: take.name || `Take ${state.takeId}` }),
    el('div', { class: 'an-take-meta', text: [`#${state.takeId}`, `${formatCount(frames.frames)} frames`, `${formatFps(frames.fps)} fps`, formatClock(frames.frames / frames.fps), take.performer, take.content, take.style].filter(Boolean).join(' · ') }),
  );
  viewer.addTake(frames, { name: take.name || `Take ${state.takeId}` });
  viewer.setFrame(0);

  const [me, annotations, segments, panels] = await Promise.allSettled([getMe(), listAnnotations(state.takeId), listSegments(state.takeId), listPanels()]);
  state.me = me.status === 'fulfilled' ? me.value : { username: '', roles: [] };
  const roles = new Set(state.me.roles ?? []);
  state.canAnnotate = roles.has('laban_expert') || roles.has('admin');
  state.canSegment = state.canAnnotate || roles.has('researcher');
  document.body.dataset.annotateMode = state.canAnnotate ? 'edit' : 'readonly';
  $('mark-buttons').hidden = !state.canAnnotate;
  const problems = [];
  if (me.status === 'rejected') problems.push(`Your roles could not be loaded (${describeError(me.reason)}); the page is read-only.`);
  if (annotations.status === 'fulfilled') state.annotations = annotations.value;
  else problems.push(`Annotations: ${describeError(annotations.reason)}`);
  if (segments.status === 'fulfilled') state.segments = segments.value;
  else problems.push(`Segments: ${describeError(segments.reason)}`);
  // Without the panels the page cannot tell frozen annotations; the server still refuses them.
  if (panels.status === 'fulfilled') state.panels = panels.value;
  refreshLock();
  if (state.lock.blocked) $('mark-buttons').hidden = true;
  bindIo();
  if (problems.length) showMessage('error', 'Some data could not be loaded', problems);
  else $('an-message').hidden = true;
  renderAll();
  renderTransport();
  state.ready = true;
  document.body.dataset.annotateReady = 'true';
  loadAgreement();
}

if (typeof document !== 'undefined' && document.getElementById('an-stage')) {
  main().catch((err) => {
    console.error(err);
    showMessage('error', 'The annotation page failed to start', [describeError(err)]);
  });
}
