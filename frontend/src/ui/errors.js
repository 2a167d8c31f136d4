/**
 * How every page words a failure: the API's one error shape ({"error": {code, message,
 * fields}}, thrown as ApiError by src/api/http.js) or any other thrown value, as one line.
 */

/**
 * Readable lines from any API error value: strings, lists, and nested objects such as a
 * list field's per-item errors ({"2": ["..."]} -> "item 3: ..."); never raw JSON.
 */
export function errorMessages(value, prefix = '') {
  if (value === null || value === undefined) return [];
  if (typeof value === 'string') return [prefix + value];
  if (Array.isArray(value)) return value.flatMap((v) => errorMessages(v, prefix));
  if (typeof value === 'object') {
    return Object.entries(value).flatMap(([k, v]) => errorMessages(v, /^\d+$/.test(k) ? `${prefix}item ${Number(k) + 1}: ` : `${prefix}${k}: `));
  }
  return [prefix + String(value)];
}

/** Keys whose messages read without a "key: " prefix (form-wide errors, a job's params). */
const UNNAMED = new Set(['non_field_errors', 'params']);

/** The field errors of an API error as one "field: message; ..." string ('' when none). */
export function fieldDetail(fields) {
  if (!fields || typeof fields !== 'object') return '';
  return Object.entries(fields)
    .flatMap(([k, v]) => errorMessages(v, UNNAMED.has(k) ? '' : `${k}: `))
    .join('; ');
}

/**
 * One line for a thrown value: the message, then the field errors in brackets, or else the
 * error code when it says more than the generic "error" (e.g. "(conflict)", "(http_502)").
 */
export function describeError(err) {
  const message = (err && typeof err === 'object' && err.message) || String(err);
  const detail = fieldDetail(err?.fields);
  if (detail) return `${message} (${detail})`;
  const code = typeof err?.code === 'string' && err.code && err.code !== 'error' ? err.code : '';
  return code ? `${message} (${code})` : message;
}
