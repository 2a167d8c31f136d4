import { request } from './http.js';

/**
 * Panels of Laban experts (POST/PATCH/DELETE /api/panels/, POST /api/panels/{id}/close/) and
 * the experts a researcher may seat on one (GET /api/experts/). Listing is listPanels in
 * annotations.js (the annotate page reads it too). Plain data in and out, no DOM.
 */

function panelUrl(id) {
  const clean = String(id).trim();
  if (!/^[0-9]+$/.test(clean)) throw new Error(`Invalid panel id: ${JSON.stringify(id)}`);
  return `/api/panels/${clean}/`;
}

/** @param {{name: string, takes: number[], experts: string[]}} body */
export function createPanel(body, { signal } = {}) {
  return request('/api/panels/', { method: 'POST', body, signal });
}

export function closePanel(id, { signal } = {}) {
  return request(`${panelUrl(id)}close/`, { method: 'POST', signal });
}

export function deletePanel(id, { signal } = {}) {
  return request(panelUrl(id), { method: 'DELETE', signal });
}

/** @returns {Promise<{username: string, name: string}[]>} */
export function listExperts({ signal } = {}) {
  return request('/api/experts/', { signal });
}
