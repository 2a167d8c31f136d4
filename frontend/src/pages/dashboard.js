import '../styles/dashboard.css';
import { cancelJob, getDashboard, getMe, retryJob } from '../api/index.js';
import { plotCard } from '../charts/PlotCard.js';
import { agreementExplanation, agreementFigures, agreementLegend } from '../ui/agreement.js';
import { agreementRowStats, headlineMetrics, jobsPerDayPlot, motionTile, roleNotice, storageSummary, surveyCompletion, takesBySourcePlot, workerStatus } from '../ui/dashboard.js';
import { el } from '../ui/dom.js';
import { describeError } from '../ui/errors.js';
import { formatCount } from '../ui/format.js';
import { JOB_STATES, canCancel, canRetry, formatDateTime, formatNumber, formatProgress, formatRelative, humanizeKey, jobDuration, jobPageUrl, splitError, typeTitle, workerText } from '../ui/jobs.js';
import { progressBar, stateBadge } from '../ui/jobWidgets.js';

/**
 * Admin dashboard (/dashboard/, researchers and admins): counts, worker health, live and
 * failed jobs with Cancel / Retry, jobs per day, survey progress, annotator agreement and
 * the model registry, all from GET /api/dashboard/, refreshed every 5 s while visible.
 */

const REFRESH_MS = 5000;

const ui = {
  ready: false,
  data: null,
  refreshes: 0, // successful loads after the first
  loading: false,
  error: null,
  actionError: null,
  actionNote: null,
  busy: new Set(),
  lastLoaded: 0,
};

const $ = (id) => document.getElementById(id);
let serial = 0;
let timer = null;
const charts = { perDay: null, sources: null, perDayKey: '', sourcesKey: '' };

function schedule() {
  clearTimeout(timer);
  if (!document.hidden) timer = setTimeout(() => load(), REFRESH_MS);
}

async function load() {
  const mine = ++serial;
  clearTimeout(timer);
  ui.loading = true;
  try {
    const data = await getDashboard();
    if (mine !== serial) return;
    if (ui.data) ui.refreshes += 1;
    ui.data = data;
    ui.error = null;
    ui.lastLoaded = Date.now();
  } catch (err) {
    if (mine !== serial) return;
    ui.error = err; // keep the last good data on screen
    if (err?.status === 403) {
      ui.loading = false;
      await showForbidden();
      return;
    }
  } finally {
    if (mine === serial && !ui.forbidden) {
      ui.loading = false;
      render();
      if (ui.data) ui.ready = true;
      document.body.dataset.dashboardReady = String(ui.ready);
      schedule();
    }
  }
}

async function act(job, kind) {
  ui.busy.add(job.id);
  ui.actionError = null;
  ui.actionNote = null;
  render();
  try {
    if (kind === 'cancel') {
      await cancelJob(job.id);
      ui.actionNote = `Job #${job.id} cancelled.`;
    } else {
      const res = await retryJob(job.id);
      ui.actionNote = res?.job ? `Job #${job.id} retried as #${res.job}.` : `Job #${job.id} retried.`;
    }
  } catch (err) {
    ui.actionError = `Could not ${kind} job #${job.id}: ${describeError(err)}`;
  } finally {
    ui.busy.delete(job.id);
    await load();
  }
}

function actionButton(job, kind) {
  const cancel = kind === 'cancel';
  return el('button', {
    type: 'button',
    class: `btn btn-small${cancel ? ' btn-danger' : ''}`,
    disabled: ui.busy.has(job.id),
    dataset: { action: kind },
    text: cancel ? 'Cancel' : 'Retry',
    onclick: () => act(job, kind),
  });
}

/** Replace the page with the role notice; polling stops. */
async function showForbidden() {
  ui.forbidden = true;
  clearTimeout(timer);
  let roles = [];
  try {
    roles = (await getMe())?.roles ?? [];
  } catch {
    roles = [];
  }
  const n = roleNotice(roles);
  ui.notice = n;
  const page = document.querySelector('.dashboard-page') ?? document.body;
  page.replaceChildren(
    el('header', { class: 'page-header' }, el('h1', { text: 'Dashboard' })),
    el(
      'section',
      { class: 'panel dash-role-notice', id: 'dash-role-notice', dataset: { kind: n.kind } },
      el('h2', { text: n.title }),
      el('p', { text: n.text }),
      n.links.length ? el('ul', { class: 'dash-role-links' }, n.links.map((l) => el('li', {}, el('a', { class: 'btn', href: l.href, text: l.text })))) : null,
    ),
  );
  document.body.dataset.dashboardReady = 'forbidden';
}

function messageRow(cols, text, cls = '') {
  return el('tr', {}, el('td', { colspan: cols, class: `table-message ${cls}`.trim(), text }));
}

function tile(label, value, sub, extra = null) {
  return el('div', { class: 'tile', dataset: { tile: label } }, el('div', { class: 'tile-label', text: label }), el('div', { class: 'tile-value', text: value }), sub ? el('div', { class: 'tile-sub', text: sub }) : null, extra);
}

function renderTiles(d) {
  const c = d.counts ?? {};
  const st = storageSummary(d.storage);
  const sources = Object.entries(c.takes_by_source ?? {}).sort((a, b) => b[1] - a[1]);
  const meter = st.usedFraction === null
    ? null
    : el('div', { class: `meter${st.usedFraction > 0.9 ? ' is-full' : ''}`, title: `disk ${Math.round(st.usedFraction * 100)} % used of ${st.total}` }, el('div', { class: 'meter-fill', style: `width:${(st.usedFraction * 100).toFixed(1)}%` }));
  $('tiles').replaceChildren(
    tile('Takes', formatCount(c.takes ?? 0), sources.length ? `${formatCount(sources[0][1])} ${sources[0][0]}${sources.length > 1 ? ` · ${formatCount((c.takes ?? 0) - sources[0][1])} other` : ''}` : 'none yet'),
    ((m) => tile(m.label, m.value, m.sub))(motionTile(c)),
    tile('Performers', formatCount(c.performers ?? 0)),
    tile('Annotations', formatCount(c.annotations ?? 0), `${formatCount(c.annotators ?? 0)} annotators`),
    tile('Survey responses', formatCount(c.survey_responses ?? 0), `${(d.surveys ?? []).length} campaigns`),
    tile('Models', formatCount(c.models ?? 0), 'trained'),
    tile('Storage used', st.media, `${st.free} free of ${st.total}`, meter),
  );
  $('tiles').setAttribute('aria-busy', 'false');
}

function renderWorkers(d) {
  const w = workerStatus(d.workers);
  const badge = $('worker-badge');
  badge.className = `worker-badge ${w.ok ? 'is-ok' : 'is-down'}`;
  badge.dataset.ok = String(w.ok);
  badge.title = w.detail;
  badge.replaceChildren(...[el('span', { class: 'worker-dot', 'aria-hidden': 'true' }), el('strong', { text: w.label }), !w.ok && w.detail ? el('span', { class: 'worker-detail', text: w.detail }) : null].filter(Boolean));
}

function renderStateCounts(d) {
  const by = d.jobs?.by_state ?? {};
  const states = [...JOB_STATES, ...Object.keys(by).filter((s) => !JOB_STATES.includes(s))].filter((s) => by[s]);
  $('state-counts').replaceChildren(...states.map((s) => el('span', { class: `state-count state-${s}`, title: `${by[s]} ${s}`, text: `${formatCount(by[s])} ${s}` })));
}

function renderLive(d) {
  const rows = d.jobs?.live ?? [];
  $('live-body').replaceChildren(
    ...(rows.length
      ? rows.map((job) =>
          el(
            'tr',
            { dataset: { job: String(job.id), state: job.state } },
            el('td', { class: 'num' }, el('a', { href: jobPageUrl(job.id), text: `#${job.id}` })),
            el('td', { class: 'col-type' }, el('a', { href: jobPageUrl(job.id), text: typeTitle(job.type) })),
            el('td', {}, stateBadge(job.state)),
            el(
              'td',
              { class: 'col-progress' },
              el('div', { class: 'progress-cell' }, progressBar(job), el('span', { class: 'progress-pct', text: formatProgress(job.progress) })),
              job.message ? el('span', { class: 'job-message', title: job.message, text: job.message }) : null,
            ),
            el('td', { class: 'num' }, jobDuration(job) || '—', workerText(job) ? el('span', { class: 'job-worker', text: workerText(job) }) : null),
            el('td', { class: 'col-actions' }, canCancel(job) ? actionButton(job, 'cancel') : null),
          ),
        )
      : [messageRow(6, 'No queued or running jobs.')]),
  );
}

function renderFailed(d) {
  const rows = d.jobs?.failed ?? [];
  $('failed-body').replaceChildren(
    ...(rows.length
      ? rows.map((job) => {
          const line = splitError(job.error).headline || job.message || 'failed';
          return el(
            'tr',
            { dataset: { job: String(job.id), state: job.state } },
            el('td', { class: 'num' }, el('a', { href: jobPageUrl(job.id), text: `#${job.id}` })),
            el('td', { class: 'col-type' }, el('a', { href: jobPageUrl(job.id), text: typeTitle(job.type) })),
            el('td', { class: 'col-error' }, el('span', { class: 'job-message is-error', title: line, text: line })),
            el('td', { title: formatDateTime(job.finished_at) }, formatRelative(job.finished_at)),
            el('td', { class: 'col-actions' }, canRetry(job) ? actionButton(job, 'retry') : null),
          );
        })
      : [messageRow(5, 'No failed jobs.')]),
  );
}

/** Redraw a chart only when its data changed (the 5 s refresh would otherwise flicker). */
function renderChart(slot, key, raw, height) {
  const text = JSON.stringify(raw);
  if (charts[key] && charts[`${key}Key`] === text) return;
  charts[`${key}Key`] = text;
  const card = plotCard(raw, 0, { height });
  charts[key] = card;
  $(slot).replaceChildren(card.element);
  card.draw();
}

function renderSurveys(d) {
  const list = d.surveys ?? [];
  $('surveys').replaceChildren(
    ...(list.length
      ? list.map((s) => {
          const done = surveyCompletion(s);
          const experts = [...(s.experts ?? [])].sort((a, b) => (b.progress ?? 0) - (a.progress ?? 0));
          return el(
            'article',
            { class: 'survey-block', dataset: { survey: String(s.id) } },
            el(
              'header',
              { class: 'survey-head' },
              el('a', { class: 'survey-name', href: `/surveys/${encodeURIComponent(s.id)}/`, text: s.name || `Campaign ${s.id}` }),
              stateBadge(s.state),
              el('span', { class: 'muted survey-meta', text: `${formatCount(s.questions ?? 0)} questions · ${experts.length} expert${experts.length === 1 ? '' : 's'} · ${Math.round(done * 100)} %` }),
            ),
            experts.length
              ? el(
                  'ul',
                  { class: 'expert-list' },
                  experts.map((e) => {
                    const p = Math.min(Math.max(Number(e.progress) || 0, 0), 1);
                    return el(
                      'li',
                      { class: 'expert-row', dataset: { expert: e.expert } },
                      el('span', { class: 'expert-name', text: e.expert }),
                      el('div', { class: `progress ${p >= 1 ? 'progress-succeeded' : ''}`, role: 'progressbar', 'aria-valuemin': '0', 'aria-valuemax': '100', 'aria-valuenow': String(Math.round(p * 100)), 'aria-label': `${e.expert} ${formatProgress(p)}` }, el('div', { class: 'progress-fill', style: `width:${(p * 100).toFixed(1)}%` })),
                      el('span', { class: 'expert-count', text: `${formatCount(e.answered ?? 0)} / ${formatCount(s.questions ?? 0)}` }),
                      el('span', { class: 'expert-last muted', title: formatDateTime(e.last), text: e.last ? formatRelative(e.last) : '—' }),
                    );
                  }),
                )
              : el('p', { class: 'muted small', text: 'No responses yet.' }),
          );
        })
      : [el('p', { class: 'muted', text: 'No survey campaigns yet.' })]),
  );
}

const FACTORS = ['space', 'weight', 'time', 'flow'];

/** α, AC2 and r_wg of one factor, stacked, each on the one colour scale (ui/agreement.js). */
function agreementCell(row, factor, annotators) {
  const figures = agreementFigures(agreementRowStats(row, factor), annotators);
  return el(
    'td',
    { class: 'num col-agreement', dataset: { factor } },
    el('div', { class: 'ag-stack' }, figures.map((f) => el('span', { class: `alpha alpha-${f.level}`, dataset: { level: f.level, stat: f.key }, title: f.title }, el('span', { class: 'alpha-label', text: f.label }), f.text))),
  );
}

function renderAgreement(d) {
  const rows = d.agreement ?? [];
  $('agreement-body').replaceChildren(
    ...(rows.length
      ? rows.map((r) =>
          el(
            'tr',
            { dataset: { take: String(r.take) } },
            el('td', { class: 'col-take' }, el('a', { href: `/annotate/${encodeURIComponent(r.take)}/`, text: r.name || `Take ${r.take}` }), el('span', { class: 'type-code', text: `#${r.take}` })),
            el('td', { class: 'num', text: formatCount(r.annotators ?? 0) }),
            FACTORS.map((f) => agreementCell(r, f, r.annotators)),
            el('td', { class: 'num', text: formatCount(r.disagreements ?? 0) }),
          ),
        )
      : [messageRow(7, 'No take has annotations from two or more experts yet.')]),
  );
}

function renderModels(d) {
  const rows = d.models ?? [];
  $('models-body').replaceChildren(
    ...(rows.length
      ? rows.map((m) => {
          const url = `/api/models/${encodeURIComponent(m.id)}/`;
          const metrics = headlineMetrics(m.metrics);
          return el(
            'tr',
            { dataset: { model: String(m.id) } },
            el('td', { class: 'num' }, el('a', { href: url, text: `#${m.id}` })),
            el('td', {}, el('code', { class: 'algo', text: m.algorithm || '—' })),
            el('td', { class: 'col-name' }, el('a', { href: url, text: m.name || `Model ${m.id}` })),
            el('td', { title: formatDateTime(m.created_at) }, formatRelative(m.created_at)),
            el('td', { class: 'col-metrics' }, metrics.length ? el('div', { class: 'metrics' }, metrics.map((x) => el('span', { class: 'metric', dataset: { metric: x.key } }, el('span', { class: 'metric-key', text: humanizeKey(x.key) }), el('span', { class: 'metric-value', text: formatNumber(x.value, 3) })))) : el('span', { class: 'muted', text: '—' })),
            el('td', { class: 'col-actions' }, el('a', { class: 'btn btn-small', href: url, text: 'JSON' })),
          );
        })
      : [messageRow(6, 'No trained models yet.')]),
  );
}

function renderStatus() {
  const note = [ui.actionError, ui.error ? (ui.data ? `Refresh failed: ${describeError(ui.error)}` : `Could not load the dashboard: ${describeError(ui.error)}`) : null].filter(Boolean);
  $('dash-error').hidden = note.length === 0;
  $('dash-error').textContent = note.join(' · ');
  const info = $('dash-updated');
  if (!ui.lastLoaded) {
    info.textContent = ui.error ? '' : 'Loading…';
    return;
  }
  const at = ui.data?.generated_at || new Date(ui.lastLoaded).toISOString();
  info.replaceChildren(el('span', { class: 'live-dot', 'aria-hidden': 'true' }), `Updated ${formatDateTime(at).slice(11)} · every ${REFRESH_MS / 1000} s`, ui.actionNote ? ` · ${ui.actionNote}` : '');
}

function render() {
  renderStatus();
  const d = ui.data;
  if (!d) return;
  renderTiles(d);
  renderWorkers(d);
  renderStateCounts(d);
  renderLive(d);
  renderFailed(d);
  const today = String(d.generated_at || new Date().toISOString()).slice(0, 10);
  renderChart('chart-per-day', 'perDay', jobsPerDayPlot(d.jobs?.per_day, { today }), 250);
  renderChart('chart-sources', 'sources', takesBySourcePlot(d.counts?.takes_by_source), 170);
  renderSurveys(d);
  renderAgreement(d);
  renderModels(d);
}

if (typeof document !== 'undefined' && document.getElementById('tiles')) {
  // Hidden tabs stop polling; coming back refreshes at once.
  document.addEventListener('visibilitychange', () => {
    if (document.hidden) clearTimeout(timer);
    else if (!ui.forbidden) load();
  });

  window.__dashboard = ui;
  // The legend states the one agreement scale (src/ui/agreement.js), whatever the template says.
  const legend = document.querySelector('.alpha-legend');
  if (legend) {
    legend.replaceChildren(...agreementLegend({ ascending: true }).map((l) => el('span', { class: `alpha alpha-${l.level}`, title: l.title, text: l.text })));
    legend.title = `One colour scale for α, AC2 and r_wg. ${agreementExplanation()}`;
  }
  // What each statistic means, once, under the agreement table.
  const agreementWrap = $('agreement-table')?.closest('.table-wrap');
  if (agreementWrap && !document.getElementById('agreement-explain')) agreementWrap.after(el('p', { class: 'muted small ag-explain', id: 'agreement-explain', text: agreementExplanation() }));
  render();
  load();
}
