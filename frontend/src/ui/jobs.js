/** DOM-free helpers for the job pages: states, times, error text, result shapes, URLs. */

export const JOB_STATES = ['queued', 'running', 'succeeded', 'failed', 'cancelled'];
const ACTIVE = new Set(['queued', 'running']);

export function isActive(state) {
  return ACTIVE.has(String(state));
}

export function isFinished(state) {
  return JOB_STATES.includes(String(state)) && !isActive(state);
}

export function canCancel(job) {
  return isActive(job?.state);
}

export function canRetry(job) {
  return job?.state === 'failed' || job?.state === 'cancelled';
}

/** 0..1 (clamped, NaN -> 0) to "42%"; one decimal below 10% so slow starts still move. */
export function formatProgress(p) {
  const v = Math.min(Math.max(Number(p) || 0, 0), 1) * 100;
  if (v > 0 && v < 10) return `${v.toFixed(1)}%`;
  return `${Math.floor(v)}%`;
}

/**
 * A job's error text: the first non-empty line is the user-facing message, the rest (a
 * traceback, usually) is detail for a collapsed block.
 */
export function splitError(text) {
  const lines = String(text ?? '').replace(/\r\n?/g, '\n').split('\n');
  const first = lines.findIndex((l) => l.trim() !== '');
  if (first < 0) return { headline: '', detail: '' };
  const detail = lines.slice(first + 1).join('\n').replace(/^\n+|\s+$/g, '');
  return { headline: lines[first].trim(), detail };
}

/** 75 -> "1m 15s"; 3725 -> "1h 2m"; under a minute with one decimal below 10 s. */
export function formatSeconds(seconds) {
  const s = Number(seconds);
  if (!Number.isFinite(s) || s < 0) return '—';
  if (s < 10) return `${s.toFixed(1)}s`;
  if (s < 60) return `${Math.round(s)}s`;
  const m = Math.floor(s / 60);
  if (m < 60) return `${m}m ${Math.round(s - m * 60)}s`;
  const h = Math.floor(m / 60);
  return `${h}h ${m - h * 60}m`;
}

function toMs(iso) {
  if (!iso) return NaN;
  const t = Date.parse(iso);
  return Number.isFinite(t) ? t : NaN;
}

/** Run time: started -> finished, or started -> now while running; '' before it starts. */
export function jobDuration(job, now = Date.now()) {
  const start = toMs(job?.started_at);
  if (!Number.isFinite(start)) return '';
  const end = Number.isFinite(toMs(job?.finished_at)) ? toMs(job.finished_at) : now;
  return formatSeconds(Math.max(0, (end - start) / 1000));
}

/** "just now", "5 min ago", "3 h ago", else a short date. */
export function formatRelative(iso, now = Date.now()) {
  const t = toMs(iso);
  if (!Number.isFinite(t)) return '—';
  const s = (now - t) / 1000;
  if (s < 45) return 'just now';
  if (s < 3600) return `${Math.round(s / 60)} min ago`;
  if (s < 86400) return `${Math.round(s / 3600)} h ago`;
  return formatDateTime(iso);
}

/** "2024-05-03 14:07:09" in local time (sortable, unambiguous). */
export function formatDateTime(iso) {
  const t = toMs(iso);
  if (!Number.isFinite(t)) return '—';
  const d = new Date(t);
  const p = (n) => String(n).padStart(2, '0');
  return `${d.getFullYear()}-${p(d.getMonth() + 1)}-${p(d.getDate())} ${p(d.getHours())}:${p(d.getMinutes())}:${p(d.getSeconds())}`;
}

/** Shortest faithful text for a number: 0.30000000000000004 -> "0.3", 1234567 -> "1,234,567". */
export function formatNumber(n, digits = 4) {
  const v = Number(n);
  if (!Number.isFinite(v)) return String(n);
  if (Number.isInteger(v)) return Math.abs(v) >= 1e15 ? v.toExponential(3) : v.toLocaleString('en-US');
  const a = Math.abs(v);
  if (a !== 0 && (a < 1e-4 || a >= 1e9)) return v.toExponential(3);
  return String(Number(v.toPrecision(digits)));
}

/** -1.5 -> "-1.5", 0.25 -> "0.25": alphas as typed, without float noise. */
export function formatAlpha(a) {
  return String(Number(Number(a).toPrecision(6)));
}

export function alphaLabel(a) {
  return `α = ${formatAlpha(a)}`;
}

/** Job type "lle_embedding" -> "Lle embedding" when the catalogue has no title for it. */
export function typeTitle(type, types = []) {
  const known = types.find((t) => t.type === type);
  if (known?.title) return known.title;
  const s = String(type || 'job').replace(/[_-]+/g, ' ');
  return s.charAt(0).toUpperCase() + s.slice(1);
}

export const jobPageUrl = (id) => `/jobs/${encodeURIComponent(id)}/`;
export const familyUrl = (jobId) => `/viewer/?family=${encodeURIComponent(jobId)}`;
export const takeExportUrl = (id, format = 'bvh') => `/api/takes/${encodeURIComponent(id)}/export/?format=${encodeURIComponent(format)}`;

const isNum = (v) => typeof v === 'number' && Number.isFinite(v);
const isPlain = (v) => v !== null && typeof v === 'object' && !Array.isArray(v);

/**
 * What shape a result value has, to pick a renderer:
 * 'empty' | 'scalar' | 'vector' (numbers) | 'matrix' (rectangular numbers) |
 * 'records' (list of flat objects) | 'list' (anything else in a list) | 'object'.
 */
export function classifyValue(v) {
  if (v === null || v === undefined || v === '') return 'empty';
  if (Array.isArray(v)) {
    if (v.length === 0) return 'empty';
    if (v.every(isNum)) return 'vector';
    if (v.every((row) => Array.isArray(row) && row.length === v[0].length && row.length > 0 && row.every((x) => isNum(x) || x === null))) {
      return 'matrix';
    }
    if (v.every((r) => isPlain(r) && Object.values(r).every((x) => !isPlain(x) && !Array.isArray(x)))) return 'records';
    return 'list';
  }
  if (isPlain(v)) return Object.keys(v).length ? 'object' : 'empty';
  return 'scalar';
}

/**
 * Class labels for a matrix's rows/columns: `classes` when its length matches, else indices.
 * @returns {{rows: string[], cols: string[]}}
 */
export function matrixLabels(matrix, classes, { key = '', siblings = null } = {}) {
  const n = matrix.length;
  const m = matrix[0]?.length ?? 0;
  const names = Array.isArray(classes) ? classes.map(String) : [];
  const index = (k) => Array.from({ length: k }, (_, i) => String(i));
  const pairCols = PAIR_COLUMNS[key];
  return {
    // A pair matrix's rows are pairs, whatever list beside it happens to share their count.
    rows: names.length === n ? names : (pairCols ? null : siblingLabels(siblings, ROW_LABEL_KEYS, n, key)) ?? index(n),
    cols: names.length === m ? names : pairCols?.length === m ? pairCols : siblingLabels(siblings, COL_LABEL_KEYS, m, key) ?? index(m),
  };
}

/**
 * Where a result matrix finds the names of its rows and columns when they are not classes:
 * the lists beside it in the same object (timenorm's band_regression holds `coefficients`
 * next to `joints`, its rows, and `bands`, its columns).
 */
export const ROW_LABEL_KEYS = ['joints', 'takes', 'features', 'groups'];
export const COL_LABEL_KEYS = ['bands', 'features', 'groups'];
/** Matrices whose columns are fixed roles: timenorm's `pairs` are [high take, low take]. */
export const PAIR_COLUMNS = { pairs: ['high take', 'low take'] };

/** Names for a per-joint vector (timenorm's residual_rms beside its joints), or null. */
export function vectorLabels(values, key, siblings) {
  return Array.isArray(values) && values.every((v) => typeof v === 'number') ? siblingLabels(siblings, ['joints'], values.length, key) : null;
}

function siblingLabels(siblings, keys, length, own) {
  if (!siblings || typeof siblings !== 'object') return null;
  for (const k of keys) {
    const v = siblings[k];
    if (k !== own && Array.isArray(v) && v.length === length && length > 0 && v.every((x) => typeof x === 'string' || typeof x === 'number')) return v.map(String);
  }
  return null;
}

/**
 * Words of result keys that are abbreviations or units, in their written form. Matched
 * whole and case-insensitively, so "mse_train_cm2" reads "MSE train cm²" and "cv" "CV".
 */
export const KEY_WORDS = {
  mse: 'MSE', rmse: 'RMSE', mae: 'MAE', sd: 'SD', std: 'SD', ci: 'CI', r2: 'R²', auc: 'AUC',
  cv: 'CV', ukf: 'UKF', ekf: 'EKF', rts: 'RTS', pca: 'PCA', lda: 'LDA', dtw: 'DTW', lle: 'LLE',
  nn: 'NN', knn: 'k-NN', mlp: 'MLP', gmm: 'GMM', gplvm: 'GPLVM', svm: 'SVM', lma: 'LMA',
  id: 'ID', ids: 'IDs', bvh: 'BVH', c3d: 'C3D', csv: 'CSV', json: 'JSON', fps: 'fps',
  '2d': '2D', '3d': '3D', cm: 'cm', mm: 'mm', cm2: 'cm²', mm2: 'mm²', m2: 'm²', cm3: 'cm³',
  rad: 'rad', hz: 'Hz', ms: 'ms', kb: 'kB', mb: 'MB', gb: 'GB',
};

/** "mean_abs_error" -> "Mean abs error", "mse_train_cm2" -> "MSE train cm²" for result keys. */
export function humanizeKey(key) {
  const words = String(key).replace(/[_-]+/g, ' ').trim().split(/\s+/).filter(Boolean);
  if (words.length === 0) return '';
  let mappedFirst = false;
  const out = words.map((w, i) => {
    // Keep punctuation around a word ("(final)", "ukf,") and map what is inside.
    const m = /^([^A-Za-z0-9]*)([A-Za-z0-9]+)([^A-Za-z0-9]*)$/.exec(w);
    const known = m ? KEY_WORDS[m[2].toLowerCase()] : undefined;
    if (known === undefined) return w;
    if (i === 0) mappedFirst = true;
    return `${m[1]}${known}${m[3]}`;
  });
  const s = out.join(' ');
  return mappedFirst ? s : s.charAt(0).toUpperCase() + s.slice(1);
}

const ID_RE = /^[A-Za-z0-9_-]+$/;

/** Take id of one `result.takes` entry: an id itself, or a per-take record's `take`. */
export function takeIdOf(entry) {
  const v = entry !== null && typeof entry === 'object' && !Array.isArray(entry) ? (entry.take ?? entry.take_id) : entry;
  if (typeof v === 'number' && Number.isFinite(v)) return String(v);
  if (typeof v === 'string' && ID_RE.test(v)) return v;
  return null;
}

/** Ids of `result.takes`, whether a list of ids or of records with `take`; unique, in order. */
export function resultTakeIds(result) {
  const list = Array.isArray(result?.takes) ? result.takes : [];
  return [...new Set(list.map(takeIdOf).filter((id) => id !== null))];
}

/** True when `result.takes` is a list of take ids (the takes a job generated). */
export function hasGeneratedTakes(result) {
  const list = result?.takes;
  return Array.isArray(list) && list.length > 0 && list.every((t) => typeof t === 'number' || typeof t === 'string');
}

const MOVING_KEYS = ['moving_frames', 'n_moving', 'n_moving_frames'];

/**
 * intensity_classify's per-take verdicts (`result.takes` = [{take, label, high_fraction,
 * n_moving?}]) as table rows; [] when `result.takes` is not such a list. `extra` holds any
 * other scalar fields, so a richer result still shows.
 * @returns {{take: string, label: string|null, highFraction: number|null, moving: number|null, extra: object}[]}
 */
export function classificationRows(result) {
  const list = Array.isArray(result?.takes) ? result.takes : [];
  if (list.length === 0 || !list.every((t) => t !== null && typeof t === 'object' && !Array.isArray(t) && takeIdOf(t) !== null)) return [];
  return list.map((t) => {
    const num = (v) => (typeof v === 'number' && Number.isFinite(v) ? v : null);
    const movingKey = MOVING_KEYS.find((k) => k in t);
    const extra = {};
    for (const [k, v] of Object.entries(t)) {
      if (['take', 'take_id', 'label', 'high_fraction', ...MOVING_KEYS].includes(k)) continue;
      if (v === null || typeof v !== 'object') extra[k] = v;
    }
    return {
      take: takeIdOf(t),
      label: t.label === undefined || t.label === null ? null : String(t.label),
      highFraction: num(t.high_fraction),
      moving: movingKey ? num(t[movingKey]) : null,
      extra,
    };
  });
}

/**
 * The take a job made, whether its result names one (`take`: spine_reconstruct,
 * spine_exaggerate) or a list (`takes`: import, interpolate — the first); null when none.
 */
export function jobResultTake(result) {
  const one = takeIdOf(result?.take ?? null);
  if (one !== null) return one;
  return resultTakeIds(result)[0] ?? null;
}

/**
 * Polls getJob(id) until the job leaves queued/running, calling onUpdate with each answer;
 * resolves the last job. A failed request is retried on the next tick; `signal` stops it.
 */
export async function waitForJob(id, { getJob, onUpdate = () => {}, intervalMs = 1000, maxIntervalMs = 10000, signal, sleep = (ms) => new Promise((r) => setTimeout(r, ms)) } = {}) {
  let last = null;
  for (let polls = 0; ; polls += 1) {
    if (signal?.aborted) return last;
    try {
      last = await getJob(id, { signal });
      onUpdate(last);
      if (!isActive(last?.state)) return last;
    } catch (err) {
      if (err?.name === 'AbortError') return last;
      // A client error other than a timeout or a rate limit will not go away by asking
      // again (the job was deleted, the session expired): stop, and let the caller say so.
      const status = Number(err?.status);
      if (status >= 400 && status < 500 && status !== 408 && status !== 429) throw err;
    }
    // Every second at first; a long job (a large import) is asked less and less often.
    await sleep(Math.min(maxIntervalMs, intervalMs * 1.25 ** Math.max(0, polls - 10)));
  }
}

// ------------------------------------------------------------------ the jobs list's rows

const TAKE_KINDS = new Set(['take', 'takes']);

function sameValue(a, b) {
  return JSON.stringify(a) === JSON.stringify(b);
}

function shortText(s, max = 24) {
  const t = String(s);
  return t.length > max ? `${t.slice(0, max - 1)}…` : t;
}

/** A parameter value in a few characters: numbers without float noise, lists cut at 4. */
export function formatParamValue(v) {
  if (typeof v === 'boolean') return v ? 'yes' : 'no';
  if (typeof v === 'number') return formatNumber(v);
  if (Array.isArray(v)) {
    const head = v.slice(0, 4).map((x) => (typeof x === 'number' ? formatNumber(x) : shortText(typeof x === 'object' && x !== null ? '{…}' : x, 12)));
    return `${head.join(', ')}${v.length > 4 ? ` … (${v.length})` : ''}`;
  }
  if (v !== null && typeof v === 'object') return '{…}';
  return shortText(v);
}

/** "low_take" -> "low take", "take" -> "" (a job's one take needs no label). */
function paramLabel(name) {
  return name === 'take' ? '' : String(name).replace(/_/g, ' ');
}

/**
 * What a job ran on, for its row: the takes it names by name (`job.inputs` from the API:
 * [{param, take, name}], grouped per parameter, at most `maxTakes` names each) and its key
 * parameters: those its type lists (GET /api/job-types/) that name no take and differ from
 * the type's default, at most `maxParams`. Without the type catalogue every non-take
 * parameter counts. Returns {takes: [{param, label, items: [{take, name}], more}],
 * params: [{key, label, text}], text} with `text` the whole summary on one line.
 */
export function jobInputs(job, types = [], { maxTakes = 3, maxParams = 4 } = {}) {
  const inputs = Array.isArray(job?.inputs) ? job.inputs : [];
  const groups = new Map();
  for (const i of inputs) {
    if (!i || i.take === undefined || i.take === null) continue;
    if (!groups.has(i.param)) groups.set(i.param, []);
    groups.get(i.param).push({ take: String(i.take), name: i.name ? String(i.name) : null });
  }
  const takes = [...groups.entries()].map(([param, items]) => ({ param, label: paramLabel(param), items: items.slice(0, maxTakes), more: Math.max(0, items.length - maxTakes) }));
  const fields = types.find((t) => t.type === job?.type)?.fields ?? null;
  const params = job?.params && typeof job.params === 'object' && !Array.isArray(job.params) ? job.params : {};
  const out = [];
  for (const [key, value] of Object.entries(params)) {
    if (groups.has(key) || value === null || value === undefined || value === '') continue;
    const field = fields?.find((f) => f.name === key);
    if (field && (TAKE_KINDS.has(field.kind) || ('default' in field && sameValue(field.default, value)))) continue;
    if (!field && fields) continue; // not a parameter its type lists (internal, e.g. an upload)
    out.push({ key, label: paramLabel(key) || key, text: formatParamValue(value) });
  }
  const shown = out.slice(0, maxParams);
  const takeText = takes.map((g) => {
    const names = g.items.map((t) => `${t.name ?? 'deleted take'} #${t.take}`).join(', ') + (g.more ? ` +${g.more} more` : '');
    return g.label ? `${g.label}: ${names}` : names;
  });
  const paramText = shown.map((p) => `${p.label} ${p.text}`);
  if (out.length > shown.length) paramText.push(`+${out.length - shown.length} more`);
  return { takes, params: shown, text: [...takeText, ...paramText].join(' · ') };
}

/**
 * A row's run time: started -> finished ("1m 15s"), "running for 12s" while it runs (from
 * `started_at` to `now`, so the page's refresh moves it; the API's `duration_s` where the
 * times are missing), "queued" before a worker starts it, '—' if it never ran.
 */
export function runTimeText(job, now = Date.now()) {
  const started = toMs(job?.started_at);
  if (job?.state === 'running') {
    if (Number.isFinite(started)) return `running for ${formatSeconds(Math.max(0, (now - started) / 1000))}`;
    return Number.isFinite(Number(job?.duration_s)) && job.duration_s !== null ? `running for ${formatSeconds(job.duration_s)}` : 'running';
  }
  if (job?.state === 'queued') return 'queued';
  const d = jobDuration(job, now);
  if (d && Number.isFinite(toMs(job?.finished_at))) return d;
  if (job?.duration_s !== null && job?.duration_s !== undefined && Number.isFinite(Number(job.duration_s))) return formatSeconds(job.duration_s);
  return '—';
}

/** "celery@lab-2" -> "on celery@lab-2"; '' when no worker has started the job. */
export function workerText(job) {
  const w = typeof job?.worker === 'string' ? job.worker.trim() : '';
  return w ? `on ${w}` : '';
}
