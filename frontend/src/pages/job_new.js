import '../styles/job_new.css';
import { createJob, listJobTypes, listModels } from '../api/index.js';
import { el, setChildren } from '../ui/dom.js';
import { describeError } from '../ui/errors.js';
import { humanizeKey, jobPageUrl } from '../ui/jobs.js';
import { apiFieldErrors, collectParams, initialJobType, initialRaw, menuJobTypes, parseField } from '../ui/params.js';
import { canRunJobs, pageRoles } from '../ui/roles.js';
import { createTakePicker } from '../ui/takePicker.js';
import { inputNeeds } from '../ui/eligibility.js';

/**
 * Job launcher: one form per job type from GET /api/job-types/, prefilled from the query
 * string (?type=interpolate&low_take=3&high_take=4), submitted as POST /api/jobs/
 * {type, params}; the API's field errors are shown next to their fields.
 */

const ui = {
  types: [],
  type: null,
  raw: {}, // type -> {field: raw value}, kept when switching types
  errors: {}, // field -> [msg]
  general: [],
  submitting: false,
  models: null, // [{id, name, algorithm}] or null when unavailable
  loadError: null,
};

const $ = (id) => document.getElementById(id);
const search = new URLSearchParams(window.location.search);

function currentType() {
  return ui.types.find((t) => t.type === ui.type) ?? null;
}

function setRaw(name, value) {
  ui.raw[ui.type][name] = value;
  if (ui.errors[name]) {
    delete ui.errors[name];
    const slot = document.querySelector(`[data-field="${CSS.escape(name)}"]`);
    slot?.classList.remove('has-error');
    slot?.querySelector('.field-errors')?.replaceChildren();
  }
}

function fieldInput(field, raw) {
  const id = `f-${field.name}`;
  switch (field.kind) {
    case 'take':
    case 'takes': {
      const picker = createTakePicker({
        id,
        multiple: field.kind === 'takes',
        value: Array.isArray(raw) ? raw : raw === '' || raw === undefined ? [] : [String(raw)],
        onChange: (ids) => setRaw(field.name, field.kind === 'takes' ? ids : ids[0] ?? ''),
        label: humanizeKey(field.name),
        // What this input accepts (GET /api/job-types/ `inputs`): the picker greys the rest.
        needs: inputNeeds(currentType(), field.name),
      });
      return picker.element;
    }
    case 'model':
    case 'models':
      if (ui.models && ui.models.length) {
        const multiple = field.kind === 'models';
        const values = Array.isArray(raw) ? raw.map(String) : [String(raw ?? '')];
        return el(
          'select',
          { id, multiple, size: multiple ? Math.min(6, ui.models.length) : undefined, onchange: (e) => setRaw(field.name, multiple ? [...e.target.selectedOptions].map((o) => o.value) : e.target.value) },
          multiple ? null : el('option', { value: '', text: field.required ? 'Choose a model…' : '(none)' }),
          ui.models.map((m) => el('option', { value: String(m.id), selected: values.includes(String(m.id)), text: `#${m.id} · ${m.name || m.algorithm}${m.name && m.algorithm ? ` (${m.algorithm})` : ''}` })),
        );
      }
      return el('input', { type: 'text', id, value: Array.isArray(raw) ? raw.join(', ') : raw, placeholder: field.kind === 'models' ? 'model ids, e.g. 3, 7' : 'model id', oninput: (e) => setRaw(field.name, e.target.value) });
    case 'number':
      return el('input', { type: 'text', id, inputmode: 'decimal', class: 'input-number', value: raw, oninput: (e) => setRaw(field.name, e.target.value) });
    case 'numbers': {
      const preview = el('span', { class: 'field-preview' });
      const update = (text) => {
        const r = parseField({ ...field, required: false }, text);
        // Once submit has listed this error under the field, the live preview does not repeat it.
        const shown = r.error && (ui.errors[field.name] || []).includes(r.error);
        preview.textContent = r.error ? (shown ? '' : r.error) : r.omit ? '' : `${r.value.length} value${r.value.length === 1 ? '' : 's'}: ${r.value.join(', ')}`;
        preview.classList.toggle('is-error', Boolean(r.error) && !shown);
      };
      update(raw);
      return el(
        'div',
        { class: 'numbers-input' },
        el('input', { type: 'text', id, value: raw, placeholder: 'comma-separated, e.g. -0.5, 0.25, 1.5', oninput: (e) => { setRaw(field.name, e.target.value); update(e.target.value); } }),
        preview,
      );
    }
    case 'strings':
      return el('input', { type: 'text', id, value: Array.isArray(raw) ? raw.join(', ') : raw, placeholder: 'comma-separated names, e.g. RightArm, RightForeArm', oninput: (e) => setRaw(field.name, e.target.value) });
    case 'choice':
      return el(
        'select',
        { id, onchange: (e) => setRaw(field.name, e.target.value) },
        field.required && !raw ? el('option', { value: '', text: 'Choose…' }) : null,
        !field.required ? el('option', { value: '', text: '(default)', selected: raw === '' }) : null,
        (field.choices || []).map((c) => el('option', { value: c, text: c, selected: c === raw })),
      );
    case 'boolean':
      return el('label', { class: 'switch' }, el('input', { type: 'checkbox', id, checked: Boolean(raw), onchange: (e) => setRaw(field.name, e.target.checked) }), el('span', { text: 'enabled' }));
    case 'object':
      return el('textarea', {
        id,
        class: 'json-input',
        rows: Math.min(10, Math.max(3, String(raw).split('\n').length + 1)),
        spellcheck: 'false',
        placeholder: '{ }',
        oninput: (e) => setRaw(field.name, e.target.value),
        onblur: (e) => {
          const r = parseField(field, e.target.value);
          showFieldErrors(field.name, r.error ? [r.error] : []);
        },
      }, raw);
    default:
      return el('input', { type: 'text', id, value: raw, oninput: (e) => setRaw(field.name, e.target.value) });
  }
}

function showFieldErrors(name, messages) {
  const slot = document.querySelector(`[data-field="${CSS.escape(name)}"]`);
  if (!slot) return;
  slot.classList.toggle('has-error', messages.length > 0);
  slot.querySelector('.field-errors').replaceChildren(...messages.map((m) => el('li', { text: m })));
}

const KIND_HINT = { take: 'take', takes: 'takes', model: 'model', models: 'models', number: 'number', numbers: 'numbers', strings: 'names', string: 'text', choice: 'choice', boolean: 'yes / no', object: 'JSON' };

function renderFields() {
  const type = currentType();
  const intro = $('type-intro');
  const box = $('job-fields');
  $('submit-job').disabled = !type || ui.submitting;
  if (!type) {
    intro.replaceChildren(el('p', { class: 'muted', text: ui.loadError ? '' : 'Choose a job type.' }));
    box.replaceChildren();
    return;
  }
  setChildren(intro, el('h2', { class: 'form-title', text: type.title || type.type }), el('code', { class: 'type-code', text: type.type }), type.description ? el('p', { class: 'type-description', text: type.description }) : null);
  const raw = ui.raw[type.type];
  box.replaceChildren(
    ...(type.fields.length ? [] : [el('p', { class: 'muted', text: 'This job type has no parameters.' })]),
    ...type.fields.map((f) => {
      const errs = ui.errors[f.name] || [];
      return el(
        'div',
        { class: `form-field${errs.length ? ' has-error' : ''} kind-${f.kind}`, dataset: { field: f.name, kind: f.kind } },
        el(
          'label',
          { class: 'form-label', for: `f-${f.name}` },
          el('span', { class: 'form-label-text', text: humanizeKey(f.name) }),
          f.required ? el('span', { class: 'required', title: 'required', text: 'required' }) : el('span', { class: 'optional', text: 'optional' }),
          el('code', { class: 'field-code', text: f.name }),
          el('span', { class: 'field-kind', text: KIND_HINT[f.kind] || f.kind }),
        ),
        el('div', { class: 'form-control' }, fieldInput(f, raw[f.name])),
        f.help ? el('div', { class: 'form-help', text: f.help }) : null,
        el('ul', { class: 'field-errors', 'aria-live': 'polite' }, errs.map((m) => el('li', { text: m }))),
      );
    }),
  );
}

function renderTypes() {
  const list = $('type-list');
  if (ui.loadError) {
    list.replaceChildren(el('div', { class: 'notice notice-error', text: `Could not load job types: ${describeError(ui.loadError)}` }));
    return;
  }
  list.replaceChildren(
    ...ui.types.map((t) =>
      el(
        'button',
        {
          type: 'button',
          role: 'radio',
          'aria-checked': String(t.type === ui.type),
          class: `type-option${t.type === ui.type ? ' is-selected' : ''}`,
          dataset: { type: t.type },
          onclick: () => selectType(t.type),
        },
        el('span', { class: 'type-option-title', text: t.title || t.type }),
        el('span', { class: 'type-option-code', text: t.type }),
      ),
    ),
  );
}

function renderGeneral() {
  const box = $('form-error');
  box.hidden = ui.general.length === 0;
  box.replaceChildren(...(ui.general.length > 1 ? [el('ul', {}, ui.general.map((m) => el('li', { text: m })))] : ui.general.map((m) => el('span', { text: m }))));
}

function selectType(type, { push = true } = {}) {
  if (!ui.types.some((t) => t.type === type)) return;
  ui.type = type;
  ui.errors = {};
  ui.general = [];
  if (!ui.raw[type]) ui.raw[type] = initialRaw(currentType().fields, new URLSearchParams());
  if (push) {
    const url = `${window.location.pathname}?type=${encodeURIComponent(type)}`;
    window.history.replaceState(null, '', url);
  }
  renderTypes();
  renderGeneral();
  renderFields();
}

async function submit(e) {
  e.preventDefault();
  const type = currentType();
  if (!type || ui.submitting) return;
  const { params, errors, ok } = collectParams(type.fields, ui.raw[type.type]);
  ui.errors = errors;
  ui.general = ok ? [] : ['Please fix the highlighted fields.'];
  if (!ok) {
    renderGeneral();
    renderFields();
    document.querySelector('.form-field.has-error input, .form-field.has-error textarea, .form-field.has-error select')?.focus();
    return;
  }
  ui.submitting = true;
  $('submit-job').disabled = true;
  $('submit-status').textContent = 'Submitting…';
  try {
    const res = await createJob(type.type, params);
    const id = res?.job ?? res?.id;
    $('submit-status').textContent = `Job #${id} queued, opening…`;
    window.__jobNew.submitted = id;
    window.location.assign(jobPageUrl(id));
    return;
  } catch (err) {
    const { byField, general } = apiFieldErrors(err.fields, type.fields.map((f) => f.name));
    ui.errors = byField;
    ui.general = [err.message, ...general].filter((m, i, a) => m && a.indexOf(m) === i);
    $('submit-status').textContent = '';
  }
  ui.submitting = false;
  renderGeneral();
  renderFields();
}

/** Viewers and experts cannot run jobs: say so up front instead of after a filled-in form. */
function lockForRole() {
  const roles = pageRoles();
  if (roles === null || canRunJobs(roles)) return false;
  ui.locked = true;
  const form = $('job-form');
  form.replaceChildren(
    el(
      'div',
      { class: 'notice notice-info', id: 'role-notice', role: 'status' },
      el('strong', { text: 'Running jobs needs the researcher or admin role. ' }),
      `You are signed in as ${roles.length ? roles.join(', ') : 'a user without a role'}. `,
      el('a', { href: '/jobs/', text: 'Browse the jobs' }),
      ' and their results, or ask an admin for the researcher role.',
    ),
  );
  return true;
}

async function main() {
  window.__jobNew = ui;
  $('job-form').addEventListener('submit', submit);
  if (lockForRole()) {
    $('type-list').replaceChildren(el('div', { class: 'muted', text: 'Job types are listed for researchers and admins.' }));
    ui.ready = true;
    return;
  }
  const [types, models] = await Promise.allSettled([listJobTypes(), listModels({ page_size: 100 })]);
  if (models.status === 'fulfilled') ui.models = Array.isArray(models.value?.results) ? models.value.results : null;
  if (types.status === 'rejected') {
    ui.loadError = types.reason;
    renderTypes();
    renderFields();
    return;
  }
  const wanted = search.get('type');
  ui.types = menuJobTypes(types.value, wanted);
  const first = initialJobType(ui.types, wanted);
  if (first) {
    // Only the type named in the URL is prefilled from the query string.
    ui.raw[first.type] = initialRaw(first.fields, first.type === wanted ? search : new URLSearchParams());
    selectType(first.type, { push: false });
  } else {
    renderTypes();
    renderFields();
  }
  if (wanted && !ui.types.some((t) => t.type === wanted)) {
    ui.general = [`Unknown job type "${wanted}".`];
    renderGeneral();
  }
  ui.ready = true;
}

main();
