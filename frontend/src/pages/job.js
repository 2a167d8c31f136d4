import '../styles/job.css';
import { cancelJob, getJob, getJobPlots, getTake, listJobTypes, listModels, retryJob } from '../api/index.js';
import { plotCard } from '../charts/PlotCard.js';
import { badge, el } from '../ui/dom.js';
import { describeError } from '../ui/errors.js';
import { columnFormat, formatClock, formatCount, formatFixed, formatFps, formatRange, repeatedParamKeys, sourceBadge, viewerUrl } from '../ui/format.js';
import {
  canCancel,
  canRetry,
  classificationRows,
  classifyValue,
  familyUrl,
  formatAlpha,
  formatDateTime,
  formatNumber,
  formatProgress,
  hasGeneratedTakes,
  humanizeKey,
  isActive,
  isFinished,
  jobDuration,
  jobPageUrl,
  matrixLabels,
  PAIR_COLUMNS,
  resultTakeIds,
  splitError,
  takeExportUrl,
  typeTitle,
  vectorLabels,
} from '../ui/jobs.js';
import { adaptJobPlots } from '../ui/jobPlots.js';
import { progressBar, stateBadge } from '../ui/jobWidgets.js';
import { paramsToQuery } from '../ui/params.js';
import { canRunJobs, pageRoles } from '../ui/roles.js';
import { bestOf, jitterColumns, learnerRows, metricTables, otherMetrics, RANGE_RESOLUTION, rangeRows, spineResultTake, spineViewUrl } from '../ui/spineJobs.js';

/**
 * One job: header (type, state, progress; polled every second until it finishes), params,
 * the error (headline + collapsed traceback), a generic rendering of the result, the takes
 * it generated and its plots. window.__jobPage reports when everything is drawn.
 */

const POLL_MS = 1000;

const ui = {
  id: null,
  job: null,
  types: [],
  takes: new Map(), // id -> take | {error}
  models: new Map(), // id -> trained model (name, algorithm)
  plots: [],
  cards: [],
  plotsRendered: 0,
  plotsError: null,
  loadError: null,
  pollError: null,
  actionError: null,
  busy: false,
  ready: false,
  finishedLoaded: false,
};

const $ = (id) => document.getElementById(id);
let pollTimer = null;

// ---- value rendering ------------------------------------------------------------------

// take, low_take, source_take, and band_mix's take_a / take_b.
const isTakeKey = (key) => /(^|_)take(_[a-z])?$/.test(key);
const isTakesKey = (key) => /(^|_)takes$/.test(key);
const isModelKey = (key) => key === 'model' || fieldKind(key) === 'model';

/** "#1 spine (final)" for a trained model id, or "#1" until the registry has answered. */
function modelRef(id) {
  const m = ui.models.get(Number(id));
  const label = m ? `${m.name || m.algorithm}${m.name && m.algorithm && !m.name.includes(m.algorithm) ? ` (${m.algorithm})` : ''}` : '';
  return el('span', { class: 'take-ref', title: 'trained model (see the dashboard\'s model registry)' }, el('span', { class: 'take-ref-id', text: `#${id}` }), label ? ` ${label}` : '');
}

function fieldKind(name) {
  const type = ui.types.find((t) => t.type === ui.job?.type);
  return type?.fields?.find((f) => f.name === name)?.kind ?? null;
}

function takeLink(id) {
  const t = ui.takes.get(String(id));
  const name = t && !t.error ? t.name : null;
  return el('a', { class: 'take-ref', href: viewerUrl([String(id)]), title: name ? `${name} — open in viewer` : 'Open in viewer' }, el('span', { class: 'take-ref-id', text: `#${id}` }), name ? ` ${name}` : '');
}

function numberCell(v, format = formatNumber) {
  return el('td', { class: 'num', text: v === null || v === undefined ? '—' : format(v) });
}

function matrixTable(matrix, key, classes, siblings) {
  const { rows, cols } = matrixLabels(matrix, classes, { key, siblings });
  // Take ids (timenorm's high/low pairs) link to their takes instead of being shaded as values.
  const takeIds = key in PAIR_COLUMNS;
  const flat = matrix.flat().filter((v) => Number.isFinite(v));
  const max = flat.length ? Math.max(...flat.map(Math.abs)) : 1;
  const confusion = /confusion/i.test(key);
  const format = columnFormat(flat); // one precision for the whole matrix
  return el(
    'div',
    { class: 'matrix' },
    el(
      'table',
      { class: 'mini-table matrix-table' },
      el('thead', {}, el('tr', {}, el('th', { class: 'corner', text: confusion ? 'true \\ pred' : '' }), cols.map((c) => el('th', { text: c })))),
      el(
        'tbody',
        {},
        matrix.map((r, i) =>
          el(
            'tr',
            {},
            el('th', { text: rows[i] }),
            r.map((v, j) => {
              const shade = Number.isFinite(v) && max > 0 ? Math.abs(v) / max : 0;
              const diag = confusion && i === j;
              if (takeIds && Number.isFinite(v)) return el('td', { class: 'cell-take' }, takeLink(v));
              return el('td', { class: diag ? 'is-diag' : '', style: `--shade:${shade.toFixed(3)}`, text: v === null ? '—' : format(v) });
            }),
          ),
        ),
      ),
    ),
    confusion ? el('div', { class: 'table-caption', text: 'Rows: true class · columns: predicted class' }) : null,
  );
}

function recordsTable(records) {
  const keys = [...new Set(records.flatMap((r) => Object.keys(r)))];
  const shown = records.slice(0, 50);
  // Each column at one precision (its largest value's), so 1e-15 beside 0.5 reads 0.
  const formats = Object.fromEntries(keys.map((k) => [k, columnFormat(shown.map((r) => r[k]).filter((v) => typeof v === 'number'))]));
  return el(
    'div',
    { class: 'table-scroll' },
    el(
      'table',
      { class: 'mini-table records-table' },
      el('thead', {}, el('tr', {}, keys.map((k) => el('th', { scope: 'col', text: humanizeKey(k) })))),
      el('tbody', {}, shown.map((r) => el('tr', {}, keys.map((k) => (typeof r[k] === 'number' ? numberCell(r[k], formats[k]) : el('td', { class: 'cell-text', text: r[k] === undefined || r[k] === null ? '—' : String(r[k]) })))))),
    ),
    records.length > shown.length ? el('div', { class: 'table-caption', text: `First ${shown.length} of ${formatCount(records.length)} rows` }) : null,
  );
}

function vectorView(v) {
  if (v.length <= 16) return el('span', { class: 'value-list', text: `[${v.map((x) => formatNumber(x)).join(', ')}]` });
  const min = Math.min(...v);
  const max = Math.max(...v);
  const mean = v.reduce((a, b) => a + b, 0) / v.length;
  return el(
    'details',
    { class: 'value-details' },
    el('summary', {}, `${formatCount(v.length)} values · min ${formatNumber(min)} · mean ${formatNumber(mean)} · max ${formatNumber(max)}`),
    el('div', { class: 'value-list', text: v.map((x) => formatNumber(x)).join(', ') }),
  );
}

/** Any JSON value as DOM, picking a table for matrices and records. */
function valueView(value, key = '', { classes, depth = 0, siblings = null } = {}) {
  const kind = classifyValue(value);
  if (kind === 'empty') return el('span', { class: 'muted', text: Array.isArray(value) ? '[ ]' : '—' });
  if (kind === 'scalar') {
    if (typeof value === 'number' && (isTakeKey(key) || fieldKind(key) === 'take')) return takeLink(value);
    if (typeof value === 'number' && isModelKey(key)) return modelRef(value);
    if (typeof value === 'number') return el('span', { class: 'num-value', text: formatNumber(value) });
    if (typeof value === 'boolean') return el('span', { class: `bool bool-${value}`, text: value ? 'yes' : 'no' });
    return el('span', { text: String(value) });
  }
  if (kind === 'vector') {
    if (isTakesKey(key) || fieldKind(key) === 'takes') return el('span', { class: 'take-refs' }, value.map((id) => takeLink(id)));
    const names = vectorLabels(value, key, siblings);
    if (names) return el('span', { class: 'value-list' }, names.map((n, i) => `${n} ${formatNumber(value[i])}`).join(' · '));
    return vectorView(value);
  }
  if (kind === 'matrix') return matrixTable(value, key, classes, siblings);
  if (kind === 'records') return recordsTable(value);
  if (kind === 'object' && depth < 2) return kvTable(value, { classes, depth: depth + 1 });
  if (kind === 'list' && value.every((v) => typeof v === 'string')) return el('span', { class: 'chips' }, value.map((s) => el('span', { class: 'chip chip-static' }, el('span', { class: 'chip-text', text: s }))));
  return el('pre', { class: 'value-json', text: JSON.stringify(value, null, 2) });
}

function kvTable(obj, { classes, depth = 0, skip = [] } = {}) {
  const entries = Object.entries(obj).filter(([k]) => !skip.includes(k));
  // Scalars first (the headline numbers), then structures.
  entries.sort(([, a], [, b]) => Number(classifyValue(a) !== 'scalar') - Number(classifyValue(b) !== 'scalar'));
  return el(
    'table',
    { class: 'kv', dataset: { depth: String(depth) } },
    el(
      'tbody',
      {},
      entries.map(([k, v]) => {
        const wide = ['matrix', 'records'].includes(classifyValue(v));
        return el('tr', { class: wide ? 'is-wide' : '', dataset: { key: k } }, el('th', { title: k }, humanizeKey(k)), el('td', { class: typeof v === 'number' ? 'num' : '' }, valueView(v, k, { classes, depth, siblings: obj })));
      }),
    ),
  );
}

// ---- sections -------------------------------------------------------------------------

function renderHeader() {
  const job = ui.job;
  const title = typeTitle(job.type, ui.types);
  document.title = `Job #${job.id} · ${title} · Expressive Motion Studio`;
  $('crumb-job').textContent = `#${job.id}`;
  $('job-title').replaceChildren(el('span', { class: 'job-id', text: `#${job.id}` }), ' ', title);
  $('job-state').replaceChildren(stateBadge(job.state));

  const actions = [];
  const mayAct = canRunJobs(pageRoles() ?? ['admin']); // viewers and experts cannot cancel or retry
  if (mayAct && canCancel(job)) actions.push(el('button', { type: 'button', class: 'btn btn-danger', id: 'btn-cancel', disabled: ui.busy, text: 'Cancel job', onclick: () => act('cancel') }));
  if (mayAct && canRetry(job)) actions.push(el('button', { type: 'button', class: 'btn btn-primary', id: 'btn-retry', disabled: ui.busy, text: 'Retry', onclick: () => act('retry') }));
  if (canRunJobs(pageRoles() ?? ['admin'])) actions.push(el('a', { class: 'btn', href: `/jobs/new/${paramsToQuery(job.type, job.params)}`, title: 'Open the launcher with these parameters', text: 'Run again…' }));
  $('job-actions').replaceChildren(...actions);

  const prog = $('job-progress');
  prog.hidden = false;
  prog.replaceChildren(
    el('div', { class: 'job-progress-row' }, progressBar(job), el('span', { class: 'job-progress-pct', text: formatProgress(job.state === 'succeeded' ? 1 : job.progress) })),
    el('div', { class: 'job-message', text: job.message || (isActive(job.state) ? 'Waiting for progress…' : '') }),
    ...[ui.pollError && `Connection problem, retrying: ${ui.pollError}`, ui.actionError].filter(Boolean).map((text) => el('div', { class: 'job-poll-error', text })),
  );

  const facts = [
    ['Type', el('code', { text: job.type })],
    ['Created', `${formatDateTime(job.created_at)}${job.created_by ? ` by ${job.created_by}` : ''}`],
    ['Started', job.started_at ? formatDateTime(job.started_at) : '—'],
    ['Finished', job.finished_at ? formatDateTime(job.finished_at) : '—'],
    ['Run time', jobDuration(job) || '—'],
    ['Attempts', String(job.attempts ?? 0)],
    ['Worker', job.worker || '—'],
  ];
  $('job-facts').replaceChildren(...facts.flatMap(([k, v]) => [el('div', { class: 'fact' }, el('dt', { text: k }), el('dd', {}, v))]));
}

function renderError() {
  const box = $('job-error');
  const { headline, detail } = splitError(ui.job.error);
  if (!headline) {
    box.hidden = true;
    return;
  }
  const lines = detail ? detail.split('\n').length : 0;
  box.replaceChildren(
    el('div', { class: 'error-title', text: ui.job.state === 'failed' ? 'This job failed' : 'Error' }),
    el('p', { class: 'error-headline', id: 'error-headline', text: headline }),
    ...(detail ? [el('details', { class: 'error-detail' }, el('summary', { text: `Technical details (${lines} line${lines === 1 ? '' : 's'})` }), el('pre', { id: 'error-traceback', text: detail }))] : []),
  );
  box.hidden = false;
}

function renderParams() {
  const params = ui.job.params || {};
  $('params-panel').hidden = false;
  $('job-params').replaceChildren(Object.keys(params).length ? kvTable(params, { depth: 1 }) : el('p', { class: 'muted', text: 'No parameters.' }));
}

/** Ids of the takes the job generated (result.takes as a list of ids). */
function generatedTakeIds() {
  return hasGeneratedTakes(ui.job?.result) ? resultTakeIds(ui.job.result) : [];
}

function renderResult() {
  const result = ui.job.result;
  const panel = $('result-panel');
  if (!result || typeof result !== 'object' || Object.keys(result).length === 0) {
    const active = isActive(ui.job.state);
    panel.hidden = !active && ui.job.state !== 'succeeded';
    $('job-result').replaceChildren(el('p', { class: 'muted', text: active ? 'The result, generated takes and plots appear here when the job finishes.' : 'This job returned no result data.' }));
    return;
  }
  panel.hidden = false;
  // result.takes is shown on its own: generated takes below, per-take verdicts as a table.
  const verdicts = classificationRows(result);
  const skip = generatedTakeIds().length || verdicts.length ? ['takes'] : [];
  // The params have their own block: a result key that only echoes one is left out.
  skip.push(...repeatedParamKeys(result, ui.job.params));
  const spineTrain = ui.job.type === 'spine_train' && result.metrics && typeof result.metrics === 'object';
  if (spineTrain) skip.push('metrics');
  const spineTake = ui.job.state === 'succeeded' ? spineResultTake(ui.job) : null;
  const ranges = ui.job.type === 'spine_exaggerate' ? rangeRows(result) : [];
  if (ranges.length) skip.push('ranges', 'segments');
  $('job-result').replaceChildren(
    ...[
      spineTake ? spineLinkBox(spineTake) : null,
      kvTable(result, { classes: result.classes, skip }),
      ...(verdicts.length ? classificationView(verdicts) : []),
      ...(ranges.length ? spineRangesView(ranges) : []),
      ...(spineTrain ? spineMetricsView(result.metrics) : []),
    ].filter(Boolean),
  );
}

/** intensity_classify: one row per take with its label, high fraction and moving frames. */
function classificationView(rows) {
  const showMoving = rows.some((r) => r.moving !== null);
  const extraKeys = [...new Set(rows.flatMap((r) => Object.keys(r.extra)))];
  const ids = [...new Set(rows.map((r) => r.take))];
  const percent = (f) => `${formatNumber(f * 100, 3)} %`;
  return [
    el(
      'div',
      { class: 'result-subhead-row' },
      el('h3', { class: 'result-subhead', text: rows.some((r) => r.label !== null) ? 'Classification per take' : 'Per take' }),
      el('a', { class: 'btn btn-small', id: 'open-classified', href: viewerUrl(ids), text: ids.length === 1 ? 'Open in viewer' : `Open all ${ids.length} in viewer` }),
    ),
    flatTable(
      { class: 'mini-table classify-table', id: 'classify-table' },
      [
        el('th', { text: 'Take' }),
        el('th', { text: 'Label' }),
        el('th', { class: 'num', text: 'High fraction' }),
        showMoving ? el('th', { class: 'num', text: 'Moving frames' }) : null,
        extraKeys.map((k) => el('th', { title: k, text: humanizeKey(k) })),
      ],
      rows.map((r) =>
        el(
          'tr',
          { dataset: { take: r.take, label: r.label ?? '' } },
          el('td', { class: 'cell-take' }, takeLink(r.take)),
          el('td', {}, r.label ? el('span', { class: `class-label class-${r.label.replace(/[^A-Za-z0-9_-]/g, '_')}`, text: r.label }) : el('span', { class: 'muted', text: '—' })),
          r.highFraction === null
            ? el('td', { class: 'num muted', text: '—' })
            : el('td', { class: 'num', title: String(r.highFraction) }, el('span', { class: 'fraction-bar', style: `--f:${Math.min(Math.max(r.highFraction, 0), 1).toFixed(3)}` }), percent(r.highFraction)),
          showMoving ? el('td', { class: 'num', text: r.moving === null ? '—' : formatCount(r.moving) }) : null,
          extraKeys.map((k) => (typeof r.extra[k] === 'number' ? numberCell(r.extra[k]) : el('td', { class: 'cell-text', text: r.extra[k] === undefined || r.extra[k] === null ? '—' : String(r.extra[k]) }))),
        ),
      ),
    ),
    el('div', { class: 'table-caption', text: 'High fraction: the share of the take\'s moving frames (enough arm motion) that the model classifies as high intensity.' }),
  ];
}

/** spine_exaggerate: input and output range of every segment's length ratio and angle. */
function spineRangesView(rows) {
  // Ratios to 0.001, angles to 0.1°: below that a value is 0 and a range has no width
  // (rangeRows then gives no gain: '—'), so no 6.4e-15 or 2.76× of rounding noise.
  const ratio = (p) => (p ? formatRange(p, RANGE_RESOLUTION.ratio) : '—');
  const angle = (p) => (p ? formatRange(p, RANGE_RESOLUTION.degrees, '°') : '—');
  const times = (g) => (g === null ? '—' : `${formatFixed(g, 0.01)}×`);
  const timesRange = (p) => (p === null ? '—' : p[1] - p[0] < 5e-3 ? times(p[0]) : `${formatFixed(p[0], 0.01)}–${formatFixed(p[1], 0.01)}×`);
  const showAxes = rows.some((r) => r.axesGain !== null);
  return [
    el('h3', { class: 'result-subhead', text: 'Ranges per segment' }),
    flatTable(
      { class: 'mini-table ranges-table', id: 'ranges-table' },
      ['Segment', 'Length ratio, input', 'Length ratio, result', 'Length ratio, wider', 'Angle, input', 'Angle, result', 'Angle, wider', ...(showAxes ? ['Bend per axis, wider'] : [])].map((text, i) => el('th', { class: i ? 'num' : '', scope: 'col', text })),
      rows.map((r) =>
        el(
          'tr',
          { dataset: { segment: r.segment } },
          el('th', { class: 'segment-name' }, el('code', { text: r.segment })),
          [ratio(r.ratioIn), ratio(r.ratioOut), times(r.ratioGain), angle(r.angleIn), angle(r.angleOut), times(r.angleGain), ...(showAxes ? [timesRange(r.axesGain)] : [])].map((text) => el('td', { class: 'num', text })),
        ),
      ),
    ),
    el('div', { class: 'table-caption', text: 'Minimum – maximum over the take; "wider" is the result\'s range over the input\'s (1× = unchanged; a rigid segment has no range to widen). The angle is the segment\'s bend from its rest direction; "per bend axis" gives the least and most widening of the bend about each axis of the segment: the knob scales those, while the bend angle, their combined size, can narrow on a short take when a segment swings through its rest direction.' }),
  ];
}

// ---- spine jobs -----------------------------------------------------------------------

function spineLinkBox(take) {
  const t = ui.takes.get(take);
  const name = t && !t.error ? t.name : '';
  return el(
    'div',
    { class: 'spine-link-box' },
    el('a', { class: 'btn btn-primary', id: 'open-spine', href: spineViewUrl(take), text: 'Open spine view' }),
    // rig: "source" exists for export to an animation package: offer it where the take appears.
    t && !t.error && t.kind === 'markers' ? null : el('a', { class: 'btn', id: 'spine-export-bvh', href: takeExportUrl(take, 'bvh'), download: '', text: 'Export BVH' }),
    t && !t.error && t.kind === 'markers' ? null : el('a', { class: 'btn', id: 'spine-export-glb', href: takeExportUrl(take, 'glb'), download: '', text: 'Download glTF' }),
    el('a', { class: 'btn', id: 'spine-export-csv', href: takeExportUrl(take, 'csv'), download: '', text: 'Export CSV' }),
    el('span', { class: 'muted' }, ` rigid vs deformable, spine curve, length ratios and the exaggeration knob for take #${take}${name ? ` ${name}` : ''}`),
  );
}

/** A compact table in the page's flat wrapper: `head` header cells, `body` rows. */
function flatTable(attrs, head, body) {
  return el('div', { class: 'table-wrap table-flat' }, el('table', attrs, el('thead', {}, el('tr', {}, ...head)), el('tbody', {}, body)));
}

function errorCell(v, best) {
  const isBest = v !== null && v === best;
  return el('td', { class: `num${isBest ? ' is-best' : ''}`, title: isBest ? 'lowest' : undefined, text: v === null ? '—' : formatNumber(v) });
}

function spineMetricsView(metrics) {
  const rows = learnerRows(metrics);
  const best = { train: bestOf(rows, 'train'), test: bestOf(rows, 'test') };
  const jcols = jitterColumns(rows);
  const out = [];
  out.push(el('h3', { class: 'result-subhead', text: 'Spine error per learner' }));
  // error_units says which case of the general units note applies to these takes.
  const unit = typeof metrics.error_units === 'string' && metrics.error_units ? metrics.error_units : null;
  if (unit) out.push(el('p', { class: 'spine-units', id: 'spine-error-units' }, el('span', { class: 'muted', text: 'Train and test error in: ' }), el('strong', { text: unit })));
  if (metrics.units) out.push(el('p', { class: 'spine-units', id: 'spine-units' }, el('span', { class: 'muted', text: 'Units: ' }), String(metrics.units)));
  if (rows.length) {
    out.push(
      flatTable(
        { class: 'mini-table learner-table', id: 'learner-table' },
        [el('th', { text: 'Learner' }), el('th', { class: 'num', text: unit ? `Train error (${unit})` : 'Train error' }), el('th', { class: 'num', text: unit ? `Test error (${unit})` : 'Test error' }), el('th', { class: 'num', text: 'Test ÷ global PCA' }), jcols.map((k) => el('th', { class: 'num', text: k ? `Jitter (${k})` : 'Jitter' }))],
        rows.map((r) =>
          el(
            'tr',
            { class: r.selected ? 'is-selected' : '', dataset: { learner: r.name } },
            el('th', { class: 'learner-name' }, el('code', { text: r.name }), r.selected ? el('span', { class: 'badge badge-selected', text: 'selected' }) : null),
            errorCell(r.train, best.train),
            errorCell(r.test, best.test),
            el('td', { class: 'num', text: r.vsPca === null ? '—' : `${formatNumber(r.vsPca, 3)}×` }),
            jcols.map((k) => el('td', { class: 'num', text: Number.isFinite(r.jitter[k]) ? formatNumber(r.jitter[k]) : '—' })),
          ),
        ),
      ),
      el('div', { class: 'table-caption', text: `Sorted by test error; bold = lowest error in its column.${metrics.selected ? ` The model uses ${metrics.selected}.` : ''}` }),
    );
  }
  const rest = otherMetrics(metrics);
  // Everything else the job reported (filter effect, cross-validation grids...), collapsed.
  if (Object.keys(rest).length) {
    out.push(el('details', { class: 'more-metrics' }, el('summary', { class: 'result-subhead', text: `More metrics: ${Object.keys(rest).map(humanizeKey).join(', ')}` }), kvTable(rest, { depth: 1 })));
  }
  const tables = metricTables(metrics);
  if (tables.length) {
    out.push(
      el('p', { class: 'muted tables-note', id: 'tables-note', text: "Tables in the manner of the dissertation's 8.1-8.4: each algorithm over its parameter (the final method with its d = 9 least-squares read-out), run twice: on 8.1.2's whole input, pose and dynamics unscaled, as the dissertation stacks it (its rows stay near the mean predictor's error: the dynamics columns swamp the spine in the joint components), and on the pose input the learners use. The learner table above uses the settings cross-validation chose on the training subjects." }),
    );
  }
  for (const t of tables) {
    out.push(el('h3', { class: 'result-subhead', text: t.name }));
    out.push(
      flatTable(
        { class: 'mini-table metric-table', dataset: { table: t.name } },
        t.columns.map((k) => el('th', { class: t.rows.some((r) => typeof r[k] === 'number') ? 'num' : '', text: humanizeKey(k) })),
        t.rows.map((r) => el('tr', {}, t.columns.map((k) => (typeof r[k] === 'number' ? numberCell(r[k]) : el('td', { class: 'cell-text', text: r[k] === undefined || r[k] === null ? '—' : typeof r[k] === 'object' ? JSON.stringify(r[k]) : String(r[k]) }))))),
      ),
    );
  }
  return out;
}

function alphaOf(take, index) {
  const a = take?.provenance?.alpha;
  if (Number.isFinite(a)) return a;
  const alphas = ui.job.result?.alphas;
  return Array.isArray(alphas) && Number.isFinite(alphas[index]) ? alphas[index] : null;
}

function provenanceView(p) {
  if (!p || typeof p !== 'object') return el('span', { class: 'muted', text: '—' });
  return el(
    'span',
    { class: 'prov' },
    Object.entries(p)
      .filter(([, v]) => v !== null && typeof v !== 'object')
      .map(([k, v]) => el('span', { class: 'prov-item' }, el('span', { class: 'prov-key', text: k }), ' ', isTakeKey(k) && Number.isFinite(v) ? el('a', { href: viewerUrl([String(v)]), text: `#${v}` }) : k === 'job' && Number.isFinite(v) ? el('a', { href: jobPageUrl(v), text: `#${v}` }) : String(v))),
  );
}

function renderTakes() {
  const ids = generatedTakeIds();
  const panel = $('takes-panel');
  if (ids.length === 0) {
    panel.hidden = true;
    return;
  }
  panel.hidden = false;
  const interp = ui.job.type === 'interpolate' && ui.job.state === 'succeeded';
  $('takes-actions').replaceChildren(
    ...(interp ? [el('a', { class: 'btn btn-primary', id: 'open-family', href: familyUrl(ui.job.id), text: 'Open family in viewer' })] : []),
    el('a', { class: 'btn', id: 'open-all', href: viewerUrl(ids), text: `Open all ${ids.length} in viewer` }),
  );
  const showAlpha = ids.some((id, i) => alphaOf(ui.takes.get(id), i) !== null);
  $('job-takes').replaceChildren(
    el(
      'div',
      { class: 'table-wrap table-flat' },
      el(
        'table',
        { class: 'data-table takes-out' },
        el('thead', {}, el('tr', {}, el('th', { class: 'num', text: 'ID' }), el('th', { text: 'Name' }), showAlpha ? el('th', { class: 'num col-alpha', text: 'α' }) : null, el('th', { text: 'Source' }), el('th', { text: 'Provenance' }), el('th', { class: 'num', text: 'Length' }), el('th', {}))),
        el(
          'tbody',
          {},
          ids.map((id, i) => {
            const t = ui.takes.get(id);
            if (!t) return el('tr', { dataset: { take: id } }, el('td', { class: 'num', text: `#${id}` }), el('td', { colspan: showAlpha ? 6 : 5, class: 'muted', text: 'Loading…' }));
            if (t.error) return el('tr', { dataset: { take: id } }, el('td', { class: 'num', text: `#${id}` }), el('td', { colspan: showAlpha ? 6 : 5, class: 'is-error', text: `Could not load take: ${t.error}` }));
            const a = alphaOf(t, i);
            const len = t.fps > 0 && Number.isFinite(t.frame_count) ? `${formatCount(t.frame_count)} fr · ${formatClock(t.frame_count / t.fps)} @ ${formatFps(t.fps)}` : '—';
            return el(
              'tr',
              { dataset: { take: id } },
              el('td', { class: 'num', text: `#${id}` }),
              el('td', { class: 'col-name' }, el('a', { href: viewerUrl([id]), text: t.name || `Take ${id}` })),
              showAlpha ? el('td', { class: 'num', text: a === null ? '—' : formatAlpha(a) }) : null,
              el('td', {}, badge(sourceBadge(t.source)) ?? el('span', { class: 'muted', text: t.source || 'captured' })),
              el('td', {}, provenanceView(t.provenance)),
              el('td', { class: 'num', text: len }),
              el('td', { class: 'col-actions' }, el('div', { class: 'row-actions' }, el('a', { class: 'btn btn-small', href: viewerUrl([id]), text: 'Open in viewer' }), el('a', { class: 'btn btn-small', href: takeExportUrl(id, 'bvh'), download: '', text: 'Export BVH' }), el('a', { class: 'btn btn-small', href: takeExportUrl(id, 'glb'), download: '', text: 'Download glTF' }))),
            );
          }),
        ),
      ),
    ),
  );
}

function renderPlots() {
  const panel = $('plots-panel');
  const grid = $('job-plots');
  if (ui.plotsError) {
    panel.hidden = false;
    grid.replaceChildren(el('div', { class: 'notice notice-error', text: `Could not load plots: ${ui.plotsError}` }));
    return;
  }
  if (ui.plots.length === 0) {
    panel.hidden = true;
    return;
  }
  panel.hidden = false;
  ui.cards = ui.plots.map((p, i) => plotCard(p, i));
  grid.replaceChildren(...ui.cards.map((c) => c.element));
  // Laid out now, so each card can draw at its width at once (ResizeObserver redraws later).
  ui.plotsRendered = ui.cards.filter((c) => c.draw()).length;
}

function renderAll() {
  renderHeader();
  renderError();
  renderParams();
  renderResult();
  renderTakes();
}

// ---- loading --------------------------------------------------------------------------

async function loadTakes() {
  const r = ui.job.result || {};
  const ids = new Set(resultTakeIds(r));
  for (const k of Object.keys(r)) if (isTakeKey(k) && Number.isFinite(r[k])) ids.add(String(r[k]));
  for (const [k, v] of Object.entries(ui.job.params || {})) {
    if (isTakeKey(k) && (typeof v === 'number' || typeof v === 'string')) ids.add(String(v));
    if (isTakesKey(k) && Array.isArray(v)) v.slice(0, 20).forEach((id) => ids.add(String(id)));
  }
  const todo = [...ids].filter((id) => !ui.takes.has(id) && /^[A-Za-z0-9_-]+$/.test(id));
  await Promise.allSettled(
    todo.map((id) =>
      getTake(id).then(
        (t) => ui.takes.set(id, t),
        (err) => ui.takes.set(id, { error: describeError(err) }),
      ),
    ),
  );
}

async function onFinished() {
  if (ui.finishedLoaded) return;
  ui.finishedLoaded = true;
  const [plots] = await Promise.allSettled([getJobPlots(ui.id), loadTakes()]);
  if (plots.status === 'fulfilled') ui.plots = adaptJobPlots(ui.job, plots.value);
  else ui.plotsError = plots.reason?.message || String(plots.reason);
  renderAll();
  renderPlots();
  ui.ready = true;
  document.body.dataset.jobReady = 'true';
}

async function poll() {
  clearTimeout(pollTimer);
  try {
    ui.job = await getJob(ui.id);
    ui.pollError = null;
    ui.loadError = null;
  } catch (err) {
    if (!ui.job || err.status === 404) {
      ui.loadError = err;
      showLoadError(err);
      if (err.status === 404) return; // no such job: stop
    } else {
      ui.pollError = describeError(err);
    }
  }
  if (ui.job) {
    renderAll();
    if (isFinished(ui.job.state)) {
      await onFinished();
      return;
    }
  }
  pollTimer = setTimeout(poll, POLL_MS);
}

function showLoadError(err) {
  const box = $('job-load-error');
  box.textContent = err.status === 404 ? `Job #${ui.id} does not exist.` : `Could not load job #${ui.id}: ${describeError(err)}`;
  box.hidden = false;
  if (!ui.job) $('job-title').textContent = err.status === 404 ? 'Job not found' : 'Job unavailable';
}

async function act(kind) {
  ui.busy = true;
  ui.actionError = null;
  renderHeader();
  try {
    if (kind === 'cancel') {
      ui.job = await cancelJob(ui.id);
      renderAll();
      if (isFinished(ui.job.state)) await onFinished();
    } else {
      const res = await retryJob(ui.id);
      if (res?.job) {
        window.location.assign(jobPageUrl(res.job));
        return;
      }
    }
  } catch (err) {
    ui.actionError = `Could not ${kind}: ${describeError(err)}`;
  }
  ui.busy = false;
  renderHeader();
}

function exposeHooks() {
  window.__jobPage = {
    get ready() {
      return ui.ready;
    },
    get plotsRendered() {
      return ui.plotsRendered;
    },
    get job() {
      return ui.job;
    },
    get plots() {
      return ui.cards.map((c) => ({ id: c.plot.id, kind: c.plot.kind, series: c.plot.series.length, warnings: c.plot.warnings }));
    },
    get error() {
      return ui.loadError?.message ?? ui.plotsError ?? null;
    },
  };
}

function main() {
  exposeHooks();
  const m = window.location.pathname.match(/\/jobs\/(\d+)\/?$/);
  if (!m) {
    showLoadError({ message: `no job id in ${window.location.pathname}` });
    return;
  }
  ui.id = m[1];
  listJobTypes()
    .then((types) => {
      ui.types = types;
      if (ui.job) renderAll();
    })
    .catch(() => {});
  listModels({ page_size: 500 })
    .then((page) => {
      for (const m of page?.results ?? []) ui.models.set(Number(m.id), m);
      if (ui.job) renderAll();
    })
    .catch(() => {}); // the ids still show
  poll();
}

main();
