import '../styles/surveys.css';
import { createSurvey, getJob, getMe, getSurvey, listSurveys, surveyAnalysisUrl, surveyPlayUrl } from '../api/index.js';
import { el, setChildren } from '../ui/dom.js';
import { describeError, errorMessages } from '../ui/errors.js';
import { FACTORS, capitalize, polesFor } from '../ui/effort.js';
import { progressBar, stateBadge } from '../ui/jobWidgets.js';
import { formatDateTime, formatRelative, jobPageUrl } from '../ui/jobs.js';
import { parseNumbers } from '../ui/params.js';
import { expertRowStatus } from '../ui/survey.js';
import { campaignPayload, errorSummary } from '../ui/surveyForm.js';
import { createTakePicker } from '../ui/takePicker.js';

/**
 * Survey campaigns (/surveys/): the list with state and question counts, links to answer
 * (Laban experts) and to the analysis (researchers), and the create form (researchers):
 * low/high takes, alphas, controls, repetitions, factor + pole, attention checks and an
 * optional segments table. Creating starts a generation job whose progress is shown until
 * the campaign is ready.
 */

const DEFAULT_ALPHAS = '-2, -1.5, -1, -0.5, 0, 0.5, 1, 1.5, 2';
const CONTROLS = [
  { value: 'both', label: 'Both (generated vs. low and vs. high)' },
  { value: 'high', label: 'High take' },
  { value: 'low', label: 'Low take' },
];

const state = { me: null, roles: new Set(), surveys: [], loading: true, error: null, created: null, segments: [] };
const $ = (id) => document.getElementById(id);
const fields = {};
const labels = {};
const fieldOrder = [];


function isExpert() {
  return state.roles.has('laban_expert');
}
function isResearcher() {
  return state.roles.has('researcher') || state.roles.has('admin');
}

function renderList() {
  const body = $('surveys-body');
  if (state.loading) return;
  if (state.error) {
    body.replaceChildren(el('tr', {}, el('td', { colspan: '9', class: 'table-message is-error', text: state.error })));
    return;
  }
  if (state.surveys.length === 0) {
    body.replaceChildren(el('tr', {}, el('td', { colspan: '9', class: 'table-message', text: isResearcher() ? 'No campaigns yet — create one below.' : 'No campaigns yet.' })));
    return;
  }
  body.replaceChildren(
    ...state.surveys.map((s) => {
      const links = [];
      // An expert's own progress (my_progress): how far they are, and an action only while
      // there is something left to answer.
      if (isExpert() && s.my_progress) {
        const status = expertRowStatus(s);
        links.push(el('span', { class: `sv-my-progress${status.finished ? ' is-finished' : ''}`, dataset: { progress: status.finished ? 'finished' : s.state }, text: status.text }));
        if (status.action) links.push(el('a', { class: 'btn btn-small btn-primary', href: surveyPlayUrl(s.id), text: status.action === 'continue' ? 'Continue' : 'Start' }));
      }
      if (isResearcher()) links.push(el('a', { class: 'btn btn-small', href: surveyAnalysisUrl(s.id), text: 'Analysis' }));
      if (isResearcher() && (s.state === 'ready' || s.state === 'closed')) links.push(el('a', { class: 'btn btn-small', href: surveyPlayUrl(s.id, { preview: true }), title: 'Step through the pairs as an expert sees them; nothing is recorded', text: 'Preview' }));
      if (s.state === 'generating' && s.job) links.push(el('a', { class: 'btn btn-small', href: jobPageUrl(s.job), text: `Job #${s.job}` }));
      return el(
        'tr',
        { dataset: { survey: String(s.id), state: s.state } },
        el('td', { class: 'num muted', text: String(s.id) }),
        el('td', {}, el('div', { class: 'sv-name', text: s.name }), s.segment_list?.length ? el('div', { class: 'muted small', text: `${s.segment_list.length} segment${s.segment_list.length === 1 ? '' : 's'}` }) : null),
        el('td', {}, el('span', { class: 'quality', text: `${capitalize(s.factor)} · ${capitalize(s.pole)}` })),
        // Experts are not told the source takes (the API leaves them out for them).
        el('td', {}, s.low_take != null && s.high_take != null ? el('a', { href: `/viewer/?takes=${s.low_take},${s.high_take}`, text: `#${s.low_take} → #${s.high_take}` }) : '—'),
        el('td', { text: s.controls }),
        el('td', { class: 'num', text: String(s.questions ?? '—') }),
        el('td', {}, stateBadge(s.state)),
        el('td', { class: 'muted', title: formatDateTime(s.created_at), text: formatRelative(s.created_at) }),
        el('td', { class: 'row-actions' }, links),
      );
    }),
  );
  $('surveys-info').textContent = `${state.surveys.length} campaign${state.surveys.length === 1 ? '' : 's'}`;
}

async function loadList() {
  try {
    const data = await listSurveys({ page_size: 100 });
    state.surveys = Array.isArray(data) ? data : (data?.results ?? []);
    state.error = null;
  } catch (err) {
    state.error = describeError(err);
  }
  state.loading = false;
  renderList();
}

// ---- create form ------------------------------------------------------------------------

function formField(name, label, control, help = '') {
  const errors = el('ul', { class: 'field-errors', id: `err-${name}` });
  const node = el(
    'div',
    { class: 'form-field', dataset: { field: name } },
    el('label', { class: 'form-label', for: `f-${name}` }, el('span', { class: 'form-label-text', text: label })),
    el('div', { class: 'form-control' }, control),
    help ? el('div', { class: 'form-help', text: help }) : null,
    errors,
  );
  fields[name] = { node, errors };
  labels[name] = label;
  if (!fieldOrder.includes(name)) fieldOrder.push(name);
  return node;
}

function poleOptions(select, factor, keep) {
  const poles = polesFor(factor);
  select.replaceChildren(...poles.map((p) => el('option', { value: p, text: capitalize(p) })));
  select.value = poles.includes(keep) ? keep : poles[1];
}

function renderSegmentsTable() {
  const wrap = $('segments-table');
  if (state.segments.length === 0) {
    wrap.replaceChildren(el('div', { class: 'muted small', text: 'No segments: the whole takes are compared. Add rows to compare phrase components (frame ranges of the low and the high take).' }));
    return;
  }
  const num = (seg, key, i) =>
    el('input', { type: 'number', min: '0', step: '1', class: 'seg-num', value: seg[key] ?? '', 'aria-label': `${key} of segment ${i + 1}`, oninput: (e) => (seg[key] = e.target.value) });
  wrap.replaceChildren(
    el(
      'table',
      { class: 'mini-table seg-table' },
      el('thead', {}, el('tr', {}, el('th', { text: 'Name' }), el('th', { text: 'Low from' }), el('th', { text: 'Low to' }), el('th', { text: 'High from' }), el('th', { text: 'High to' }), el('th', { text: 'Factor' }), el('th', { text: 'Pole' }), el('th', {}))),
      el(
        'tbody',
        {},
        state.segments.map((seg, i) => {
          const factor = el('select', { 'aria-label': `Factor of segment ${i + 1}` }, el('option', { value: '', text: '(campaign)' }), FACTORS.map((f) => el('option', { value: f.key, text: f.label })));
          factor.value = seg.factor || '';
          const pole = el('select', { 'aria-label': `Pole of segment ${i + 1}`, disabled: !seg.factor });
          if (seg.factor) poleOptions(pole, seg.factor, seg.pole);
          else pole.replaceChildren(el('option', { value: '', text: '(campaign)' }));
          factor.addEventListener('change', () => {
            seg.factor = factor.value;
            seg.pole = seg.factor ? polesFor(seg.factor)[1] : '';
            renderSegmentsTable();
          });
          pole.addEventListener('change', () => (seg.pole = pole.value));
          return el(
            'tr',
            {},
            el('td', { class: 'cell-text' }, el('input', { type: 'text', class: 'seg-text', value: seg.name, 'aria-label': `Name of segment ${i + 1}`, oninput: (e) => (seg.name = e.target.value) })),
            el('td', {}, num(seg, 'low_start', i)),
            el('td', {}, num(seg, 'low_end', i)),
            el('td', {}, num(seg, 'high_start', i)),
            el('td', {}, num(seg, 'high_end', i)),
            el('td', {}, factor),
            el('td', {}, pole),
            el('td', {}, el('button', { type: 'button', class: 'btn btn-small btn-danger', 'aria-label': `Remove segment ${i + 1}`, text: '×', onclick: () => { state.segments.splice(i, 1); renderSegmentsTable(); } })),
          );
        }),
      ),
    ),
  );
}

function buildForm() {
  const name = el('input', { type: 'text', id: 'f-name', placeholder: 'e.g. Weight · strong, pilot panel', maxlength: '200' });
  // A campaign interpolates joint rotations: skeleton takes only (the API refuses the rest).
  const needs = { kind: ['skeleton'], requires: [] };
  const low = createTakePicker({ id: 'f-low_take', label: 'Low take', needs });
  const high = createTakePicker({ id: 'f-high_take', label: 'High take', needs });
  const alphas = el('input', { type: 'text', id: 'f-alphas', value: DEFAULT_ALPHAS });
  const alphaPreview = el('span', { class: 'field-preview' });
  const updateAlphas = () => {
    const r = parseNumbers(alphas.value);
    alphaPreview.textContent = r.error ? r.error : `${r.value.length} levels: ${r.value.join(', ')}`;
    alphaPreview.classList.toggle('is-error', Boolean(r.error));
  };
  alphas.addEventListener('input', updateAlphas);
  updateAlphas();
  const controls = el('select', { id: 'f-controls' }, CONTROLS.map((c) => el('option', { value: c.value, text: c.label })));
  const reps = el('input', { type: 'number', id: 'f-questions_per_segment', min: '1', max: '20', step: '1', value: '2', class: 'input-number' });
  const factor = el('select', { id: 'f-factor' }, FACTORS.map((f) => el('option', { value: f.key, text: `${f.label} (${f.negative} – ${f.positive})` })));
  const pole = el('select', { id: 'f-pole' });
  factor.value = 'weight';
  poleOptions(pole, 'weight', 'strong');
  factor.addEventListener('change', () => poleOptions(pole, factor.value, pole.value));
  const checks = el('input', { type: 'checkbox', id: 'f-attention_checks', checked: true });
  const addSeg = el('button', {
    type: 'button',
    class: 'btn btn-small',
    id: 'add-segment',
    text: '+ Add segment',
    onclick: () => {
      state.segments.push({ name: `Segment ${state.segments.length + 1}`, low_start: '', low_end: '', high_start: '', high_end: '', factor: '', pole: '' });
      renderSegmentsTable();
    },
  });
  Object.assign(fields, { inputs: { name, low, high, alphas, controls, reps, factor, pole, checks } });
  $('survey-fields').replaceChildren(
    formField('name', 'Name', name),
    formField('low_take', 'Low take (α = 0)', low.element, 'The take at one end of the interpolation.'),
    formField('high_take', 'High take (α = 1)', high.element, 'The take at the other end.'),
    formField('alphas', 'Alphas', el('div', { class: 'numbers-input' }, alphas, alphaPreview), 'Interpolation factors of the generated motions; values outside 0..1 extrapolate.'),
    formField('controls', 'Controls', controls, 'Which captured take each generated motion is compared with.'),
    formField('questions_per_segment', 'Repetitions', reps, 'Questions per alpha, control and segment.'),
    formField('factor', 'Effort factor', factor),
    formField('pole', 'Pole', pole, 'The quality experts judge: “Which motion is more …?”'),
    formField(
      'attention_checks',
      'Attention checks',
      el('label', { class: 'toggle check-toggle' }, checks, el('span', { text: 'Add attention checks' })),
      'Adds two questions per segment: an identical pair (the same motion twice) and an obvious pair (the most extrapolated motion against the low take). Answers to them show which experts were not paying attention.',
    ),
    formField('segments', 'Segments', el('div', {}, el('div', { id: 'segments-table' }), addSeg), 'Optional: frame ranges [from, to) of each phrase in the low and high takes, with an optional factor/pole override.'),
  );
  renderSegmentsTable();
}

function clearErrors() {
  for (const f of Object.values(fields)) {
    if (!f?.node) continue;
    f.node.classList.remove('has-error');
    f.errors.replaceChildren();
  }
  $('form-error').hidden = true;
  $('form-error').replaceChildren();
  const sum = $('error-summary');
  if (sum) sum.remove();
}

function showErrors(map) {
  let first = null;
  for (const [key, msgs] of Object.entries(map)) {
    const list = errorMessages(msgs);
    const f = fields[key];
    if (f?.node) {
      f.node.classList.add('has-error');
      f.errors.replaceChildren(...list.map((m) => el('li', { text: m })));
      if (!first || fieldOrder.indexOf(key) < fieldOrder.indexOf(first)) first = key;
    }
  }
  // Every error, field or not, is listed at the top of the form (each line jumps to its
  // field) and counted next to the submit button, so none is hidden below the fold.
  const lines = errorSummary(map, labels, fieldOrder);
  if (lines.length) {
    const jump = (key) => (e) => {
      e.preventDefault();
      focusField(key);
    };
    $('form-error').replaceChildren(
      el('div', { class: 'form-error-title', text: lines.length === 1 ? 'The campaign was not created:' : `The campaign was not created (${lines.length} problems):` }),
      el('ul', { class: 'form-error-list' }, lines.map((l) => el('li', {}, fields[l.key]?.node ? el('a', { href: `#f-${l.key}`, onclick: jump(l.key), text: l.text }) : l.text))),
    );
    $('form-error').hidden = false;
    const names = [...new Set(lines.map((l) => l.key))].map((k) => (k === 'non_field_errors' ? null : labels[k] || k)).filter(Boolean);
    const summary = el(
      'span',
      { class: 'error-summary', id: 'error-summary', role: 'alert' },
      names.length ? `Fix ${names.length === 1 ? 'this field' : `these ${names.length} fields`}: ${names.join(', ')}` : lines[0].text,
    );
    $('submit-status').after(summary);
  }
  if (first) focusField(first);
  else $('form-error').scrollIntoView({ behavior: 'smooth', block: 'center' });
}

function focusField(key) {
  const f = fields[key];
  if (!f?.node) return;
  f.node.scrollIntoView({ behavior: 'smooth', block: 'center' });
  const control = f.node.querySelector('input, select, textarea, button');
  if (control) control.focus({ preventScroll: true });
}

function readForm() {
  const i = fields.inputs;
  return {
    name: i.name.value,
    low_take: i.low.getValue()[0] ?? '',
    high_take: i.high.getValue()[0] ?? '',
    alphas: i.alphas.value,
    controls: i.controls.value,
    questions_per_segment: i.reps.value,
    factor: i.factor.value,
    pole: i.pole.value,
    attention_checks: i.checks.checked,
    segments: state.segments,
  };
}

async function submit(e) {
  e.preventDefault();
  clearErrors();
  const { payload, errors } = campaignPayload(readForm());
  if (errors) {
    showErrors(errors);
    return;
  }
  const btn = $('submit-survey');
  btn.disabled = true;
  $('submit-status').textContent = 'Creating…';
  try {
    const created = await createSurvey(payload);
    state.created = created;
    $('submit-status').textContent = `Campaign #${created.id} created; generating its pairs…`;
    loadList();
    followGeneration(created);
  } catch (err) {
    $('submit-status').textContent = '';
    btn.disabled = false;
    if (err?.fields && Object.keys(err.fields).length) showErrors(err.fields);
    else showErrors({ non_field_errors: [describeError(err)] });
  }
}

async function followGeneration(created) {
  const box = $('gen-progress');
  box.hidden = false;
  const done = (s) => {
    box.replaceChildren(
      el('div', { class: 'gen-head' }, stateBadge(s.state), el('strong', { text: ` ${s.name}` }), el('span', { class: 'muted', text: ` · ${s.questions ?? 0} questions` })),
      el(
        'div',
        { class: 'gen-links' },
        el('a', { class: 'btn btn-primary', id: 'open-campaign', href: surveyAnalysisUrl(s.id), text: 'Open the campaign' }),
        isExpert() ? el('a', { class: 'btn', href: surveyPlayUrl(s.id), text: 'Answer it' }) : null,
      ),
    );
    $('submit-survey').disabled = false;
    $('submit-status').textContent = '';
    loadList();
  };
  for (let tries = 0; tries < 900; tries += 1) {
    let job = null;
    try {
      if (created.job) job = await getJob(created.job);
    } catch {
      job = null;
    }
    let s = created;
    try {
      s = await getSurvey(created.id);
    } catch {
      // keep the last known
    }
    if (s.state === 'ready' || s.state === 'failed' || s.state === 'closed' || ['failed', 'cancelled'].includes(job?.state)) {
      done(s);
      return;
    }
    setChildren(
      box,
      el('div', { class: 'gen-head' }, stateBadge(s.state), el('strong', { text: ` ${s.name}` }), job ? el('a', { href: jobPageUrl(job.id), text: ` job #${job.id}` }) : null),
      job ? progressBar(job) : null,
      el('div', { class: 'muted small', text: job?.message || 'Generating the interpolated motions…' }),
    );
    await new Promise((r) => setTimeout(r, 1000));
  }
}

async function main() {
  window.__surveys = state;
  try {
    state.me = await getMe();
    state.roles = new Set(state.me.roles ?? []);
  } catch {
    state.roles = new Set();
  }
  await loadList();
  if (isResearcher()) {
    buildForm();
    // Test hook: pick the low/high takes without driving the search pickers.
    state.setTakes = (lowId, highId) => {
      fields.inputs.low.setValue([String(lowId)]);
      fields.inputs.high.setValue([String(highId)]);
    };
    $('survey-form').addEventListener('submit', submit);
    const toggle = $('toggle-create');
    toggle.hidden = false;
    const form = $('survey-form');
    const open = (on) => {
      form.hidden = !on;
      toggle.textContent = on ? 'Hide form' : 'New campaign…';
    };
    toggle.addEventListener('click', () => {
      open(form.hidden);
      if (!form.hidden) form.scrollIntoView({ behavior: 'smooth', block: 'start' });
    });
    open(new URLSearchParams(window.location.search).has('new') || state.surveys.length === 0);
  }
  state.ready = true;
}

if (typeof document !== 'undefined' && document.getElementById('surveys-body')) {
  main().catch((err) => {
    console.error(err);
    $('surveys-error').textContent = describeError(err);
    $('surveys-error').hidden = false;
  });
}
