import { formatAlpha } from './jobs.js';

/**
 * Interpolation families (job type "interpolate"): result {takes: [ids in alpha order],
 * alphas: [...], low_take, high_take}. Pure helpers for the viewer's alpha slider.
 */

/** Index of the alpha nearest to `a` (ties go to the lower one); -1 for an empty list. */
export function nearestIndex(alphas, a) {
  const x = Number(a);
  let best = -1;
  for (let i = 0; i < alphas.length; i += 1) {
    if (best < 0 || Math.abs(alphas[i] - x) < Math.abs(alphas[best] - x) - 1e-12) best = i;
  }
  return best;
}

/**
 * The family from a job, or an error string explaining why there is none.
 * @returns {{family?: {jobId, low, high, members: {id: string, alpha: number}[]}, error?: string}}
 */
export function familyFromJob(job) {
  if (!job || typeof job !== 'object') return { error: 'no job' };
  const r = job.result && typeof job.result === 'object' ? job.result : {};
  const p = job.params && typeof job.params === 'object' ? job.params : {};
  const takes = Array.isArray(r.takes) ? r.takes.map(String) : [];
  const alphas = Array.isArray(r.alphas) ? r.alphas.map(Number) : [];
  const low = r.low_take ?? p.low_take;
  const high = r.high_take ?? p.high_take;
  if (job.state !== 'succeeded') return { error: `job #${job.id} is ${job.state}; the family appears when it has succeeded` };
  if (takes.length === 0) return { error: `job #${job.id} generated no takes` };
  if (low === undefined || low === null || high === undefined || high === null) return { error: `job #${job.id} does not name its low and high takes` };
  const n = Math.min(takes.length, alphas.length);
  if (n === 0) return { error: `job #${job.id} has no alphas for its takes` };
  const members = takes.slice(0, n).map((id, i) => ({ id, alpha: alphas[i] }));
  members.sort((a, b) => a.alpha - b.alpha);
  return { family: { jobId: String(job.id), low: String(low), high: String(high), members } };
}

/**
 * Slider geometry: the scale spans every alpha plus 0 and 1 (so "low" and "high" can be
 * marked even when they are not stops); positions are percentages along the track.
 */
export function alphaScale(alphas) {
  const all = [...alphas, 0, 1].filter(Number.isFinite);
  const min = Math.min(...all);
  const max = Math.max(...all);
  const pct = (a) => (max > min ? ((a - min) / (max - min)) * 100 : 50);
  return {
    min,
    max,
    pct,
    stops: alphas.map((a) => ({ alpha: a, pct: pct(a), label: formatAlpha(a) })),
    low: pct(0),
    high: pct(1),
  };
}

/** Slot labels: "low · α=0", "α=1.5 (generated)", "high · α=1". */
export function slotLabel(role, alpha) {
  if (role === 'low') return 'low · α=0';
  if (role === 'high') return 'high · α=1';
  return `α=${formatAlpha(alpha)} (generated)`;
}

/**
 * The legend's description line of a take: performer, content, then named fields
 * ("style: …", "intensity: low"). A generated take with an α in its provenance is described
 * by that α ("α=2 (generated)"), not by its intensity field, which the generator fills with a
 * default ("neutral" for an extrapolation past "high" would mislead).
 */
export function takeFacts(take = {}) {
  const has = (v) => v !== undefined && v !== null && v !== '';
  const alpha = take.provenance && typeof take.provenance === 'object' ? take.provenance.alpha : undefined;
  const generatedAlpha = take.source === 'generated' && has(alpha) && Number.isFinite(Number(alpha));
  return [
    has(take.performer) ? String(take.performer) : null,
    has(take.content) ? String(take.content) : null,
    has(take.style) ? `style: ${take.style}` : null,
    generatedAlpha ? slotLabel('generated', Number(alpha)) : has(take.intensity) ? `intensity: ${take.intensity}` : null,
  ]
    .filter(Boolean)
    .join(' · ');
}
