import '../styles/jobs.css';
import { cancelJob, listJobs, listJobTypes, retryJob } from '../api/index.js';
import { el } from '../ui/dom.js';
import { describeError } from '../ui/errors.js';
import { applyPage, mountPager, pageParam, pushQuery, readPage, writePage } from '../ui/pager.js';
import { canCancel, canRetry, formatDateTime, formatProgress, formatRelative, isActive, jobInputs, jobPageUrl, runTimeText, splitError, typeTitle, workerText } from '../ui/jobs.js';
import { progressBar, stateBadge } from '../ui/jobWidgets.js';
import { canRunJobs, pageRoles } from '../ui/roles.js';

/**
 * Job list: GET /api/jobs/ with state/type/ordering filters and paging (all in the URL),
 * refreshed every 2 s while a job on the page is queued or running, with Cancel / Retry.
 * Each row names what the job ran on (its takes by name and its key parameters), the
 * worker that ran it and its run time.
 */

const FILTERS = ['state', 'type', 'ordering'];
const REFRESH_MS = 2000;

const ui = {
  filters: { state: '', type: '', ordering: '' },
  page: 1,
  pageSize: 0,
  count: 0,
  next: null,
  previous: null,
  results: [],
  types: [],
  loading: false,
  error: null,
  actionError: null,
  busy: new Set(), // job ids with a cancel/retry in flight
  live: false,
  lastLoaded: 0,
};

const $ = (id) => document.getElementById(id);
let renderPager = () => {};
let serial = 0;
let timer = null;

function readUrl() {
  const q = new URLSearchParams(window.location.search);
  for (const f of FILTERS) ui.filters[f] = q.get(f) ?? '';
  ui.page = readPage(q);
}

function writeUrl() {
  const q = new URLSearchParams();
  for (const f of FILTERS) if (ui.filters[f]) q.set(f, ui.filters[f]);
  pushQuery(writePage(q, ui.page));
}

function schedule() {
  clearTimeout(timer);
  ui.live = ui.results.some((j) => isActive(j.state));
  if (ui.live && !document.hidden) timer = setTimeout(() => load({ quiet: true }), REFRESH_MS);
}

async function load({ quiet = false } = {}) {
  const mine = ++serial;
  clearTimeout(timer);
  if (!quiet) {
    ui.loading = true;
    render();
  }
  try {
    const data = await listJobs({ page: pageParam(ui.page), ...ui.filters });
    if (mine !== serial) return;
    applyPage(ui, data);
    ui.error = null;
    ui.lastLoaded = Date.now();
  } catch (err) {
    if (mine !== serial) return;
    // A failed background refresh keeps the last good table and says so.
    ui.error = err;
    if (!quiet) ui.results = [];
  } finally {
    if (mine === serial) {
      ui.loading = false;
      render();
      schedule();
    }
  }
}

async function act(job, kind) {
  ui.busy.add(job.id);
  ui.actionError = null;
  render();
  try {
    if (kind === 'cancel') await cancelJob(job.id);
    else {
      const res = await retryJob(job.id);
      ui.actionNote = res?.job ? `Job #${job.id} retried as #${res.job}.` : null;
    }
  } catch (err) {
    ui.actionError = `Could not ${kind} job #${job.id}: ${describeError(err)}`;
  } finally {
    ui.busy.delete(job.id);
    await load({ quiet: true });
  }
}

// Viewers and Laban experts cannot cancel or retry jobs (the API refuses them): no buttons.
const roles = pageRoles();
const mayAct = roles === null || canRunJobs(roles);

function actionButtons(job) {
  const busy = ui.busy.has(job.id);
  return el(
    'div',
    { class: 'row-actions' },
    mayAct && canCancel(job) ? el('button', { type: 'button', class: 'btn btn-small btn-danger', disabled: busy, dataset: { action: 'cancel' }, text: 'Cancel', onclick: () => act(job, 'cancel') }) : null,
    mayAct && canRetry(job) ? el('button', { type: 'button', class: 'btn btn-small', disabled: busy, dataset: { action: 'retry' }, text: 'Retry', onclick: () => act(job, 'retry') }) : null,
  );
}

/** The takes (linked to the viewer) and key parameters a job ran on, under its type. */
function inputsLine(job) {
  const inputs = jobInputs(job, ui.types);
  if (!inputs.text) return null;
  const parts = [];
  for (const g of inputs.takes) {
    const links = g.items.flatMap((t, i) => [i ? ', ' : '', el('a', { class: 'job-input-take', href: `/viewer/?takes=${encodeURIComponent(t.take)}`, title: `take #${t.take}`, text: t.name ?? `deleted take #${t.take}` })]);
    parts.push(el('span', { class: 'job-input', dataset: { param: g.param } }, g.label ? `${g.label}: ` : '', links, g.more ? ` +${g.more} more` : ''));
  }
  for (const p of inputs.params) parts.push(el('span', { class: 'job-input job-param', dataset: { param: p.key } }, `${p.label} `, el('b', { text: p.text })));
  return el('span', { class: 'job-inputs', title: inputs.text }, parts.flatMap((x, i) => (i ? [' · ', x] : [x])));
}

function row(job) {
  const failed = job.state === 'failed';
  const message = failed ? splitError(job.error).headline || job.message : job.message;
  return el(
    'tr',
    { class: isActive(job.state) ? 'is-active' : '', dataset: { job: String(job.id), state: job.state } },
    el('td', { class: 'num col-id' }, el('a', { href: jobPageUrl(job.id), text: `#${job.id}` })),
    el('td', { class: 'col-type' }, el('a', { href: jobPageUrl(job.id), text: typeTitle(job.type, ui.types) }), el('span', { class: 'type-code', text: job.type }), inputsLine(job)),
    el('td', {}, stateBadge(job.state)),
    el(
      'td',
      { class: 'col-progress' },
      el('div', { class: 'progress-cell' }, progressBar(job), el('span', { class: 'progress-pct', text: formatProgress(job.progress) })),
      message ? el('span', { class: `job-message${failed ? ' is-error' : ''}`, title: message, text: message }) : null,
    ),
    el('td', { title: formatDateTime(job.created_at) }, formatRelative(job.created_at), job.created_by ? el('span', { class: 'created-by', text: `by ${job.created_by}` }) : null),
    el('td', { class: 'num col-runtime' }, el('span', { class: 'run-time', text: runTimeText(job) }), workerText(job) ? el('span', { class: 'job-worker', title: 'the Celery worker that ran it', text: workerText(job) }) : null),
    el('td', { class: 'num', text: String(job.attempts ?? 0) }),
    el('td', { class: 'col-actions' }, actionButtons(job)),
  );
}

function render() {
  const body = $('jobs-body');
  const cols = 8;
  if (ui.error && ui.results.length === 0) {
    body.replaceChildren(el('tr', {}, el('td', { colspan: cols, class: 'table-message is-error', text: `Could not load jobs: ${describeError(ui.error)}` })));
  } else if (!ui.loading && ui.results.length === 0) {
    const filtered = ui.filters.state || ui.filters.type;
    body.replaceChildren(
      el('tr', {}, el('td', { colspan: cols, class: 'table-message' }, filtered ? 'No jobs match these filters.' : el('span', {}, 'No jobs yet.', canRunJobs(pageRoles() ?? ['admin']) ? [' ', el('a', { href: '/jobs/new/', text: 'Launch one' }), '.'] : null))),
    );
  } else if (ui.results.length) {
    body.replaceChildren(...ui.results.map(row));
  }
  $('jobs-table').setAttribute('aria-busy', String(ui.loading));

  const note = [ui.actionError, ui.error && ui.results.length ? `Refresh failed: ${describeError(ui.error)}` : null].filter(Boolean);
  $('jobs-error').hidden = note.length === 0;
  $('jobs-error').textContent = note.join(' · ');

  const live = $('jobs-live');
  const active = ui.results.filter((j) => isActive(j.state)).length;
  live.replaceChildren(
    ...(active
      ? [el('span', { class: 'live-dot', 'aria-hidden': 'true' }), `${active} active · refreshing every ${REFRESH_MS / 1000} s`]
      : ui.lastLoaded
        ? [`Updated ${formatDateTime(new Date(ui.lastLoaded).toISOString()).slice(11)}`]
        : []),
    ui.actionNote ? ` · ${ui.actionNote}` : '',
  );

  renderPager();

  const form = $('job-filters');
  for (const f of FILTERS) {
    const input = form.elements.namedItem(f);
    if (input && document.activeElement !== input) input.value = ui.filters[f];
  }
}

function renderTypeOptions() {
  const select = $('job-filters').elements.namedItem('type');
  const known = new Set(ui.types.map((t) => t.type));
  if (ui.filters.type && !known.has(ui.filters.type)) ui.types.push({ type: ui.filters.type, title: ui.filters.type });
  select.replaceChildren(el('option', { value: '', text: 'any' }), ...ui.types.map((t) => el('option', { value: t.type, text: t.title || t.type })));
  select.value = ui.filters.type;
}

function bind() {
  const form = $('job-filters');
  form.addEventListener('change', () => {
    for (const f of FILTERS) ui.filters[f] = form.elements.namedItem(f)?.value ?? '';
    ui.page = 1;
    writeUrl();
    load();
  });
  form.addEventListener('submit', (e) => e.preventDefault());
  $('reset-filters').addEventListener('click', () => {
    for (const f of FILTERS) ui.filters[f] = '';
    ui.page = 1;
    writeUrl();
    load();
  });
  renderPager = mountPager(ui, {
    noun: 'jobs',
    onPage: () => {
      writeUrl();
      load();
    },
  });
  window.addEventListener('popstate', () => {
    readUrl();
    load();
  });
  // Hidden tabs stop polling; coming back refreshes at once.
  document.addEventListener('visibilitychange', () => {
    if (!document.hidden && ui.live) load({ quiet: true });
  });
}

readUrl();
bind();
renderTypeOptions();
listJobTypes()
  .then((types) => {
    ui.types = types;
    renderTypeOptions();
    render();
  })
  .catch(() => {}); // the filter still works with whatever the URL says
load();
window.__jobs = ui;
