/**
 * The viewer page's "Effort knobs" panel: four sliders (-2..2, step 0.1) with the pole names at
 * their ends, a numeric readout, the model's predicted before/after per factor, region and feet,
 * Reset and Create take. Built once (buildEffortPanel), redrawn from effortPanelView /
 * effortJobView (renderEffortPanel); input goes back to the page through `handlers`.
 */
import { el, setChildren } from './dom.js';
import { BODY_REGIONS, FACTORS } from './effort.js';
import { KNOB, knobPoles } from './effortKnobs.js';

const TICKS = [-2, -1, 0, 1, 2];

/**
 * @param {HTMLElement} root the panel element (empty)
 * @param {{knob: (factor, value, {commit}) => void, reset: () => void, create: () => void,
 *          region: (key) => void, feet: (mode) => void}} handlers
 * @returns {object} refs for renderEffortPanel
 */
export function buildEffortPanel(root, handlers, { takeLabel = '' } = {}) {
  const refs = { root, knobs: {} };
  const knobRows = FACTORS.map((f) => {
    const p = knobPoles(f.key);
    const input = el('input', {
      type: 'range',
      class: 'effort-knob',
      id: `ek-${f.key}`,
      min: String(KNOB.min),
      max: String(KNOB.max),
      step: String(KNOB.step),
      value: '0',
      dataset: { factor: f.key },
      'aria-label': `${p.label}: ${p.left} (−2) to ${p.right} (+2), 0 unchanged`,
    });
    input.addEventListener('input', () => handlers.knob(f.key, Number(input.value), { commit: false }));
    input.addEventListener('change', () => handlers.knob(f.key, Number(input.value), { commit: true }));
    // Double-click puts one knob back to 0, like the annotation sliders.
    input.addEventListener('dblclick', () => handlers.knob(f.key, 0, { commit: true }));
    const value = el('output', { class: 'ek-value', id: `ek-value-${f.key}`, for: `ek-${f.key}`, text: '0' });
    const readout = el('span', { class: 'ek-readout', id: `ek-readout-${f.key}`, text: 'unchanged' });
    const predicted = el('div', { class: 'ek-predicted', id: `ek-pred-${f.key}`, text: 'model: —' });
    const scale = el(
      'div',
      { class: 'ek-scale', 'aria-hidden': 'true' },
      TICKS.map((t) => el('span', { class: `ek-tick${t === 0 ? ' ek-tick-zero' : ''}`, style: `left:${((t - KNOB.min) / (KNOB.max - KNOB.min)) * 100}%`, text: t > 0 ? `+${t}` : String(t) })),
    );
    const row = el(
      'div',
      { class: 'ek-knob', dataset: { factor: f.key } },
      el('div', { class: 'ek-knob-head' }, el('label', { class: 'ek-name', for: `ek-${f.key}`, text: p.label }), value, readout),
      el(
        'div',
        { class: 'ek-track' },
        el('span', { class: 'ek-pole ek-pole-left', id: `ek-left-${f.key}`, text: p.left }),
        el('div', { class: 'ek-slider' }, input, scale),
        el('span', { class: 'ek-pole ek-pole-right', id: `ek-right-${f.key}`, text: p.right }),
      ),
      predicted,
    );
    refs.knobs[f.key] = { input, value, readout, predicted, row };
    return row;
  });

  refs.badge = el('span', { class: 'badge badge-preview', id: 'ek-badge', text: 'preview', hidden: true });
  refs.status = el('div', { class: 'ek-status', id: 'ek-status', role: 'status', 'aria-live': 'polite' });
  refs.summaryText = el('div', { class: 'ek-summary-text', id: 'ek-summary' });
  refs.summaryHead = el('summary', { text: 'edit' });
  refs.summary = el('details', { class: 'ek-summary', id: 'ek-summary-box' }, refs.summaryHead, refs.summaryText);
  refs.region = el(
    'select',
    { id: 'ek-region', 'aria-label': 'Body region the edit acts on', onchange: (e) => handlers.region(e.target.value) },
    BODY_REGIONS.map((r) => el('option', { value: r.key, text: r.label })),
  );
  refs.feet = el(
    'select',
    { id: 'ek-feet', 'aria-label': 'Feet of the created take', onchange: (e) => handlers.feet(e.target.value) },
    el('option', { value: 'contact', text: 'planted feet stay planted' }),
    el('option', { value: 'free', text: 'free (no contact fix)' }),
  );
  refs.reset = el('button', { type: 'button', class: 'btn', id: 'ek-reset', title: 'All knobs back to 0 (the take itself)', text: 'Reset', onclick: () => handlers.reset() });
  refs.create = el('button', { type: 'button', class: 'btn btn-primary', id: 'ek-create', text: 'Create take', onclick: () => handlers.create() });
  refs.job = el('div', { class: 'ek-job', id: 'ek-job', role: 'status', 'aria-live': 'polite', hidden: true });

  setChildren(
    root,
    el('div', { class: 'ek-head' }, el('h2', { id: 'ek-title', text: 'Effort knobs' }), refs.badge),
    el('div', { class: 'ek-take muted', id: 'ek-take', text: takeLabel }),
    el('p', { class: 'ek-hint muted', title: 'One knob unit moves the factor by half a standard deviation of that factor over the model’s reference takes; |v| > 1 extrapolates.', text: '0 = unchanged · 1 = ½ s.d. of the factor · beyond ±1 extrapolates' }),
    knobRows,
    refs.status,
    refs.summary,
    el('div', { class: 'ek-options' }, el('label', { class: 'field' }, el('span', { class: 'field-label', text: 'Region' }), refs.region), el('label', { class: 'field' }, el('span', { class: 'field-label', text: 'Feet' }), refs.feet)),
    el('div', { class: 'ek-actions' }, refs.reset, refs.create),
    refs.job,
  );
  root.hidden = false;
  return refs;
}

/** Redraw the panel: `view` from effortPanelView, `job` from effortJobView. */
export function renderEffortPanel(refs, view, job, { region, feet } = {}) {
  for (const k of view.knobs) {
    const r = refs.knobs[k.key];
    // While the user drags, the thumb is theirs; a reset or a URL value moves it.
    if (Number(r.input.value) !== k.value) r.input.value = String(k.value);
    r.input.style.setProperty('--pct', `${k.pct}%`);
    r.input.setAttribute('aria-valuetext', `${k.valueText} · ${k.readout}`);
    r.value.textContent = k.valueText;
    r.readout.textContent = k.readout;
    r.row.classList.toggle('is-turned', k.value !== 0);
    r.row.classList.toggle('is-extrapolated', k.extrapolated);
    r.predicted.textContent = k.predicted;
  }
  refs.badge.hidden = !view.badge;
  refs.status.textContent = view.status.text;
  refs.status.dataset.kind = view.status.kind;
  refs.summaryText.textContent = view.summary;
  refs.summaryHead.textContent = `edit (${view.summaryCount} value${view.summaryCount === 1 ? '' : 's'})`;
  refs.summary.hidden = !view.summary;
  refs.reset.disabled = !view.canReset;
  refs.create.disabled = !view.canCreate;
  refs.create.title = view.createTitle;
  if (region !== undefined) refs.region.value = region;
  if (feet !== undefined) refs.feet.value = feet;

  const changed = refs.job.dataset.kind !== job.kind;
  refs.job.hidden = job.kind === 'none';
  refs.job.dataset.kind = job.kind;
  setChildren(
    refs.job,
    job.progress !== null ? el('div', { class: `ek-progress ek-progress-${job.kind}` }, el('div', { class: 'ek-progress-fill', style: `width:${(job.progress * 100).toFixed(1)}%` })) : null,
    el('div', { class: 'ek-job-text', id: 'ek-job-text', text: job.text }),
    job.jobUrl ? el('a', { class: 'ek-job-link', id: 'ek-job-link', href: job.jobUrl, text: 'job page' }) : null,
  );
  // The panel scrolls on short screens: a new job state is brought into view.
  if (changed && job.kind !== 'none') refs.job.scrollIntoView?.({ block: 'nearest' });
}
