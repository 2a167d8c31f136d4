/**
 * Thin fetch wrapper shared by every API module: same-origin cookies, Django's CSRF
 * header on unsafe methods, and one error type carrying the API's error shape
 * {"error": {"code", "message", "fields"}}.
 */

const SAFE_METHODS = new Set(['GET', 'HEAD', 'OPTIONS', 'TRACE']);

export class ApiError extends Error {
  constructor(message, { status = 0, code = 'error', fields = {}, url = '' } = {}) {
    super(message);
    this.name = 'ApiError';
    this.status = status;
    this.code = code;
    this.fields = fields;
    this.url = url;
  }
}

export function getCookie(name, cookieString = globalThis.document?.cookie ?? '') {
  for (const part of cookieString.split(';')) {
    const eq = part.indexOf('=');
    if (eq < 0) continue;
    if (part.slice(0, eq).trim() === name) return decodeURIComponent(part.slice(eq + 1).trim());
  }
  return null;
}

/** Query string from a plain object, dropping empty values so filters can be left blank. */
export function toQuery(params = {}) {
  const search = new URLSearchParams();
  for (const [key, value] of Object.entries(params)) {
    if (value === undefined || value === null || value === '') continue;
    search.set(key, String(value));
  }
  const text = search.toString();
  return text ? `?${text}` : '';
}

/**
 * An ApiError from a failed response's parsed body (null when it was not JSON); shared by
 * fetch and the XMLHttpRequest upload (which reports progress, as fetch cannot).
 */
export function apiErrorFromBody(status, statusText, body, url) {
  const shaped = body && typeof body === 'object' ? body.error : null;
  if (shaped && typeof shaped === 'object') {
    return new ApiError(shaped.message || `${status} ${statusText}`, {
      status,
      code: shaped.code || 'error',
      fields: shaped.fields || {},
      url,
    });
  }
  const detail = body && typeof body.detail === 'string' ? body.detail : '';
  return new ApiError(detail || `Request failed: ${status} ${statusText}`.trim(), {
    status,
    code: `http_${status}`,
    url,
  });
}

async function errorFromResponse(response, url) {
  let body = null;
  try {
    body = await response.json();
  } catch {
    // Non-JSON error page (proxy, debug 500): fall back to the status line.
  }
  return apiErrorFromBody(response.status, response.statusText, body, url);
}

/**
 * @param {string} url
 * @param {{method?: string, body?: any, as?: 'json'|'arrayBuffer', signal?: AbortSignal}} options
 */
export async function request(url, { method = 'GET', body, as = 'json', signal } = {}) {
  const upper = method.toUpperCase();
  const headers = { Accept: as === 'arrayBuffer' ? 'application/octet-stream' : 'application/json' };
  const init = { method: upper, credentials: 'same-origin', headers, signal };
  if (!SAFE_METHODS.has(upper)) {
    const token = getCookie('csrftoken');
    if (token) headers['X-CSRFToken'] = token;
  }
  if (body instanceof FormData) {
    // multipart uploads: the browser sets the Content-Type with its boundary.
    init.body = body;
  } else if (body !== undefined) {
    headers['Content-Type'] = 'application/json';
    init.body = JSON.stringify(body);
  }

  let response;
  try {
    response = await fetch(url, init);
  } catch (err) {
    if (err?.name === 'AbortError') throw err;
    throw new ApiError(`Network error while requesting ${url}: ${err?.message || err}`, {
      code: 'network_error',
      url,
    });
  }
  if (!response.ok) throw await errorFromResponse(response, url);
  if (response.status === 204) return null;
  if (as === 'arrayBuffer') return response.arrayBuffer();
  try {
    return await response.json();
  } catch (err) {
    throw new ApiError(`Malformed JSON from ${url}: ${err.message}`, {
      status: response.status,
      code: 'bad_response',
      url,
    });
  }
}
