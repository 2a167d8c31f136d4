import { parseIdList } from './format.js';
import { errorMessages } from './errors.js';

/**
 * Job parameter forms without the DOM: raw form values <-> typed params, query-string
 * prefill, and the API's field errors. A field is {name, kind, required, default?, choices?, help}
 * with kind one of take|takes|model|models|number|numbers|string|choice|boolean|object.
 */

export const LIST_KINDS = new Set(['takes', 'models']);
const ID_KINDS = new Set(['take', 'model']);

/** "1, 2.5  -3;4e-1" -> {value: [1, 2.5, -3, 0.4]}; the first bad token -> {error}. */
export function parseNumbers(text) {
  const tokens = String(text ?? '')
    .split(/[\s,;]+/)
    .filter((t) => t !== '');
  const value = [];
  for (const t of tokens) {
    const n = Number(t);
    if (!Number.isFinite(n)) return { error: `"${t}" is not a number.` };
    value.push(n);
  }
  return { value };
}

/** Ids stay numbers when they look like numbers (the API's primary keys). */
function idValue(id) {
  const s = String(id).trim();
  return /^\d+$/.test(s) ? Number(s) : s;
}

/** A field's initial raw (form) value from a typed value, e.g. its default. */
export function toRaw(field, value) {
  if (value === undefined || value === null) {
    if (field.kind === 'boolean') return false;
    return LIST_KINDS.has(field.kind) ? [] : '';
  }
  switch (field.kind) {
    case 'boolean':
      return value === true || value === 'true';
    case 'takes':
    case 'models':
      return (Array.isArray(value) ? value : parseIdList(String(value))).map(String);
    case 'numbers':
    case 'strings':
      return Array.isArray(value) ? value.join(', ') : String(value);
    case 'object':
      return typeof value === 'string' ? value : JSON.stringify(value, null, 2);
    default:
      return String(value);
  }
}

/** A raw value from the query string (?low_take=3&takes=1,2&alphas=-1,0.5&standardize=true). */
function rawFromQuery(field, text) {
  if (text === null || text === undefined) return undefined;
  switch (field.kind) {
    case 'boolean':
      return ['1', 'true', 'yes', 'on'].includes(String(text).toLowerCase());
    case 'takes':
    case 'models':
      return parseIdList(text);
    default:
      return String(text);
  }
}

/** Initial raw values for a type's fields: query string first, then defaults. */
export function initialRaw(fields, search = new URLSearchParams()) {
  const out = {};
  for (const f of fields) {
    const q = rawFromQuery(f, search.get(f.name));
    out[f.name] = q !== undefined ? q : toRaw(f, f.default);
  }
  return out;
}

/**
 * One raw form value -> {value} (typed), {omit: true} (blank optional field) or {error}.
 */
export function parseField(field, raw) {
  const blank = raw === undefined || raw === null || (typeof raw === 'string' && raw.trim() === '') || (Array.isArray(raw) && raw.length === 0);
  if (field.kind === 'boolean') return { value: Boolean(raw) };
  if (blank) return field.required ? { error: 'This field is required.' } : { omit: true };
  switch (field.kind) {
    case 'take':
    case 'model':
      return { value: idValue(raw) };
    case 'takes':
    case 'models':
      return { value: (Array.isArray(raw) ? raw : parseIdList(raw)).map(idValue) };
    case 'number': {
      const n = Number(String(raw).trim());
      return Number.isFinite(n) ? { value: n } : { error: 'Enter a number.' };
    }
    case 'numbers': {
      const r = parseNumbers(raw);
      if (r.error) return r;
      if (r.value.length === 0) return field.required ? { error: 'This field is required.' } : { omit: true };
      return r;
    }
    case 'strings': {
      // Names separated by commas (joint names have no commas); a JSON list is taken as is.
      const text = String(raw).trim();
      if (text.startsWith('[')) {
        try {
          const list = JSON.parse(text);
          if (Array.isArray(list)) return { value: list.map((v) => String(v).trim()).filter(Boolean) };
        } catch {
          /* fall through to the comma rule */
        }
      }
      const names = text.split(',').map((v) => v.trim()).filter(Boolean);
      return names.length ? { value: names } : field.required ? { error: 'This field is required.' } : { omit: true };
    }
    case 'object':
      try {
        return { value: JSON.parse(String(raw)) };
      } catch (err) {
        return { error: `Invalid JSON: ${err.message}` };
      }
    case 'choice': {
      const s = String(raw);
      if (Array.isArray(field.choices) && field.choices.length && !field.choices.includes(s)) {
        return { error: `Choose one of ${field.choices.join(', ')}.` };
      }
      return { value: s };
    }
    default:
      return { value: String(raw).trim() };
  }
}

/** All fields -> {params, errors: {name: [msg]}, ok}. */
export function collectParams(fields, raw) {
  const params = {};
  const errors = {};
  for (const f of fields) {
    const r = parseField(f, raw[f.name]);
    if (r.error) errors[f.name] = [r.error];
    else if (!r.omit) params[f.name] = r.value;
  }
  return { params, errors, ok: Object.keys(errors).length === 0 };
}

/** Typed params -> launcher query string, to relaunch a job with the same settings. */
export function paramsToQuery(type, params = {}) {
  const q = new URLSearchParams();
  if (type) q.set('type', type);
  for (const [key, value] of Object.entries(params || {})) {
    if (value === undefined || value === null) continue;
    if (Array.isArray(value) && value.every((v) => typeof v !== 'object' || v === null)) q.set(key, value.join(','));
    else if (typeof value === 'object') q.set(key, JSON.stringify(value));
    else q.set(key, String(value));
  }
  const s = q.toString();
  return s ? `?${s}` : '';
}

/**
 * The API's error fields ({"params": {"alphas": ["..."]}, "type": ["..."]}) split into
 * messages per parameter and general ones (non-field errors, unknown type, bad params shape).
 */
export function apiFieldErrors(fields, known = []) {
  const byField = {};
  const general = [];
  const names = new Set(known);
  for (const [key, value] of Object.entries(fields || {})) {
    if (key === 'params' && value && typeof value === 'object' && !Array.isArray(value)) {
      for (const [name, v] of Object.entries(value)) {
        if (names.has(name)) byField[name] = errorMessages(v);
        else general.push(...errorMessages(v, name === 'non_field_errors' ? '' : `${name}: `));
      }
    } else if (names.has(key)) {
      byField[key] = errorMessages(value);
    } else {
      general.push(...errorMessages(value, key === 'non_field_errors' || key === 'params' ? '' : `${key}: `));
    }
  }
  return { byField, general };
}

/**
 * Job types the server runs for itself: `import` stages large uploads (the take list's upload
 * form is the way in), `survey_generate` is started by creating a campaign, `positions` is
 * computed when the viewer first asks. They stay out of the launcher's menu unless the URL
 * names one (a job page's "Run again…").
 */
export const INTERNAL_JOB_TYPES = ['import', 'positions', 'survey_generate'];
/** Fields only the server sets (an import's staged upload). */
export const INTERNAL_FIELDS = { import: ['upload'] };
export const DEFAULT_JOB_TYPE = 'interpolate';

/** The launcher's menu: user-facing types, plus `wanted` when the URL asks for an internal one. */
export function menuJobTypes(types, wanted = null) {
  return (types || [])
    .filter((t) => !INTERNAL_JOB_TYPES.includes(t.type) || t.type === wanted)
    .map((t) => {
      const hidden = INTERNAL_FIELDS[t.type] ?? [];
      const fields = Array.isArray(t.fields) ? t.fields.filter((f) => !hidden.includes(f.name)) : [];
      return { ...t, fields };
    });
}

/** The type the launcher opens on: the URL's, else the default, else the first in the menu. */
export function initialJobType(menu, wanted = null) {
  return menu.find((t) => t.type === wanted) ?? menu.find((t) => t.type === DEFAULT_JOB_TYPE) ?? menu[0] ?? null;
}
