/**
 * The annotation editor: the four signed Effort sliders, span, body region, state/drive,
 * confidence and comment. `editorView` decides what it shows for the page state (pure);
 * `buildEditor` makes the controls once and `renderEditor` fills them in.
 */
import { el } from '../dom.js';
import { BODY_REGIONS, DRIVES, FACTORS, STATES, capitalize, describeValue, regionLabel, snapValue, valueToPct } from '../effort.js';
import { panelName } from '../panels.js';
import { FACTOR_COLORS } from './lanes.js';
import { draftFromAnnotation, frozenBy, isOwn, selectedAnnotation, spanErrorFor } from './model.js';

/**
 * What the editor shows: `{empty}` with the reason when nothing is open ('locked', 'edit',
 * 'readonly', 'loading'), else the values and who may change them.
 */
export function editorView(state) {
  const d = state.draft;
  const a = selectedAnnotation(state);
  const values = d ?? (a ? draftFromAnnotation(a) : null);
  if (!values) {
    const empty = state.canAnnotate && state.lock.blocked ? 'locked' : state.canAnnotate ? 'edit' : state.me ? 'readonly' : 'loading';
    return { empty, lockedBy: state.lock.blocked ? panelName(state.lock.blocked) : null };
  }
  const readonly = !d;
  const frozen = frozenBy(state, a);
  const sub = a && !isOwn(state, a) ? `by ${a.annotator} · read-only` : frozen ? 'by you · read-only (panel closed)' : d && d.id === null ? 'unsaved' : a ? `by you · ${regionLabel(a.body_region)}` : '';
  const spanError = spanErrorFor(state, d);
  const hasConf = values.confidence !== null && values.confidence !== undefined;
  return {
    empty: null,
    title: d ? (d.id === null ? 'New annotation' : `Annotation #${d.id}`) : `Annotation #${a.id}`,
    sub,
    values,
    readonly,
    isNew: Boolean(d && d.id === null),
    spanError,
    hasConf,
    message: spanError || state.error || '',
    saving: state.saving,
  };
}

function emptyMessage(view) {
  switch (view.empty) {
    case 'locked':
      return [
        el('p', { id: 'editor-locked', text: `${view.lockedBy}: its results are frozen, so your annotations on this take are read-only and no new ones can be added.` }),
        el('p', { class: 'muted', text: 'A researcher may open a new panel on this take. Click an annotation on the timeline to see its values.' }),
      ];
    case 'edit':
      return [
        el('p', {}, 'Play the take and press ', el('kbd', { text: '[' }), ' at the start of a movement quality and ', el('kbd', { text: ']' }), ' at its end, or drag across a timeline row.'),
        el('p', { class: 'muted', text: 'Click an annotation on the timeline to edit it.' }),
      ];
    case 'readonly':
      return [el('p', { class: 'muted', text: 'Read-only: annotating needs the Laban expert role. Click an annotation on the timeline to see its values.' })];
    default:
      return [el('p', { class: 'muted', text: 'Loading…' })];
  }
}

function factorRow(f, i, on) {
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
  input.addEventListener('input', () => on.factor(f.key, snapValue(input.value)));
  input.addEventListener('focus', () => on.factorFocus(f.key));
  input.addEventListener('dblclick', () => on.factor(f.key, 0));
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
  return { input, value, row };
}

/**
 * Builds the editor's controls into `root` once. `on` receives the user's edits: factor(key,
 * value), factorFocus(key), region(key), stateDrive(value), confidence(value|null),
 * comment(text), span(startText, endText), save(), remove(), cancel(), playSpan().
 * @returns {object} the controls, for renderEditor and the keyboard (els[factor].input).
 */
export function buildEditor(root, on) {
  const els = {};
  const factorRows = FACTORS.map((f, i) => {
    els[f.key] = factorRow(f, i, on);
    return els[f.key].row;
  });
  const region = el('select', { id: 'ed-region', 'aria-label': 'Body region' }, BODY_REGIONS.map((r) => el('option', { value: r.key, text: r.label })));
  region.addEventListener('change', () => on.region(region.value));
  const sd = el(
    'select',
    { id: 'ed-state-drive', 'aria-label': 'State or drive' },
    el('option', { value: '', text: '— none —' }),
    el('optgroup', { label: 'States (two factors)' }, STATES.map((s) => el('option', { value: s, text: capitalize(s) }))),
    el('optgroup', { label: 'Drives (three factors)' }, DRIVES.map((s) => el('option', { value: s, text: capitalize(s) }))),
  );
  sd.addEventListener('change', () => on.stateDrive(sd.value));
  const confOn = el('input', { type: 'checkbox', id: 'ed-conf-on' });
  const conf = el('input', { type: 'range', min: '0', max: '1', step: '0.05', value: '0.5', id: 'ed-confidence', 'aria-label': 'Confidence' });
  const confValue = el('span', { class: 'effort-value', id: 'ed-conf-value' });
  confOn.addEventListener('change', () => on.confidence(confOn.checked ? Number(conf.value) : null));
  conf.addEventListener('input', () => on.confidence(Math.round(Number(conf.value) * 100) / 100));
  const comment = el('textarea', { id: 'ed-comment', rows: '2', placeholder: 'Comment (Ctrl+Enter saves)', 'aria-label': 'Comment' });
  comment.addEventListener('input', () => on.comment(comment.value));
  const start = el('input', { type: 'number', id: 'ed-start', min: '0', step: '1', 'aria-label': 'Start frame' });
  const end = el('input', { type: 'number', id: 'ed-end', min: '1', step: '1', 'aria-label': 'End frame (exclusive)' });
  const onSpan = () => on.span(start.value, end.value);
  start.addEventListener('change', onSpan);
  end.addEventListener('change', onSpan);
  const saveBtn = el('button', { type: 'button', class: 'btn btn-primary', id: 'ed-save', onclick: () => on.save() }, 'Save ', el('kbd', { text: 'Enter' }));
  const delBtn = el('button', { type: 'button', class: 'btn btn-danger', id: 'ed-delete', onclick: () => on.remove() }, 'Delete');
  const cancelBtn = el('button', { type: 'button', class: 'btn', id: 'ed-cancel', onclick: () => on.cancel() }, 'Cancel ', el('kbd', { text: 'Esc' }));
  const playSpan = el('button', { type: 'button', class: 'btn btn-small', id: 'ed-play-span', title: 'Jump to the span start and play', text: 'Go', onclick: () => on.playSpan() });
  const title = el('h2', { id: 'editor-title', text: 'Annotation' });
  const sub = el('div', { class: 'editor-sub', id: 'editor-sub' });
  const empty = el('div', { class: 'editor-empty', id: 'editor-empty' });
  const error = el('div', { class: 'notice notice-error', id: 'editor-error', role: 'alert', hidden: true });
  const form = el(
    'div',
    { class: 'editor-form', id: 'editor-form' },
    el('div', { class: 'editor-grid' },
      el('div', { class: 'ed-field' }, el('span', { class: 'field-label', text: 'Span (frames)', title: 'Start and end frame; the end is exclusive' }), el('span', { class: 'span-inputs' }, start, '–', end, playSpan)),
      el('label', { class: 'ed-field' }, el('span', { class: 'field-label', text: 'Body region' }), region),
    ),
    el('div', { class: 'effort-rows' }, factorRows),
    el('div', { class: 'editor-grid' },
      el('label', { class: 'ed-field' }, el('span', { class: 'field-label', text: 'State / drive' }), sd),
      el('div', { class: 'ed-field ed-conf' }, el('label', { class: 'toggle conf-toggle' }, confOn, el('span', { class: 'field-label', text: 'Confidence' }), confValue), conf),
    ),
    comment,
    error,
    el('div', { class: 'editor-actions' }, saveBtn, cancelBtn, el('span', { class: 'spacer' }), delBtn),
  );
  root.replaceChildren(el('div', { class: 'panel-head' }, title, el('span', { class: 'spacer' }), sub), empty, form);
  return Object.assign(els, { root, title, sub, empty, form, error, region, sd, confOn, conf, confValue, comment, start, end, saveBtn, delBtn, cancelBtn, playSpan });
}

/** Marks the chosen factor's row (keys 1–4, focus). */
export function renderEditorFocus(els, activeFactor) {
  for (const f of FACTORS) els[f.key].row.classList.toggle('is-active', f.key === activeFactor);
}

/** Fills the controls in from editorView(state). */
export function renderEditor(els, view, { frameCount, activeFactor }) {
  els.empty.hidden = !view.empty;
  els.form.hidden = Boolean(view.empty);
  els.root.classList.toggle('is-readonly', !view.empty && view.readonly);
  if (view.empty) {
    els.title.textContent = 'Annotation';
    els.sub.textContent = '';
    els.empty.replaceChildren(...emptyMessage(view));
    return;
  }
  const { values, spanError, hasConf, readonly } = view;
  els.title.textContent = view.title;
  els.sub.textContent = view.sub;
  if (!spanError) {
    // Keep a refused span as typed, so the annotator sees what to correct.
    els.start.value = String(values.start_frame);
    els.end.value = String(values.end_frame);
  }
  els.start.classList.toggle('is-invalid', Boolean(spanError));
  els.end.classList.toggle('is-invalid', Boolean(spanError));
  els.start.max = String(frameCount - 1);
  els.end.max = String(frameCount);
  els.region.value = values.body_region;
  for (const f of FACTORS) {
    const v = snapValue(values[f.key]);
    const { input, value, row } = els[f.key];
    if (document.activeElement !== input || Number(input.value) !== v) input.value = String(v);
    value.textContent = describeValue(f.key, v);
    value.classList.toggle('is-zero', v === 0);
    const frac = valueToPct(v) / 100;
    row.style.setProperty('--from', String(Math.min(frac, 0.5)));
    row.style.setProperty('--to', String(Math.max(frac, 0.5)));
    row.classList.toggle('is-active', f.key === activeFactor);
  }
  els.sd.value = values.state_drive || '';
  els.confOn.checked = hasConf;
  els.conf.disabled = readonly || !hasConf;
  if (hasConf) els.conf.value = String(values.confidence);
  els.confValue.textContent = hasConf ? Number(values.confidence).toFixed(2) : '—';
  if (document.activeElement !== els.comment) els.comment.value = values.comment || '';
  for (const c of [els.start, els.end, els.region, els.sd, els.confOn, els.comment, ...FACTORS.map((f) => els[f.key].input)]) c.disabled = readonly || view.saving;
  els.saveBtn.hidden = readonly;
  els.cancelBtn.hidden = readonly;
  els.delBtn.hidden = readonly || view.isNew;
  els.saveBtn.disabled = view.saving;
  els.delBtn.disabled = view.saving;
  els.error.hidden = !view.message;
  els.error.textContent = view.message;
}
