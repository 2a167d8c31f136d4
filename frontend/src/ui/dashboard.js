/** DOM-free helpers for the admin dashboard: bytes, agreement levels, chart data, metrics. */

import { JOB_STATES } from './jobs.js';

/** 1536 -> "1.5 KB"; binary units (what `du` and the disk tools show). */
export function formatBytes(n) {
  const v = Number(n);
  if (!Number.isFinite(v) || v < 0) return '—';
  const units = ['B', 'KB', 'MB', 'GB', 'TB', 'PB'];
  let x = v;
  let u = 0;
  while (x >= 1024 && u < units.length - 1) {
    x /= 1024;
    u += 1;
  }
  if (u === 0) return `${Math.round(x)} B`;
  return `${x >= 100 ? Math.round(x) : x.toFixed(1)} ${units[u]}`;
}

/** 2.345 -> "2.3 h"; under an hour in minutes, under a minute in seconds. */
export function formatHours(h) {
  const v = Number(h);
  if (!Number.isFinite(v) || v < 0) return '—';
  if (v * 60 < 1) return `${Math.round(v * 3600)} s`;
  if (v < 1) return `${Math.round(v * 60)} min`;
  return `${v >= 100 ? Math.round(v).toLocaleString('en-US') : v.toFixed(1)} h`;
}

/**
 * The "Motion captured" tile: captured takes only (synthetic and generated motion is not
 * captured), with the length of all takes beside it (the Storage tile has the bytes).
 */
export function motionTile(counts) {
  const c = counts ?? {};
  const all = c.hours_of_motion ?? 0;
  return {
    label: 'Motion captured',
    value: formatHours(c.hours_captured ?? 0),
    sub: `of ${formatHours(all)} in all takes`,
  };
}

/** Colours of the job states in charts (the badges' hues). */
export const STATE_COLORS = { queued: '#98a2b3', running: '#2563eb', succeeded: '#17b26a', failed: '#f04438', cancelled: '#f79009' };

function isoDay(d) {
  const p = (n) => String(n).padStart(2, '0');
  return `${d.getUTCFullYear()}-${p(d.getUTCMonth() + 1)}-${p(d.getUTCDate())}`;
}

/**
 * Every day from `days - 1` days before `end` to `end` ("YYYY-MM-DD"), so quiet days show
 * as empty slots instead of disappearing.
 */
export function dayRange(end, days = 14) {
  const t = Date.parse(`${end}T00:00:00Z`);
  if (!Number.isFinite(t)) return [];
  return Array.from({ length: days }, (_, i) => isoDay(new Date(t - (days - 1 - i) * 86400000)));
}

/**
 * `jobs.per_day` rows [{day, state, n}] -> a stacked bar plot (one series per state that
 * occurs, in the job-state order, unknown states last). Days run from the first row (or
 * `days` before the last) to `today`, with empty days filled in.
 */
export function jobsPerDayPlot(perDay, { today, days = 14 } = {}) {
  const rows = (Array.isArray(perDay) ? perDay : []).filter((r) => r && /^\d{4}-\d{2}-\d{2}$/.test(String(r.day)));
  const last = [today, ...rows.map((r) => String(r.day))].filter(Boolean).sort().at(-1);
  const range = last ? dayRange(last, days) : [];
  const index = new Map(range.map((d, i) => [d, i]));
  const seen = [...new Set(rows.map((r) => String(r.state)))];
  const states = [...JOB_STATES.filter((s) => seen.includes(s)), ...seen.filter((s) => !JOB_STATES.includes(s))];
  const series = states.map((state) => {
    const y = range.map(() => 0);
    for (const r of rows) if (String(r.state) === state && index.has(String(r.day))) y[index.get(String(r.day))] += Number(r.n) || 0;
    return { name: state, x: range.map((_, i) => i), y, color: STATE_COLORS[state] };
  });
  // Jobs are counted whole: at least 0-5 on the axis, so a quiet fortnight gets ticks at
  // 1, 2, 3 ... rather than 0.2, 0.4 ... jobs.
  const busiest = Math.max(0, ...range.map((_, i) => series.reduce((sum, s) => sum + s.y[i], 0)));
  return {
    id: 'jobs-per-day',
    y_range: [0, Math.max(5, busiest)],
    title: 'Jobs per day',
    kind: 'bar',
    stacked: true,
    x_label: '',
    y_label: 'jobs',
    x_ticks: range.map((d) => d.slice(5)),
    series,
  };
}

const SOURCE_COLORS = { captured: '#4e79a7', generated: '#b07aa1', synthetic: '#f28e2b' };

/** `counts.takes_by_source` {captured: n, ...} -> a one-series bar plot, largest first. */
export function takesBySourcePlot(bySource) {
  const entries = Object.entries(bySource && typeof bySource === 'object' ? bySource : {})
    .map(([k, v]) => [k || 'unknown', Number(v) || 0])
    .sort((a, b) => b[1] - a[1] || a[0].localeCompare(b[0]));
  return {
    id: 'takes-by-source',
    title: 'Takes by source',
    kind: 'bar',
    x_label: '',
    y_label: 'takes',
    x_ticks: entries.map(([k]) => k),
    // One series per source so every bar gets its colour; stacked keeps each full width.
    stacked: true,
    series: entries.map(([k, v], i) => ({ name: k, x: [i], y: [v], color: SOURCE_COLORS[k] })),
  };
}

/** Metrics shown in the model table, in this order, when the model has them. */
export const HEADLINE_METRICS = ['accuracy', 'cv_accuracy', 'balanced_accuracy', 'f1_macro', 'test_mse', 'train_mse', 'r2'];

/**
 * [{key, value}] of the headline metrics a model has (numbers only), at most `limit`. A metric
 * given per learner (a spine model's {learner: error}) is shown for the learner the model
 * uses (`selected`), as "test_mse (final)".
 */
export function headlineMetrics(metrics, limit = 3) {
  const m = metrics && typeof metrics === 'object' ? metrics : {};
  const finite = (v) => typeof v === 'number' && Number.isFinite(v);
  const sel = typeof m.selected === 'string' ? m.selected : null;
  const out = [];
  for (const key of HEADLINE_METRICS) {
    const v = m[key];
    if (finite(v)) out.push({ key, value: v });
    else if (sel && v && typeof v === 'object' && finite(v[sel])) out.push({ key: `${key} (${sel})`, value: v[sel] });
  }
  if (out.length === 0) {
    // Nothing we know: fall back to the first numeric ones so the column is not empty.
    for (const [key, value] of Object.entries(m)) if (typeof value === 'number' && Number.isFinite(value)) out.push({ key, value });
  }
  return out.slice(0, limit);
}

/**
 * One factor's statistics from a dashboard agreement row ({alpha: {space: …}, ac2: {…},
 * rwg: {…}}) as ui/agreement.js reads them: {alpha, ac2, rwg}, null where missing.
 */
export function agreementRowStats(row, factor) {
  const pick = (key) => {
    const v = row?.[key]?.[factor];
    return v === undefined ? null : v;
  };
  return { alpha: pick('alpha'), ac2: pick('ac2'), rwg: pick('rwg') };
}

/** Worker health for the badge: {ok, label, detail}. */
export function workerStatus(workers) {
  const w = workers && typeof workers === 'object' ? workers : {};
  const names = Array.isArray(w.workers) ? w.workers : [];
  const count = Number.isFinite(Number(w.count)) ? Number(w.count) : names.length;
  if (w.reachable && count > 0) return { ok: true, label: `${count} worker${count === 1 ? '' : 's'}`, detail: names.join(', ') };
  if (w.reachable) return { ok: false, label: 'no worker answered', detail: 'The broker is reachable but no worker replied to the ping.' };
  return { ok: false, label: 'no worker answered', detail: w.error ? String(w.error) : 'The broker could not be reached.' };
}

/** Storage: used by media, free and the used fraction of the disk (0..1, or null). */
export function storageSummary(storage) {
  const s = storage && typeof storage === 'object' ? storage : {};
  const total = Number(s.disk_total);
  const free = Number(s.disk_free);
  const usedFraction = total > 0 && Number.isFinite(free) ? Math.min(Math.max((total - free) / total, 0), 1) : null;
  return { media: formatBytes(s.media_bytes), free: formatBytes(free), total: formatBytes(total), usedFraction };
}

/** Survey completion over experts: answered / (questions * experts), 0..1. */
export function surveyCompletion(survey) {
  const experts = Array.isArray(survey?.experts) ? survey.experts : [];
  const q = Number(survey?.questions) || 0;
  if (!q || experts.length === 0) return 0;
  const answered = experts.reduce((a, e) => a + Math.min(Number(e.answered) || 0, q), 0);
  return answered / (q * experts.length);
}

const ROLE_LABELS = { admin: 'an admin', researcher: 'a researcher', laban_expert: 'a Laban expert', viewer: 'a viewer' };
const ROLE_ORDER = ['admin', 'researcher', 'laban_expert', 'viewer'];

/**
 * What to tell someone the dashboard API refuses (403), from their roles (GET /api/me/):
 * a role they do have is named, with links to the pages that role can use; only an account
 * without any role is sent to a lab admin.
 */
export function roleNotice(roles) {
  const have = ROLE_ORDER.filter((r) => (roles ?? []).includes(r));
  if (have.includes('admin') || have.includes('researcher')) {
    return { kind: 'error', title: 'The dashboard could not be loaded', text: 'Your account has the researcher or admin role, but the server refused the dashboard. Reload the page or sign in again.', links: [{ href: '/takes/', text: 'Takes' }] };
  }
  if (have.length === 0) {
    return { kind: 'none', title: 'No role assigned', text: 'Your account has no role yet (viewer, Laban expert, researcher or admin). Ask a lab admin to add you to one.', links: [] };
  }
  const links = [{ href: '/takes/', text: have.includes('laban_expert') ? 'Takes — view and annotate' : 'Takes' }];
  if (have.includes('laban_expert')) links.push({ href: '/surveys/', text: 'Surveys — answer campaigns' });
  return {
    kind: 'role',
    title: 'The dashboard is for researchers and admins',
    text: `The dashboard is for researchers and admins; you are signed in as ${ROLE_LABELS[have[0]]}.`,
    links,
  };
}

