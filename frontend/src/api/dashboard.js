import { request } from './http.js';

/**
 * GET /api/dashboard/ (researchers and admins): counts, jobs (by state, live, failed,
 * per day), worker ping, survey progress, agreement overview, models and storage.
 */
export function getDashboard({ signal } = {}) {
  return request('/api/dashboard/', { signal });
}
