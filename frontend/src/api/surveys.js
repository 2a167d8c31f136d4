import { request, toQuery } from './http.js';

/**
 * Pairwise survey campaigns: list/create, the expert's next question (and the one after it,
 * for prefetching), responses, and the researcher's analysis. Plain data, no DOM.
 */

function surveyUrl(id) {
  const clean = String(id).trim();
  if (!/^[0-9]+$/.test(clean)) throw new Error(`Invalid survey id: ${JSON.stringify(id)}`);
  return `/api/surveys/${clean}/`;
}

export function listSurveys(params = {}, { signal } = {}) {
  return request(`/api/surveys/${toQuery(params)}`, { signal });
}

export function getSurvey(id, { signal } = {}) {
  return request(surveyUrl(id), { signal });
}

/** POST /api/surveys/ -> 201 campaign with "job" (the generation job to poll). */
export function createSurvey(fields, { signal } = {}) {
  return request('/api/surveys/', { method: 'POST', body: fields, signal });
}

/**
 * The next unanswered question, or null when the expert is done (204).
 * `ahead` asks for the question after the next one (served too): prefetching.
 * `preview` (researchers, admins): the question at `position` of the caller's order, exactly
 * as an expert sees it, with nothing stored; null past the last one.
 */
export function nextQuestion(id, { ahead = false, preview = false, position = 0, signal } = {}) {
  if (preview) return request(`${surveyUrl(id)}next/${toQuery({ preview: 1, position: Math.max(0, Math.floor(Number(position) || 0)) })}`, { signal });
  return request(`${surveyUrl(id)}next/${ahead ? '?ahead=1' : ''}`, { signal });
}

/** @param {{question: number, choice: 'left'|'right'|'cannot_tell', response_ms: number, note?: string, new_quality?: boolean}} answer */
export function postResponse(id, answer, { signal } = {}) {
  return request(`${surveyUrl(id)}responses/`, { method: 'POST', body: answer, signal });
}

/** POST .../close/ -> the campaign, closed (researchers, admins): it takes no more answers. */
export function closeSurvey(id, { signal } = {}) {
  return request(`${surveyUrl(id)}close/`, { method: 'POST', signal });
}

export function getSurveyAnalysis(id, { signal } = {}) {
  return request(`${surveyUrl(id)}analysis/`, { signal });
}

export const surveyExportUrl = (id) => `${surveyUrl(id)}export/`;
export const surveyPlayUrl = (id, { preview = false } = {}) => `/survey/${encodeURIComponent(id)}/${preview ? '?preview=1' : ''}`;
export const surveyAnalysisUrl = (id) => `/surveys/${encodeURIComponent(id)}/`;
