import { SERIES_COLORS } from '../charts/plotData.js';

/**
 * Survey analysis shaping without the DOM: the API's rates, psychometric fits and
 * Bradley-Terry strengths -> Plot objects for src/charts (see README "Plots").
 */

export const CONTROL_COLORS = { high: '#e15759', low: '#4e79a7', both: '#59a14f' };

export function logistic(x, intercept, slope) {
  return 1 / (1 + Math.exp(-(intercept + slope * x)));
}

function fitFor(psychometric, control) {
  const fit = psychometric && typeof psychometric === 'object' ? psychometric[control] : null;
  return fit && Number.isFinite(Number(fit.intercept)) && Number.isFinite(Number(fit.slope)) ? fit : null;
}

/** Rates grouped into one series per (factor, pole, control), alphas ascending. */
export function rateGroups(rates = []) {
  const groups = new Map();
  for (const r of rates) {
    const key = `${r.factor}|${r.pole}|${r.control}`;
    if (!groups.has(key)) groups.set(key, { factor: r.factor, pole: r.pole, control: r.control, rows: [] });
    groups.get(key).rows.push(r);
  }
  for (const g of groups.values()) g.rows.sort((a, b) => Number(a.alpha) - Number(b.alpha));
  return [...groups.values()];
}

/**
 * Line plot: choice rate of the generated motion vs α, one series per control with the
 * 95 % CI as a band and markers, plus the fitted logistic curve (dashed) per control.
 */
export function ratePlot(rates = [], psychometric = null) {
  const groups = rateGroups(rates);
  const combos = new Set(groups.map((g) => `${g.factor}|${g.pole}`));
  const series = [];
  const alphas = rates.map((r) => Number(r.alpha)).filter(Number.isFinite);
  const unconverged = [];
  groups.forEach((g, i) => {
    const color = combos.size === 1 ? (CONTROL_COLORS[g.control] ?? SERIES_COLORS[i % SERIES_COLORS.length]) : SERIES_COLORS[i % SERIES_COLORS.length];
    const prefix = combos.size > 1 ? `${g.factor} ${g.pole} · ` : '';
    series.push({
      name: `${prefix}${g.control} control`,
      x: g.rows.map((r) => Number(r.alpha)),
      y: g.rows.map((r) => (r.rate === null || r.rate === undefined ? NaN : Number(r.rate))),
      band: {
        lower: g.rows.map((r) => Number(r.ci95?.[0] ?? NaN)),
        upper: g.rows.map((r) => Number(r.ci95?.[1] ?? NaN)),
      },
      color,
      markers: true,
    });
  });
  if (alphas.length) {
    const lo = Math.min(...alphas);
    const hi = Math.max(...alphas);
    const n = 60;
    const xs = Array.from({ length: n + 1 }, (_, k) => lo + ((hi - lo) * k) / n);
    for (const control of ['high', 'low', 'both']) {
      const fit = fitFor(psychometric, control);
      if (!fit) continue;
      // A fit that did not converge (separated answers: every choice one way on one side of
      // some alpha) has no meaningful curve; drawing its step would read as a sharp threshold.
      if (fit.converged === false) {
        unconverged.push(control);
        continue;
      }
      series.push({
        name: `logistic fit · ${control}`,
        x: xs,
        y: xs.map((x) => logistic(x, Number(fit.intercept), Number(fit.slope))),
        color: CONTROL_COLORS[control],
        dash: '5 4',
      });
    }
  }
  return {
    id: 'choice-rate',
    title: 'Generated motion chosen vs α',
    kind: 'line',
    x_label: 'α (interpolation factor)',
    y_label: 'rate chose generated',
    y_range: [0, 1],
    ref_y: 0.5,
    series,
    note:
      'Markers: observed rate among decided answers; band: 95 % CI; dashed: fitted logistic (psychometric) curve.' +
      (unconverged.length ? ` No curve for the ${unconverged.join(' and ')} control${unconverged.length > 1 ? 's' : ''}: the fit did not converge (the answers separate perfectly, so no slope can be estimated).` : ''),
  };
}

/** Bar plot of the Bradley-Terry strength per α (keys are α as strings). */
export function bradleyTerryPlot(bt) {
  const entries = Object.entries(bt && typeof bt === 'object' ? bt : {})
    .map(([a, s]) => [Number(a), Number(s)])
    .filter(([a, s]) => Number.isFinite(a) && Number.isFinite(s))
    .sort((p, q) => p[0] - q[0]);
  return {
    id: 'bradley-terry',
    title: 'Bradley-Terry strength per α',
    kind: 'bar',
    x_label: 'α',
    y_label: 'strength (log scale)',
    x_ticks: entries.map(([a]) => (Number.isInteger(a) ? String(a) : String(Math.round(a * 1000) / 1000))),
    series: [{ name: 'strength', x: entries.map((_, i) => i), y: entries.map(([, s]) => s), color: '#7c3aed' }],
    note: entries.length ? 'Higher = chosen more often as showing the quality, from all pairwise comparisons.' : '',
  };
}

/** Rows of the psychometric table, controls in a fixed order, missing fits flagged. */
export function psychometricRows(psychometric) {
  const p = psychometric && typeof psychometric === 'object' ? psychometric : {};
  return Object.keys(p)
    .sort((a, b) => ['high', 'low', 'both'].indexOf(a) - ['high', 'low', 'both'].indexOf(b))
    .map((control) => ({ control, fit: p[control] && typeof p[control] === 'object' ? p[control] : null }));
}

/** "0.032" / "<0.001" / "—" */
export function formatP(p) {
  const n = Number(p);
  if (p === null || p === undefined || !Number.isFinite(n)) return '—';
  if (n < 0.001) return '<0.001';
  return n.toFixed(3);
}

export function formatMaybe(v, digits = 3) {
  const n = Number(v);
  return v === null || v === undefined || !Number.isFinite(n) ? '—' : n.toFixed(digits);
}
