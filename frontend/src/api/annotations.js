import { request, toQuery } from './http.js';

/**
 * Annotation API: the caller (GET /api/me/), segments (phrase components of a take),
 * Effort annotations, import/export and the inter-annotator agreement of a take.
 * Plain data in and out, no DOM.
 */

function idPart(id, what) {
  const clean = String(id).trim();
  if (!/^[0-9]+$/.test(clean)) throw new Error(`Invalid ${what} id: ${JSON.stringify(id)}`);
  return clean;
}

/** @returns {Promise<{username: string, roles: string[]}>} */
export function getMe({ signal } = {}) {
  return request('/api/me/', { signal });
}

/** Every page of a paginated list (the annotation lists are small; page_size keeps it to one or two requests). */
async function listAll(base, params = {}, { signal } = {}) {
  const out = [];
  let url = `${base}${toQuery({ page_size: 500, ...params })}`;
  for (let guard = 0; url && guard < 50; guard += 1) {
    const data = await request(url, { signal });
    if (Array.isArray(data)) return data;
    out.push(...(data?.results ?? []));
    url = data?.next ? relative(data.next) : null;
  }
  return out;
}

function relative(url) {
  try {
    const u = new URL(url, globalThis.location?.href ?? 'http://localhost/');
    return `${u.pathname}${u.search}`;
  } catch {
    return url;
  }
}

export function listSegments(take, { signal } = {}) {
  return listAll('/api/segments/', { take: idPart(take, 'take') }, { signal });
}

export function createSegment(fields, { signal } = {}) {
  return request('/api/segments/', { method: 'POST', body: fields, signal });
}

export function updateSegment(id, fields, { signal } = {}) {
  return request(`/api/segments/${idPart(id, 'segment')}/`, { method: 'PATCH', body: fields, signal });
}

export function deleteSegment(id, { signal } = {}) {
  return request(`/api/segments/${idPart(id, 'segment')}/`, { method: 'DELETE', signal });
}

/** @param {{mine?: boolean, body_region?: string}} filters */
export function listAnnotations(take, { mine = false, body_region: region = '' } = {}, { signal } = {}) {
  return listAll('/api/annotations/', { take: idPart(take, 'take'), mine: mine ? 1 : '', body_region: region }, { signal });
}

export function createAnnotation(fields, { signal } = {}) {
  return request('/api/annotations/', { method: 'POST', body: fields, signal });
}

export function updateAnnotation(id, fields, { signal } = {}) {
  return request(`/api/annotations/${idPart(id, 'annotation')}/`, { method: 'PATCH', body: fields, signal });
}

export function deleteAnnotation(id, { signal } = {}) {
  return request(`/api/annotations/${idPart(id, 'annotation')}/`, { method: 'DELETE', signal });
}

export function annotationExportUrl(take, format = 'csv') {
  return `/api/annotations/export/${toQuery({ take: idPart(take, 'take'), format })}`;
}

/** POST a .csv or .json file -> {imported: n}. */
export function importAnnotations(file, { signal } = {}) {
  const form = new FormData();
  form.append('file', file, file.name);
  return request('/api/annotations/import/', { method: 'POST', body: form, signal });
}

/** The take's annotations as ELAN EAF 3.0 (GET), the same URL a .eaf file is imported to (POST). */
export function annotationEafUrl(take) {
  return `/api/takes/${idPart(take, 'take')}/annotations/eaf/`;
}

/** POST an ELAN .eaf file into a take -> {imported, ids, duplicates, duplicate_tiers}. */
export function importEaf(take, file, { signal } = {}) {
  const form = new FormData();
  form.append('file', file, file.name);
  return request(annotationEafUrl(take), { method: 'POST', body: form, signal });
}

export function getAgreement(take, { body_region: region = 'whole_body' } = {}, { signal } = {}) {
  return request(`/api/takes/${idPart(take, 'take')}/agreement/${toQuery({ body_region: region })}`, { signal });
}

/** The panels the caller may see (researchers all; experts the ones they sit on). */
export function listPanels({ signal } = {}) {
  return listAll('/api/panels/', {}, { signal });
}
