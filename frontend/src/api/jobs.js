import { request, toQuery } from './http.js';

/**
 * Jobs API: list/poll/submit/cancel/retry, the job-type catalogue, plot data and the
 * trained-model list (for "model" parameters). Plain data in and out, no DOM.
 */

const BASE = '/api/jobs/';

function jobUrl(id) {
  const clean = String(id).trim();
  if (!/^[0-9]+$/.test(clean)) throw new Error(`Invalid job id: ${JSON.stringify(id)}`);
  return `${BASE}${clean}/`;
}

/**
 * @param {{page?: number, state?: string, type?: string, ordering?: string}} params
 * @returns {Promise<{count:number, next:string|null, previous:string|null, results:object[]}>}
 */
export function listJobs(params = {}, { signal } = {}) {
  return request(`${BASE}${toQuery(params)}`, { signal });
}

export function getJob(id, { signal } = {}) {
  return request(jobUrl(id), { signal });
}

/** @returns {Promise<object[]>} the job's plots; [] when it has none (yet). */
export async function getJobPlots(id, { signal } = {}) {
  const data = await request(`${jobUrl(id)}plots/`, { signal });
  return Array.isArray(data?.plots) ? data.plots : [];
}

/** POST /api/jobs/ -> 202 {"job": id, ...}; field errors arrive as ApiError.fields.params. */
export function createJob(type, params, { signal } = {}) {
  return request(BASE, { method: 'POST', body: { type, params }, signal });
}

export function cancelJob(id, { signal } = {}) {
  return request(`${jobUrl(id)}cancel/`, { method: 'POST', signal });
}

/** @returns {Promise<{job: number}>} the new job's id (plus its fields). */
export function retryJob(id, { signal } = {}) {
  return request(`${jobUrl(id)}retry/`, { method: 'POST', signal });
}

/** @returns {Promise<object[]>} [{type, title, description, fields: [...]}] */
export async function listJobTypes({ signal } = {}) {
  const data = await request('/api/job-types/', { signal });
  return Array.isArray(data?.types) ? data.types : [];
}

/** Trained models (for "model" parameters). */
export function listModels(params = {}, { signal } = {}) {
  return request(`/api/models/${toQuery(params)}`, { signal });
}
