import '../styles/work.css';
import { closePanel, createPanel, deletePanel, getMe, listExperts, listPanels, listSurveys, surveyPlayUrl } from '../api/index.js';
import { el } from '../ui/dom.js';
import { FACTORS } from '../ui/effort.js';
import { describeError, errorMessages } from '../ui/errors.js';
import { stateBadge } from '../ui/jobWidgets.js';
import { formatDateTime, formatRelative } from '../ui/jobs.js';
import { createTakePicker } from '../ui/takePicker.js';
import { expertRows, mayManage, ownProgress, panelPayload, panelProgressText, sortSurveys, surveyStatus } from '../ui/work.js';

/**
 * My work (/work/): for a Laban expert, the panels they sit on (each take with a tick once
 * they annotated it, and a link to annotate it) and the surveys with their own progress
 * (finished ones say so and offer nothing to answer); for a researcher, the panels with each
 * expert's progress, a form to make one (takes and experts) and the close and delete actions.
 */

const $ = (id) => document.getElementById(id);
const state = { me: null, roles: new Set(), panels: [], surveys: [], experts: [], picker: null };

const isExpert = () => state.roles.has('laban_expert');
const isResearcher = () => state.roles.has('researcher') || state.roles.has('admin');
const factorLabel = (key) => FACTORS.find((f) => f.key === key)?.label ?? key ?? '';
const cap = (s) => (s ? s[0].toUpperCase() + s.slice(1) : '');

function message(tbody, cols, text) {
  tbody.replaceChildren(el('tr', {}, el('td', { colspan: String(cols), class: 'table-message', text })));
}

function panelState(panel) {
  return panel.is_open ? stateBadge('open') : el('span', { class: 'state state-closed', title: `closed ${formatDateTime(panel.closed_at)}`, text: 'closed' });
}

// ---- expert ---------------------------------------------------------------------------

function renderExpertPanels() {
  const body = $('expert-panels-body');
  const mine = state.panels.filter((p) => (p.experts ?? []).includes(state.me.username));
  if (mine.length === 0) return message(body, 4, 'No panel has seated you yet. A researcher adds you to one.');
  body.replaceChildren(
    ...mine.map((p) => {
      const own = ownProgress(p, state.me.username);
      const takes = el(
        'ul',
        { class: 'take-checklist' },
        own.takes.map((t) =>
          el(
            'li',
            { class: t.done ? 'is-done' : '' },
            el('span', { class: 'tick', 'aria-label': t.done ? 'annotated' : 'not annotated yet', text: t.done ? '✓' : '○' }),
            p.is_open ? el('a', { href: `/annotate/${t.id}/`, text: t.name }) : el('span', { text: t.name }),
          ),
        ),
      );
      return el(
        'tr',
        { dataset: { panel: String(p.id) } },
        el('td', {}, el('div', { class: 'wk-name', text: p.name }), el('div', { class: 'muted small', text: `${p.expert_count} expert${p.expert_count === 1 ? '' : 's'}` })),
        el('td', {}, takes),
        el('td', { class: 'wk-progress', dataset: { annotated: String(own.annotated), total: String(own.total) } }, panelProgressText(own)),
        el('td', {}, panelState(p)),
      );
    }),
  );
}

function renderExpertSurveys() {
  const body = $('expert-surveys-body');
  if (state.surveys.length === 0) return message(body, 4, 'No survey yet.');
  body.replaceChildren(
    ...sortSurveys(state.surveys).map((s) => {
      const st = surveyStatus(s);
      const p = s.my_progress;
      const bar = p && p.total > 0 ? el('progress', { max: String(p.total), value: String(p.answered), 'aria-label': `${p.answered} of ${p.total} answered` }) : null;
      return el(
        'tr',
        { dataset: { survey: String(s.id), status: st.key } },
        el('td', {}, el('div', { class: 'wk-name', text: s.name })),
        el('td', { text: `${factorLabel(s.factor)} · ${cap(s.pole)}` }),
        el('td', { class: 'wk-progress' }, el('span', { class: `survey-status status-${st.key}`, text: st.label }), bar),
        el('td', { class: 'row-actions' }, st.action ? el('a', { class: 'btn btn-small btn-primary', href: surveyPlayUrl(s.id), text: st.action }) : null),
      );
    }),
  );
}

// ---- researcher -----------------------------------------------------------------------

function renderResearcherPanels() {
  const body = $('researcher-panels-body');
  if (state.panels.length === 0) return message(body, 6, 'No panel yet — make one with “New panel…”.');
  body.replaceChildren(
    ...state.panels.map((p) => {
      const rows = expertRows(p);
      const actions = [];
      if (mayManage(p, state.me)) {
        if (p.is_open) actions.push(el('button', { type: 'button', class: 'btn btn-small', dataset: { action: 'close' }, text: 'Close', onclick: () => onClose(p) }));
        if (p.is_open || state.roles.has('admin')) actions.push(el('button', { type: 'button', class: 'btn btn-small btn-danger', dataset: { action: 'delete' }, text: 'Delete', onclick: () => onDelete(p) }));
      }
      return el(
        'tr',
        { dataset: { panel: String(p.id) } },
        el('td', {}, el('div', { class: 'wk-name', text: p.name })),
        el('td', {}, el('ul', { class: 'take-list' }, (p.take_list ?? []).map((t) => el('li', {}, el('a', { href: `/annotate/${t.id}/`, text: t.name }))))),
        el(
          'td',
          {},
          el(
            'ul',
            { class: 'expert-progress' },
            rows.map((r) =>
              el(
                'li',
                { class: r.done ? 'is-done' : '', dataset: { expert: r.expert } },
                el('span', { class: 'wk-expert', text: r.expert }),
                el('progress', { max: String(Math.max(r.total, 1)), value: String(r.annotated), 'aria-label': `${r.expert}: ${r.annotated} of ${r.total} takes` }),
                el('span', { class: 'muted', text: `${r.annotated} / ${r.total} takes · ${r.annotations} annotation${r.annotations === 1 ? '' : 's'}` }),
              ),
            ),
          ),
        ),
        el('td', {}, panelState(p)),
        el('td', { class: 'muted', title: formatDateTime(p.created_at), text: `${formatRelative(p.created_at)}${p.created_by ? ` by ${p.created_by}` : ''}` }),
        el('td', { class: 'row-actions' }, actions),
      );
    }),
  );
}

async function onClose(panel) {
  if (!window.confirm(`Close panel “${panel.name}”? Its experts' annotations on its takes are frozen and agreement can be read.`)) return;
  await act(() => closePanel(panel.id));
}

async function onDelete(panel) {
  if (!window.confirm(`Delete panel “${panel.name}”? The annotations made under it stay, without the panel.`)) return;
  await act(() => deletePanel(panel.id));
}

async function act(fn) {
  showError(null);
  try {
    await fn();
    await load();
  } catch (err) {
    showError(describeError(err));
  }
}

function showForm(show) {
  $('panel-form').hidden = !show;
  $('toggle-panel-form').textContent = show ? 'Cancel' : 'New panel…';
  if (show && !state.picker) {
    state.picker = createTakePicker({ id: 'panel-takes', multiple: true, label: 'Takes of the panel' });
    $('panel-takes-slot').replaceChildren(state.picker.element);
  }
  if (show) $('panel-name').focus();
}

function renderExperts() {
  const box = $('panel-experts');
  if (state.experts.length === 0) {
    box.replaceChildren(el('span', { class: 'muted', text: 'No user holds the Laban expert role yet (an admin grants it).' }));
    return;
  }
  box.replaceChildren(
    ...state.experts.map((e) =>
      el('label', { class: 'check-toggle' }, el('input', { type: 'checkbox', name: 'experts', value: e.username }), el('span', { text: e.name ? `${e.username} (${e.name})` : e.username })),
    ),
  );
}

function fieldErrors(errors = {}) {
  for (const key of ['name', 'takes', 'experts']) {
    const list = $(`err-${key}`);
    const items = errorMessages(errors[key] ?? []);
    list.replaceChildren(...items.map((m) => el('li', { text: m })));
    list.closest('.form-field')?.classList.toggle('has-error', items.length > 0);
  }
}

async function onSubmit(event) {
  event.preventDefault();
  const form = $('panel-form');
  const checked = [...form.querySelectorAll('input[name="experts"]:checked')].map((i) => i.value);
  const { body, errors, ok } = panelPayload({ name: $('panel-name').value, takes: state.picker?.getValue() ?? [], experts: checked });
  fieldErrors(errors);
  $('panel-form-error').hidden = true;
  if (!ok) return;
  const button = $('create-panel');
  button.disabled = true;
  $('panel-form-status').textContent = 'Creating…';
  try {
    const made = await createPanel(body);
    form.reset();
    state.picker.setValue([]);
    showForm(false);
    $('work-info').textContent = `Panel “${made.name}” created`;
    await load();
  } catch (err) {
    fieldErrors(err.fields ?? {});
    $('panel-form-error').textContent = describeError(err);
    $('panel-form-error').hidden = false;
  } finally {
    button.disabled = false;
    $('panel-form-status').textContent = '';
  }
}

// ---- load -----------------------------------------------------------------------------

function showError(text) {
  $('work-error').textContent = text ?? '';
  $('work-error').hidden = !text;
}

async function load() {
  const [panels, surveys] = await Promise.allSettled([listPanels(), isExpert() ? listSurveys({ page_size: 100 }) : Promise.resolve([])]);
  const problems = [];
  if (panels.status === 'fulfilled') state.panels = panels.value;
  else problems.push(`panels: ${describeError(panels.reason)}`);
  if (surveys.status === 'fulfilled') state.surveys = Array.isArray(surveys.value) ? surveys.value : (surveys.value?.results ?? []);
  else problems.push(`surveys: ${describeError(surveys.reason)}`);
  showError(problems.length ? `Could not load ${problems.join('; ')}` : null);
  if (isExpert()) {
    renderExpertPanels();
    renderExpertSurveys();
  }
  if (isResearcher()) renderResearcherPanels();
}

async function main() {
  try {
    state.me = await getMe();
  } catch (err) {
    showError(describeError(err));
    return;
  }
  state.roles = new Set(state.me.roles ?? []);
  $('expert-panels').hidden = !isExpert();
  $('expert-surveys').hidden = !isExpert();
  $('researcher-panels').hidden = !isResearcher();
  $('work-info').textContent = isExpert() ? 'Your panels and surveys' : 'Panels of Laban experts';
  for (const id of ['expert-panels-body', 'expert-surveys-body', 'researcher-panels-body']) message($(id), 6, 'Loading…');
  if (isResearcher()) {
    $('toggle-panel-form').addEventListener('click', () => showForm($('panel-form').hidden));
    $('panel-form').addEventListener('submit', onSubmit);
    listExperts()
      .then((experts) => {
        state.experts = experts;
        renderExperts();
      })
      .catch((err) => {
        $('panel-experts').replaceChildren(el('span', { class: 'is-error', text: `Could not list the experts: ${describeError(err)}` }));
      });
  }
  await load();
}

main();
