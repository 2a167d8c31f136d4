import { parseFrames } from './frames.js';
import { request, toQuery } from './http.js';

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

/** Fetches the binary EMSF frames of a take and parses them (see frames.js). */
export async function getFrames(id, { signal } = {}) {
  const buffer = await request(`${takeUrl(id)}frames/`, { as: 'arrayBuffer', signal });
  return parseFrames(buffer);
}
