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

/** A number to `digits` places without "-0.00" noise; "—" for missing. */
export function formatFixed(v, digits = 2) {
  const n = Number(v);
  if (v === null || v === undefined || !Number.isFinite(n)) return '—';
  const text = n.toFixed(digits);
  return /^-0\.?0*$/.test(text) ? text.slice(1) : text;
}

/** "+0.12" / "−0.30" / "0.00": a shift, signed. */
export function formatShift(v, digits = 2) {
  const text = formatFixed(v, digits);
  if (text === '—' || Number(text) === 0) return text;
  return Number(text) > 0 ? `+${text}` : `−${text.slice(1)}`;
}

/** "[−0.41, 0.77]" for a 95 % interval, "—" when there is none. */
export function formatInterval(ci, digits = 2) {
  if (!Array.isArray(ci) || ci.length !== 2 || !ci.every((v) => v !== null && Number.isFinite(Number(v)))) return '—';
  return `[${formatShift(ci[0], digits).replace(/^\+/, '')}, ${formatShift(ci[1], digits).replace(/^\+/, '')}]`;
}

/** α as the tables write it: "2", "0.5", "−1". */
export function formatAlpha(a) {
  const n = Number(a);
  if (!Number.isFinite(n)) return '—';
  const text = String(Math.round(n * 1000) / 1000);
  return text.startsWith('-') ? `−${text.slice(1)}` : text;
}

/**
 * Rows of the strengths table from the API's `strengths` (Davidson fit): α ascending, each
 * with its strength, the interval drawn (the bootstrap over experts when there is one, else
 * the observed-information interval, `method` saying which) and its win / tie / loss counts.
 */
export function strengthRows(strengths) {
  const levels = Array.isArray(strengths?.levels) ? strengths.levels : [];
  return levels
    .filter((l) => Number.isFinite(Number(l.alpha)) && Number.isFinite(Number(l.strength)))
    .map((l) => {
      const boot = Array.isArray(l.ci95) ? l.ci95.map(Number) : null;
      const wald = Array.isArray(l.wald_ci95) ? l.wald_ci95.map(Number) : null;
      return {
        alpha: Number(l.alpha),
        strength: Number(l.strength),
        interval: boot ?? wald,
        method: boot ? 'bootstrap' : wald ? 'wald' : null,
        ci95: boot,
        wald_ci95: wald,
        wins: Number(l.wins) || 0,
        ties: Number(l.ties) || 0,
        losses: Number(l.losses) || 0,
      };
    })
    .sort((p, q) => p.alpha - q.alpha);
}

/** One scale for every interval bar of a table: [min, max] over strengths and bounds, 0 inside. */
export function intervalDomain(rows) {
  const values = [0];
  for (const r of rows) {
    values.push(r.strength);
    if (r.interval) values.push(...r.interval.filter(Number.isFinite));
  }
  let lo = Math.min(...values);
  let hi = Math.max(...values);
  if (hi - lo < 1e-9) {
    lo -= 1;
    hi += 1;
  }
  const pad = (hi - lo) * 0.04;
  return [lo - pad, hi + pad];
}

/**
 * Where an interval bar's parts go, in percent of its width: the interval (`left`, `width`),
 * the estimate (`mark`) and zero (`zero`), all clamped to [0, 100].
 */
export function intervalBar(point, interval, [lo, hi]) {
  const at = (v) => Math.min(100, Math.max(0, ((Number(v) - lo) / (hi - lo)) * 100));
  const bar = { mark: at(point), zero: at(0), left: null, width: null };
  if (Array.isArray(interval) && interval.every(Number.isFinite)) {
    bar.left = at(Math.min(...interval));
    bar.width = Math.max(at(Math.max(...interval)) - bar.left, 0.5);
  }
  return bar;
}

/** The tie parameter in words: for two equal levels, P(cannot tell) / P(either choice). */
export function tieSentence(strengths) {
  const nu = Number(strengths?.tie_parameter);
  if (!strengths || !Number.isFinite(nu)) return '';
  const ties = Number(strengths.ties) || 0;
  const n = Number(strengths.comparisons) || 0;
  if (ties === 0) return `No “cannot tell” answers among ${n} comparisons: ν = 0, plain Bradley-Terry.`;
  return `ν = ${formatFixed(nu, 2)}: between two equally strong α levels, “cannot tell” is ${formatFixed(nu, 2)}× as likely as either choice (${ties} of ${n} comparisons were ties).`;
}

const TREND_WORD = { increasing: 'rises', decreasing: 'falls', flat: 'flat' };

/**
 * Rows of the per-expert effect table (leave one expert out), experts whose removal changes
 * a conclusion first.
 */
export function expertEffectRows(effects) {
  const rows = Array.isArray(effects?.rows) ? effects.rows : [];
  const controls = [...new Set(rows.flatMap((r) => Object.keys(r.slopes ?? {})))].sort((a, b) => ['high', 'low'].indexOf(a) - ['high', 'low'].indexOf(b));
  return {
    controls,
    rows: [...rows]
      .sort((p, q) => Number(Boolean(q.flagged)) - Number(Boolean(p.flagged)) || String(p.expert).localeCompare(String(q.expert)))
      .map((r) => ({
        expert: String(r.expert),
        comparisons: Number(r.comparisons) || 0,
        shift: r.max_strength_shift === null || r.max_strength_shift === undefined ? '—' : `${formatFixed(r.max_strength_shift, 2)} at α ${formatAlpha(r.max_shift_alpha)}`,
        strongest: r.strongest_alpha === null || r.strongest_alpha === undefined ? '—' : formatAlpha(r.strongest_alpha),
        slopes: controls.map((c) => {
          const s = r.slopes?.[c];
          if (!s || s.slope === null || s.slope === undefined) return '—';
          const trend = TREND_WORD[s.trend] ? ` (${TREND_WORD[s.trend]})` : '';
          return `${formatShift(s.shift, 2)}${trend}`;
        }),
        flagged: Boolean(r.flagged),
        changes: Array.isArray(r.changes) && r.changes.length ? r.changes.join('; ') : 'none',
      })),
  };
}
