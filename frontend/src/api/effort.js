import { parseFrames } from './frames.js';
import { request, toQuery } from './http.js';

/**
 * Effort knobs and machine suggestions (issue 18). Plain data in and out, no DOM, no three.js.
 *
 * - getEffortPreview: GET /api/takes/{id}/effort/preview/?space=&weight=&time=&flow=[&model=][&region=]
 *   answers the edited take's world positions as an EMSF v1 stream (the frames format) whose
 *   header carries `effort`: {predicted: {before, after}, edit, model: {id, name}}.
 * - getEffortSuggestions: GET /api/takes/{id}/effort/ -> the take's stored machine suggestions,
 *   newest first (never expert annotations).
 */

function takeEffortUrl(id) {
  const clean = String(id).trim();
  if (!/^[0-9]+$/.test(clean)) throw new Error(`Invalid take id: ${JSON.stringify(id)}`);
  return `/api/takes/${clean}/effort/`;
}

/**
 * @param {number|string} takeId
 * @param {Record<string, string|number>} query  the knob values as previewQuery() writes them
 * @returns {Promise<{frames: object, effort: object|null}>} parsed frames and the header's `effort`
 */
export async function getEffortPreview(takeId, query, { signal } = {}) {
  const buffer = await request(`${takeEffortUrl(takeId)}preview/${toQuery(query)}`, { as: 'arrayBuffer', signal });
  const frames = parseFrames(buffer);
  const effort = frames.header?.effort;
  return { frames, effort: effort && typeof effort === 'object' ? effort : null };
}

/** @returns {Promise<object[]>} the take's suggestions, newest first ([] when it has none) */
export async function getEffortSuggestions(takeId, { signal } = {}) {
  const data = await request(takeEffortUrl(takeId), { signal });
  return Array.isArray(data?.suggestions) ? data.suggestions : [];
}
