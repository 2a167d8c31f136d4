import { request } from './http.js';

/**
 * A take's reference video (GET/POST/PATCH/DELETE /api/takes/{id}/video/): metadata in and out;
 * the video itself plays from the metadata's `url` (range requests). Plain data, no DOM.
 */

function takePart(take) {
  const clean = String(take).trim();
  if (!/^[0-9]+$/.test(clean)) throw new Error(`Invalid take id: ${JSON.stringify(take)}`);
  return clean;
}

/** The video's metadata, or null when the take has none (the API answers 204). */
export function getTakeVideo(take, { signal } = {}) {
  return request(`/api/takes/${takePart(take)}/video/`, { signal });
}

/** Uploads an MP4 or WebM as the take's video (replacing one it had). */
export function uploadTakeVideo(take, file, { signal } = {}) {
  const form = new FormData();
  form.append('file', file, file.name);
  return request(`/api/takes/${takePart(take)}/video/`, { method: 'POST', body: form, signal });
}

/** Saves the sync: {offset_s, rate}. */
export function updateTakeVideo(take, fields, { signal } = {}) {
  return request(`/api/takes/${takePart(take)}/video/`, { method: 'PATCH', body: fields, signal });
}

export function deleteTakeVideo(take, { signal } = {}) {
  return request(`/api/takes/${takePart(take)}/video/`, { method: 'DELETE', signal });
}
