/**
 * The annotate page's state without the DOM: the state object itself, what it says about an
 * annotation (own, frozen by a closed panel, editable), and drafts — the editor's copy of an
 * annotation — with the bodies they turn into for the API.
 */
import { FACTORS, regionLabel, snapValue } from '../effort.js';
import { IDLE } from '../marking.js';
import { panelLock, panelName } from '../panels.js';

/** The fields an annotator edits; the rest (annotator, panel, timestamps) the server owns. */
export const EDITABLE_FIELDS = ['start_frame', 'end_frame', 'body_region', 'space', 'weight', 'time', 'flow', 'state_drive', 'confidence', 'comment'];

/** The page's state: one plain object (window.__annotate.state is this object, live). */
export function initialState() {
  return {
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
    // Machine Effort suggestions (GET /api/takes/{id}/effort/, newest first): the model's, not an expert's.
    suggestions: [],
    suggestionError: null,
    agreementRegion: 'whole_body',
    agreementError: null,
    mark: IDLE,
    draft: null,
    spanError: null,
    selectedId: null,
    selectedSegment: null,
    activeFactor: 'space',
    region: 'whole_body',
    saving: false,
    error: null,
    ready: false,
    loadError: null,
    // The timeline's window {start, end} of frames (null: the whole take), a loop over
    // {start, end} while it plays, and an edge being dragged {kind, id, edge, span}.
    view: null,
    loop: null,
    edgeDrag: null,
    // The motion curves lane: which region ('region:<key>') or joint ('joint:<index>') it
    // draws, and its computed curves (ui/annotate/curves.js curveData).
    curveChoice: 'region:whole_body',
    curveData: null,
    // The take's reference video (GET /api/takes/{id}/video/; null: none) and the panel's line.
    video: null,
    videoStatus: '',
  };
}

/** Edit rights from GET /api/me/: experts and admins annotate; researchers also segment. */
export function rolesOf(me) {
  const roles = new Set(me?.roles ?? []);
  const canAnnotate = roles.has('laban_expert') || roles.has('admin');
  return { canAnnotate, canSegment: canAnnotate || roles.has('researcher') };
}

export function isOwn(state, a) {
  return Boolean(a && state.me && a.annotator === state.me.username);
}

/** The closed panel that made this annotation read-only for the signed-in expert, if any. */
export function frozenBy(state, a) {
  return a ? (state.lock.frozen.get(a.id) ?? null) : null;
}

export function editable(state, a) {
  return Boolean(a && isOwn(state, a) && state.canAnnotate && !frozenBy(state, a));
}

export function selectedAnnotation(state) {
  return state.annotations.find((a) => a.id === state.selectedId) ?? null;
}

/** Recomputes which annotations a closed panel froze (after loading or importing). */
export function refreshLock(state) {
  state.lock = panelLock({ panels: state.panels, takeId: state.takeId, me: state.me, annotations: state.annotations });
  return state.lock;
}

/** Why the signed-in expert's annotations here are read-only, if a closed panel froze them. */
export function lockNotice(state) {
  if (!state.canAnnotate) return null;
  const { blocked, frozen } = state.lock;
  const panel = blocked ?? frozen.values().next().value ?? null;
  if (!panel) return null;
  const n = frozen.size;
  const text = blocked
    ? `${panelName(panel)} froze its results: your annotations on this take are read-only and no new ones can be added.`
    : `${panelName(panel)} froze the ${n} annotation${n === 1 ? '' : 's'} you made under it: ${n === 1 ? 'it is' : 'they are'} read-only.`;
  return { panel, text };
}

/** The body region the editor is on: the draft's, else the selected annotation's. */
export function activeRegion(state) {
  return state.draft?.body_region ?? (selectedAnnotation(state)?.body_region || null);
}

/** The segment holding [start, end), which a new annotation is filed under. */
export function segmentFor(segments, start, end) {
  return segments.find((s) => s.start_frame <= start && end <= s.end_frame) ?? null;
}

/** The typed-span error of this draft, if its start / end inputs hold a refused span. */
export function spanErrorFor(state, draft) {
  return draft && state.spanError?.draft === draft ? state.spanError.message : null;
}

export function newDraft(start, end, region = 'whole_body') {
  return { id: null, start_frame: start, end_frame: end, body_region: region, space: 0, weight: 0, time: 0, flow: 0, state_drive: '', confidence: null, comment: '' };
}

export function draftFromAnnotation(a) {
  const d = { id: a.id };
  for (const k of EDITABLE_FIELDS) d[k] = a[k];
  for (const f of FACTORS) d[f.key] = snapValue(a[f.key]);
  d.state_drive = a.state_drive || '';
  d.comment = a.comment || '';
  return d;
}

/** POST body for a new annotation from a draft (or a deleted one, for Undo). */
export function createBody(takeId, values, segment = null) {
  const body = { take: Number(takeId) };
  for (const k of EDITABLE_FIELDS) body[k] = values[k];
  if (segment) body.segment = segment;
  return body;
}

/** PATCH body: only the fields the draft changed (empty when nothing did). */
export function patchFor(original, draft) {
  const patch = {};
  for (const k of EDITABLE_FIELDS) if (!original || original[k] !== draft[k]) patch[k] = draft[k];
  return patch;
}

/** "whole body 12–28": an annotation's region and span, for the status line and the toast. */
export function spanLabel(a) {
  return `${regionLabel(a.body_region).toLowerCase()} ${a.start_frame}–${a.end_frame}`;
}

/** A list with `item` in place of the entry of the same id. */
export function replaceById(list, item) {
  return list.map((x) => (x.id === item.id ? item : x));
}
