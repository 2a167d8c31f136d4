import { request } from './http.js';

/**
 * GET /api/takes/{id}/spine/ -> the deformable spine of a take (control points, curve
 * data, length ratios and angles per segment); `c` and `variant` ask for the exaggerated
 * version (c = 0.5 neutral). 404 (ApiError.status) when the take has no spine data.
 */
export function getSpine(take, { c, variant, signal } = {}) {
  const clean = String(take).trim();
  if (!/^[0-9]+$/.test(clean)) throw new Error(`Invalid take id: ${JSON.stringify(take)}`);
  const q = new URLSearchParams();
  if (c !== undefined && c !== null) q.set('c', String(Number(Number(c).toFixed(6))));
  if (variant) q.set('variant', variant);
  const text = q.toString();
  return request(`/api/takes/${clean}/spine/${text ? `?${text}` : ''}`, { signal });
}
