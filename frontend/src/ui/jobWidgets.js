import { el } from './dom.js';
import { formatProgress } from './jobs.js';

/** Small DOM pieces shared by the job pages. */

export function stateBadge(state) {
  const s = String(state || 'unknown');
  return el('span', { class: `state state-${s}`, dataset: { state: s }, text: s });
}

/** Progress bar; finished jobs show full except failed/cancelled ones (where they stopped). */
export function progressBar(job) {
  const p = job.state === 'succeeded' ? 1 : Math.min(Math.max(Number(job.progress) || 0, 0), 1);
  return el(
    'div',
    { class: `progress progress-${job.state}`, role: 'progressbar', 'aria-valuemin': '0', 'aria-valuemax': '100', 'aria-valuenow': String(Math.round(p * 100)), 'aria-label': `Progress ${formatProgress(p)}` },
    el('div', { class: 'progress-fill', style: `width:${(p * 100).toFixed(1)}%` }),
  );
}
