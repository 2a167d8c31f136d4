import { apiFieldErrors } from './params.js';

/**
 * The take list's upload form without the DOM: the server's limits (which the template
 * states), the checks made before sending, and what a 201 / 202 / error answer means.
 */

export const UPLOAD_FIELDS = ['file', 'asf', 'name', 'performer', 'session', 'content', 'style', 'intensity'];
export const DEFAULT_LIMITS = Object.freeze({ maxBytes: 200 * 1024 * 1024, syncMaxBytes: 16 * 1024 * 1024, extensions: ['.bvh', '.c3d'] });

/** 1536 -> "1.5 KB", 200 * 2^20 -> "200 MB" (binary units, as the settings are written). */
export function formatBytes(n) {
  const v = Number(n);
  if (!Number.isFinite(v) || v < 0) return '—';
  if (v < 1024) return `${v} B`;
  const units = ['KB', 'MB', 'GB', 'TB'];
  let x = v / 1024;
  let i = 0;
  while (x >= 1024 && i < units.length - 1) {
    x /= 1024;
    i += 1;
  }
  const text = x >= 100 || Number.isInteger(x) ? String(Math.round(x)) : x.toFixed(1).replace(/\.0$/, '');
  return `${text} ${units[i]}`;
}

/** Limits from the form's data attributes (`data-max-bytes`, ...), defaults where absent. */
export function readLimits(dataset = {}) {
  const int = (v, d) => (Number.isFinite(Number.parseInt(v, 10)) && Number.parseInt(v, 10) > 0 ? Number.parseInt(v, 10) : d);
  const exts = String(dataset.extensions ?? '')
    .split(',')
    .map((e) => e.trim().toLowerCase())
    .filter(Boolean)
    .map((e) => (e.startsWith('.') ? e : `.${e}`));
  return {
    maxBytes: int(dataset.maxBytes, DEFAULT_LIMITS.maxBytes),
    syncMaxBytes: int(dataset.syncMaxBytes, DEFAULT_LIMITS.syncMaxBytes),
    extensions: exts.length ? exts : [...DEFAULT_LIMITS.extensions],
  };
}

function extensionOf(name) {
  const s = String(name ?? '');
  const dot = s.lastIndexOf('.');
  return dot > 0 || (dot === 0 && s.length > 1) ? s.slice(dot).toLowerCase() : '';
}

/** ['.bvh', '.c3d'] -> "BVH or C3D"; three or more: "BVH, C3D, TRC or AMC (with its ASF)". */
export function describeTypes(extensions) {
  const names = extensions.map((e) => (e === '.amc' ? 'AMC (with its ASF)' : e.slice(1).toUpperCase()));
  return names.length > 2 ? `${names.slice(0, -1).join(', ')} or ${names[names.length - 1]}` : names.join(' or ');
}

/** "BVH or C3D, up to 200 MB; files over 16 MB are imported by a background job." */
export function describeLimits(limits) {
  const later = limits.extensions.includes('.amc') ? ' (an AMC with its ASF is always imported at once)' : '';
  return `${describeTypes(limits.extensions)}, up to ${formatBytes(limits.maxBytes)}; files over ${formatBytes(limits.syncMaxBytes)} are imported by a background job${later}.`;
}

/** ".bvh, .c3d or .trc": a list in words. */
function orList(items) {
  return items.length > 1 ? `${items.slice(0, -1).join(', ')} or ${items.at(-1)}` : String(items[0] ?? '');
}

/**
 * A chosen file ({name, size}) -> an error message, or null when it may be sent. An .amc (CMU
 * motion) is sent with its skeleton, the .asf chosen as `asf` (the API's `asf` field).
 */
export function checkUploadFile(file, limits = DEFAULT_LIMITS, { asf = null } = {}) {
  if (!file) return `Choose a ${orList(limits.extensions.map((e) => e.slice(1).toUpperCase()))} file.`;
  const ext = extensionOf(file.name);
  if (ext === '.asf' && limits.extensions.includes('.amc')) return `${file.name} is a skeleton without motion: choose its .amc as the file and the .asf as its skeleton.`;
  if (!limits.extensions.includes(ext)) return `${file.name} is not a ${orList(limits.extensions)} file.`;
  if (!(file.size > 0)) return `${file.name} is empty.`;
  if (file.size > limits.maxBytes) return `${file.name} is ${formatBytes(file.size)}; the limit is ${formatBytes(limits.maxBytes)}.`;
  if (ext === '.amc') {
    if (!asf) return `${file.name} holds motion only: choose its skeleton (.asf) too.`;
    if (extensionOf(asf.name) !== '.asf') return `${asf.name} is not an .asf file; an .amc's skeleton is its .asf.`;
    if (!(asf.size > 0)) return `${asf.name} is empty.`;
  }
  return null;
}

/** The take's name suggested from a file name: "walk_01.bvh" -> "walk_01". */
export function nameFromFile(name) {
  const s = String(name ?? '');
  const ext = extensionOf(s);
  return ext ? s.slice(0, -ext.length) : s;
}

/** A successful answer: 202 {"job": id} -> {kind: 'job', job}; 201 take -> {kind: 'take', take}. */
export function uploadOutcome(status, body) {
  if (status === 202 || (body && body.job !== undefined && body.job !== null && body.name === undefined)) {
    const job = typeof body?.job === 'object' && body.job !== null ? body.job.id : body?.job;
    return { kind: 'job', job: job ?? body?.id ?? null };
  }
  return { kind: 'take', take: body };
}

/**
 * What the import read leniently (e.g. a BVH with one frame row more than it declares), from
 * the take's provenance.import_warnings: [] when there is nothing to say.
 */
export function importWarnings(take) {
  const list = take?.provenance?.import_warnings;
  return Array.isArray(list) ? list.filter((w) => typeof w === 'string' && w.trim() !== '') : [];
}

/** The upload result's line for those warnings, or null: "Imported with a warning: …". */
export function importWarningText(take) {
  const list = importWarnings(take);
  if (!list.length) return null;
  return `Imported with ${list.length === 1 ? 'a warning' : `${list.length} warnings`}: ${list.join('; ')}`;
}

/**
 * An ApiError from the upload -> messages per form field and general ones. A 413 (the body
 * is over the limit) and a 415 (file type) belong to the file field even without `fields`.
 */
export function uploadErrors(err) {
  const { byField, general } = apiFieldErrors(err?.fields ?? {}, UPLOAD_FIELDS);
  const any = Object.keys(byField).length > 0 || general.length > 0;
  if (!any) {
    const msg = err?.message || String(err);
    if (err?.status === 413 || err?.status === 415) byField.file = [msg];
    else general.push(msg);
  }
  return { byField, general };
}
