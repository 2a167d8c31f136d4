import { parseFrames } from './frames.js';
import { ApiError, apiErrorFromBody, getCookie, request, toQuery } from './http.js';

const BASE = '/api/takes/';

function takeUrl(id) {
  const clean = String(id).trim();
  if (!/^[A-Za-z0-9_-]+$/.test(clean)) throw new Error(`Invalid take id: ${JSON.stringify(id)}`);
  return `${BASE}${encodeURIComponent(clean)}/`;
}

/** @returns {Promise<object>} the take as the API describes it */
export function getTake(id, { signal } = {}) {
  return request(takeUrl(id), { signal });
}

/**
 * @param {{page?: number, ordering?: string, content?: string, style?: string,
 *          intensity?: string, source?: string}} params
 * @returns {Promise<{count:number, next:string|null, previous:string|null, results:object[]}>}
 */
export function listTakes(params = {}, { signal } = {}) {
  return request(`${BASE}${toQuery(params)}`, { signal });
}

/**
 * Several skeleton takes of one rig as one binary glTF, each take an animation
 * (`GET /api/takes/export/?ids=…&format=glb`). @returns {Promise<ArrayBuffer>}
 */
export function exportTakesGlb(ids, { signal } = {}) {
  return request(`${BASE}export/${toQuery({ ids: ids.map(String).join(','), format: 'glb' })}`, { as: 'arrayBuffer', signal });
}

/** Fetches the binary EMSF frames of a take and parses them (see frames.js). */
export async function getFrames(id, { signal } = {}) {
  const buffer = await request(`${takeUrl(id)}frames/`, { as: 'arrayBuffer', signal });
  return parseFrames(buffer);
}

/**
 * POST /api/takes/ as multipart with the CSRF header, through XMLHttpRequest so the page can
 * show upload progress. Resolves {status, body}: 201 with the take, or 202 with {"job": id}
 * for a file the server imports in a job. Rejects with an ApiError in the API's error shape.
 * @param {FormData} form  file, name, performer, session, content, style, intensity
 * @param {{onProgress?: (loaded: number, total: number) => void, xhr?: () => XMLHttpRequest}} options
 */
export function uploadTake(form, { onProgress, xhr: makeXhr = () => new XMLHttpRequest() } = {}) {
  return new Promise((resolve, reject) => {
    const xhr = makeXhr();
    xhr.open('POST', BASE);
    xhr.withCredentials = true;
    xhr.setRequestHeader('Accept', 'application/json');
    const token = getCookie('csrftoken');
    if (token) xhr.setRequestHeader('X-CSRFToken', token);
    if (onProgress && xhr.upload) {
      xhr.upload.addEventListener('progress', (e) => onProgress(e.loaded, e.lengthComputable ? e.total : 0));
    }
    xhr.addEventListener('load', () => {
      let body = null;
      try {
        body = xhr.responseText ? JSON.parse(xhr.responseText) : null;
      } catch {
        // a non-JSON error page: the status line below says what happened
      }
      if (xhr.status >= 200 && xhr.status < 300) resolve({ status: xhr.status, body });
      else reject(apiErrorFromBody(xhr.status, xhr.statusText, body, BASE));
    });
    xhr.addEventListener('error', () => reject(new ApiError(`Network error while uploading to ${BASE}`, { code: 'network_error', url: BASE })));
    xhr.addEventListener('abort', () => reject(new ApiError('The upload was cancelled.', { code: 'aborted', url: BASE })));
    xhr.send(form);
  });
}

/** PATCH /api/takes/{id}/ with the fields to change; resolves the updated take. */
export function updateTake(id, changes) {
  return request(takeUrl(id), { method: 'PATCH', body: changes });
}

/** DELETE /api/takes/{id}/ (the take's rows and files); resolves null. */
export function deleteTake(id) {
  return request(takeUrl(id), { method: 'DELETE' });
}

/**
 * POST /api/takes/bulk-update/: the same fields on many takes, all or none.
 * @returns {Promise<{updated: number, takes: object[]}>}
 */
export function bulkUpdateTakes(ids, changes) {
  return request(`${BASE}bulk-update/`, { method: 'POST', body: { ids: ids.map(Number), set: changes } });
}

/**
 * GET /api/takes/facets/: every filter's values with their counts over the whole database,
 * narrowed by the list's other filters (`params`, as listTakes takes them).
 */
export function getTakeFacets(params = {}, { signal } = {}) {
  return request(`${BASE}facets/${toQuery(params)}`, { signal });
}

/**
 * GET /api/takes/{id}/gaps/: a marker take's gaps per marker (start, length in frames and
 * seconds, edge) and the fraction missing; a 400 for a skeleton take.
 */
export function getTakeGaps(id, { signal } = {}) {
  return request(`${takeUrl(id)}gaps/`, { signal });
}
