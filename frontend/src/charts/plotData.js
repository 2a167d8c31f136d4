/**
 * Plot data as served by GET /api/jobs/{id}/plots/, normalised for drawing, plus the
 * scale maths (nice ticks, tick labels) and colour maps. Pure functions, no DOM.
 *
 * Plot: {id, title, kind: line|scatter|bar|heatmap, x_label, y_label,
 *        series: [{name, x: [], y: [], band?: {lower: [], upper: []}, color?}],
 *        z?: [[]] (heatmap rows, top to bottom), x_ticks?: [str], y_ticks?: [str], note?}
 */

export const KINDS = ['line', 'scatter', 'bar', 'heatmap'];

/**
 * Ten distinct hues after Tableau-10, each darkened where needed so a 1.75 px line has at
 * least 3:1 contrast on the white plot area (WCAG non-text contrast); Tableau's yellow,
 * pink, light teal and grey did not.
 */
export const SERIES_COLORS = ['#4e79a7', '#d9711c', '#2f8f89', '#c2407a', '#4f9a45', '#7b5ea7', '#a6800f', '#d6493f', '#8c6d5c', '#6e6e6e'];

/** Lines and points need this contrast ratio against the white plot background. */
export const MIN_CONTRAST = 3;

const num = (v) => (v === null || v === undefined || v === '' || typeof v === 'boolean' ? NaN : Number(v));

function toNumbers(list) {
  return Array.isArray(list) ? list.map(num) : [];
}

function extentOf(values, into = [Infinity, -Infinity]) {
  for (const v of values) {
    if (!Number.isFinite(v)) continue;
    if (v < into[0]) into[0] = v;
    if (v > into[1]) into[1] = v;
  }
  return into;
}

/** Widen an empty or zero-width [lo, hi] so a scale can be built on it. */
export function safeDomain([lo, hi]) {
  if (!(hi >= lo)) return [0, 1];
  if (hi === lo) {
    const d = Math.abs(lo) * 0.1 || 1;
    return [lo - d, hi + d];
  }
  return [lo, hi];
}

/** Closest 1-2-2.5-5 step giving about `count` intervals over [lo, hi]. */
export function niceStep(lo, hi, count = 5) {
  const span = Math.abs(hi - lo);
  if (!(span > 0) || !Number.isFinite(span)) return 1;
  const raw = span / Math.max(count, 1);
  const base = 10 ** Math.floor(Math.log10(raw));
  const m = raw / base;
  const pick = m < 1.5 ? 1 : m < 2.25 ? 2 : m < 3.5 ? 2.5 : m < 7.5 ? 5 : 10;
  return pick * base;
}

/** Round away binary noise: 0.30000000000000004 -> 0.3 (relative to the step). */
function clean(v, step) {
  const decimals = Math.max(0, -Math.floor(Math.log10(step)) + 2);
  return Number(v.toFixed(Math.min(decimals, 15)));
}

/**
 * Tick positions inside [lo, hi] at a nice step.
 * @returns {{step: number, ticks: number[]}}
 */
export function niceTicks(lo, hi, count = 5) {
  const [a, b] = safeDomain([lo, hi]);
  const step = niceStep(a, b, count);
  const ticks = [];
  const first = Math.ceil(a / step - 1e-9);
  const last = Math.floor(b / step + 1e-9);
  for (let i = first; i <= last && ticks.length < 1000; i += 1) ticks.push(clean(i * step, step));
  return { step, ticks };
}

/** [lo, hi] expanded outwards to whole steps, so the axis starts and ends on a tick. */
export function niceDomain(lo, hi, count = 5) {
  const [a, b] = safeDomain([lo, hi]);
  const step = niceStep(a, b, count);
  return [clean(Math.floor(a / step + 1e-9) * step, step), clean(Math.ceil(b / step - 1e-9) * step, step)];
}

/** Decimals needed to write multiples of `step` exactly: 0.25 -> 2, 2.5 -> 1, 5 -> 0. */
export function stepDecimals(step) {
  const a = Math.abs(step);
  if (!(a > 0) || !Number.isFinite(a)) return 0;
  for (let d = 0; d <= 10; d += 1) {
    const scaled = a * 10 ** d;
    if (Math.abs(scaled - Math.round(scaled)) < 1e-6 * Math.max(1, scaled)) return d;
  }
  return 10;
}

/**
 * A value to `digits` significant digits, for labels that have no common step (heatmap
 * cells): 0.0014 -> "0.0014", 0.02284 -> "0.023", 3.3e-4 -> "3.3e-4", 1234.5 -> "1,235".
 * Integers print whole; below 1e-3 (and from 1e6) the exponent form keeps it short.
 */
export function formatSignificant(v, digits = 2) {
  if (!Number.isFinite(v)) return '';
  if (v === 0) return '0';
  const a = Math.abs(v);
  const d = Math.min(Math.max(Math.round(digits), 1), 6);
  if (a >= 1e6 || a < 1e-3) return v.toExponential(d - 1).replace(/\.?0+e/, 'e').replace('e+', 'e');
  if (Number.isInteger(v) || a >= 10 ** d) return Math.round(v).toLocaleString('en-US');
  return String(Number(v.toPrecision(d)));
}

/** Tick label with as many decimals as the step needs; exponents for huge/tiny values. */
export function formatTick(v, step = 1) {
  if (!Number.isFinite(v)) return '';
  if (Math.abs(v) < Math.abs(step) * 1e-9) return '0';
  const a = Math.abs(v);
  if (a >= 1e6 || (step < 1e-4 && a < 1e-3)) return v.toExponential(Math.max(0, Math.min(3, stepDecimals(step / 10 ** Math.floor(Math.log10(a))))));
  const decimals = Math.min(8, stepDecimals(step));
  const s = v.toFixed(decimals);
  return a >= 1e4 ? Number(s).toLocaleString('en-US', { minimumFractionDigits: decimals, maximumFractionDigits: decimals }) : s;
}

// Viridis, 9 stops (matplotlib's map sampled evenly): perceptually uniform, prints in grey.
const VIRIDIS = ['#440154', '#472d7b', '#3b528b', '#2c728e', '#21918c', '#28ae80', '#5ec962', '#addc30', '#fde725'];

function hexToRgb(h) {
  return [1, 3, 5].map((i) => parseInt(h.slice(i, i + 2), 16));
}

/** t in [0, 1] (clamped) -> '#rrggbb' on viridis. */
export function viridis(t) {
  const x = Math.min(Math.max(Number.isFinite(t) ? t : 0, 0), 1) * (VIRIDIS.length - 1);
  const i = Math.min(Math.floor(x), VIRIDIS.length - 2);
  const f = x - i;
  const a = hexToRgb(VIRIDIS[i]);
  const b = hexToRgb(VIRIDIS[i + 1]);
  return `#${a.map((c, k) => Math.round(c + (b[k] - c) * f).toString(16).padStart(2, '0')).join('')}`;
}

/** '#rgb' / '#rrggbb' -> [r, g, b] (0..255), or null for anything else (named colours...). */
function parseHex(color) {
  const m = /^#([0-9a-f]{3}|[0-9a-f]{6})$/i.exec(String(color ?? '').trim());
  if (!m) return null;
  const h = m[1].length === 3 ? [...m[1]].map((c) => c + c).join('') : m[1];
  return [0, 2, 4].map((i) => parseInt(h.slice(i, i + 2), 16));
}

const toHex = (rgb) => `#${rgb.map((c) => Math.round(Math.min(Math.max(c, 0), 255)).toString(16).padStart(2, '0')).join('')}`;

/** WCAG contrast ratio of a colour against white (1 .. 21), or null if it cannot be read. */
export function contrastOnWhite(color) {
  const rgb = parseHex(color);
  return rgb ? 1.05 / (luminance(toHex(rgb)) + 0.05) : null;
}

/**
 * The colour darkened (same hue, mixed towards black) just enough to reach `min` contrast
 * on white; colours that already do, or that are not hex, come back unchanged.
 */
export function readableOnWhite(color, min = MIN_CONTRAST) {
  const rgb = parseHex(color);
  if (!rgb || contrastOnWhite(color) >= min) return color;
  for (let k = 0.97; k > 0; k -= 0.03) {
    const c = toHex(rgb.map((v) => v * k));
    if (contrastOnWhite(c) >= min) return c;
  }
  return '#000000';
}

function colorDistance(a, b) {
  const x = parseHex(a);
  const y = parseHex(b);
  if (!x || !y) return a === b ? 0 : Infinity;
  return Math.hypot(x[0] - y[0], x[1] - y[1], x[2] - y[2]);
}

/**
 * Series colours for lines/points on white: each readable (see readableOnWhite); a colour
 * that darkening made hard to tell from an earlier series' (when the given colours differed)
 * is replaced by the palette colour farthest from those in use. Equal given colours stay
 * equal: a plot may colour by class on purpose.
 * @param {string[]} given the series' colours in order
 */
export function readableSeriesColors(given) {
  const out = given.map((g) => (contrastOnWhite(g) === null || contrastOnWhite(g) >= MIN_CONTRAST ? g : null));
  const done = new Map();
  given.forEach((g, i) => {
    if (out[i] !== null) return;
    if (done.has(g)) {
      out[i] = done.get(g);
      return;
    }
    let c = readableOnWhite(g);
    const others = out.filter((o, j) => o !== null && given[j] !== g);
    if (others.some((o) => colorDistance(o, c) < 56)) {
      let best = -1;
      for (const p of SERIES_COLORS) {
        const d = Math.min(...out.filter((o) => o !== null).map((u) => colorDistance(u, p)));
        if (d > best) {
          best = d;
          c = p;
        }
      }
    }
    out[i] = c;
    done.set(g, c);
  });
  return out;
}

/**
 * An axis title as at most `maxLines` lines of about `maxWidth` px (11-12 px system font):
 * broken after spaces, "_", "-", "/" or "·" (take names have few spaces); what still does
 * not fit loses its middle to "…" so the start and the unit at the end both stay.
 */
export function labelLines(text, maxWidth, { size = 12, maxLines = 2 } = {}) {
  const s = String(text ?? '').replace(/\s+/g, ' ').trim();
  if (!s) return [];
  const cw = size * 0.56;
  const fits = (t) => t.length * cw <= maxWidth;
  const maxChars = Math.max(4, Math.floor(maxWidth / cw));
  const squeeze = (t) => {
    if (t.length <= maxChars) return t;
    const head = Math.ceil((maxChars - 1) / 2);
    return `${t.slice(0, head).trimEnd()}…${t.slice(t.length - (maxChars - 1 - head)).trimStart()}`;
  };
  if (fits(s)) return [s];
  const tokens = s.match(/[^\s_\-/·]+[\s_\-/·]*|[\s_\-/·]+/g) ?? [s];
  // Lines keep their separators ("hands_"), so the rest of an overlong label rejoins as it was.
  const lines = [];
  let cur = '';
  for (const tok of tokens) {
    if (cur.trim() && !fits((cur + tok).trimEnd())) {
      lines.push(cur);
      cur = tok;
    } else cur += tok;
  }
  if (cur.trim()) lines.push(cur);
  const n = Math.max(1, maxLines);
  const kept = lines.length > n ? [...lines.slice(0, n - 1), lines.slice(n - 1).join('')] : lines;
  return kept.map((l) => squeeze(l.trim()));
}

/** Relative luminance of '#rrggbb' (0 dark .. 1 light), to pick readable text on a cell. */
export function luminance(hex) {
  const [r, g, b] = hexToRgb(hex).map((c) => {
    const s = c / 255;
    return s <= 0.03928 ? s / 12.92 : ((s + 0.055) / 1.055) ** 2.4;
  });
  return 0.2126 * r + 0.7152 * g + 0.0722 * b;
}

/**
 * Validate and normalise one plot. Never throws: problems become `warnings` and the plot
 * is drawn with what is usable (non-numeric samples become gaps, lengths are truncated
 * to the shortest of x / y / band).
 */
export function normalisePlot(raw, index = 0) {
  const p = raw && typeof raw === 'object' ? raw : {};
  const warnings = [];
  let kind = String(p.kind || '').toLowerCase();
  if (!KINDS.includes(kind)) {
    warnings.push(`unknown kind ${JSON.stringify(p.kind)}, drawn as a line plot`);
    kind = 'line';
  }
  const xTicks = Array.isArray(p.x_ticks) ? p.x_ticks.map(String) : null;
  const yTicks = Array.isArray(p.y_ticks) ? p.y_ticks.map(String) : null;
  const out = {
    id: String(p.id ?? `plot-${index + 1}`),
    title: String(p.title || p.id || `Plot ${index + 1}`),
    kind,
    xLabel: String(p.x_label ?? ''),
    yLabel: String(p.y_label ?? ''),
    note: p.note ? String(p.note) : '',
    xTicks,
    yTicks,
    series: [],
    z: null,
    zDomain: [0, 1],
    xDomain: [0, 1],
    yDomain: [0, 1],
    categories: null,
    warnings,
    empty: true,
  };

  if (kind === 'heatmap') {
    const rows = Array.isArray(p.z) ? p.z.filter(Array.isArray) : [];
    const cols = rows.reduce((m, r) => Math.max(m, r.length), 0);
    out.z = rows.map((r) => Array.from({ length: cols }, (_, j) => num(r[j])));
    const [lo, hi] = out.z.reduce((e, r) => extentOf(r, e), [Infinity, -Infinity]);
    out.zDomain = hi >= lo ? (hi === lo ? [Math.min(lo, 0), Math.max(hi, 0) || 1] : [lo, hi]) : [0, 1];
    out.xDomain = [-0.5, cols - 0.5];
    out.yDomain = [-0.5, rows.length - 0.5];
    out.empty = rows.length === 0 || cols === 0;
    if (xTicks && xTicks.length !== cols) warnings.push(`${xTicks.length} x ticks for ${cols} columns`);
    if (yTicks && yTicks.length !== rows.length) warnings.push(`${yTicks.length} y ticks for ${rows.length} rows`);
    return out;
  }

  const list = Array.isArray(p.series) ? p.series : [];
  list.forEach((s, i) => {
    if (!s || typeof s !== 'object') return;
    let y = toNumbers(s.y);
    let x = Array.isArray(s.x) && s.x.length ? toNumbers(s.x) : y.map((_, k) => k);
    let lower = s.band ? toNumbers(s.band.lower) : null;
    let upper = s.band ? toNumbers(s.band.upper) : null;
    const lengths = [x.length, y.length, ...(lower ? [lower.length, upper.length] : [])];
    const n = Math.min(...lengths);
    if (lengths.some((l) => l !== n)) warnings.push(`series ${JSON.stringify(s.name ?? i)}: lengths ${lengths.join('/')} differ, using ${n}`);
    x = x.slice(0, n);
    y = y.slice(0, n);
    if (lower) {
      lower = lower.slice(0, n);
      upper = upper.slice(0, n);
    }
    out.series.push({
      name: s.name === undefined || s.name === null ? '' : String(s.name),
      color: typeof s.color === 'string' && s.color ? s.color : SERIES_COLORS[out.series.length % SERIES_COLORS.length],
      x,
      y,
      band: lower ? { lower, upper } : null,
      // Optional styling: a dash pattern ("5 4") and a marker at every sample.
      dash: typeof s.dash === 'string' && /^[0-9.\s]+$/.test(s.dash) ? s.dash : null,
      markers: Boolean(s.markers),
      n,
    });
  });

  if (kind === 'line' || kind === 'scatter') {
    // Thin lines and small points must stand out on white, whatever colours the data chose.
    const colors = readableSeriesColors(out.series.map((s) => s.color));
    out.series.forEach((s, i) => {
      s.color = colors[i];
    });
  }

  const xe = [Infinity, -Infinity];
  const ye = [Infinity, -Infinity];
  for (const s of out.series) {
    for (let k = 0; k < s.n; k += 1) {
      if (!Number.isFinite(s.x[k])) continue;
      const vals = s.band ? [s.y[k], s.band.lower[k], s.band.upper[k]] : [s.y[k]];
      if (vals.some(Number.isFinite)) {
        extentOf([s.x[k]], xe);
        extentOf(vals, ye);
      }
    }
  }
  out.empty = !(xe[1] >= xe[0]);

  if (kind === 'bar') {
    // Categories: x_ticks name positions 0..n-1; otherwise the distinct x values in order.
    let values;
    if (xTicks) values = xTicks.map((_, i) => i);
    else values = [...new Set(out.series.flatMap((s) => s.x.filter(Number.isFinite)))].sort((a, b) => a - b);
    out.categories = values.map((v) => ({ value: v, label: xTicks ? xTicks[v] : formatTick(v, minGap(values)) }));
    out.xDomain = [-0.5, values.length - 0.5];
    extentOf([0], ye);
    // stacked: one bar per category, series piled up (positive parts up, negative down).
    out.stacked = Boolean(p.stacked);
    if (out.stacked) {
      const index = new Map(values.map((v, i) => [v, i]));
      const up = values.map(() => 0);
      const down = values.map(() => 0);
      for (const s of out.series) {
        for (let k = 0; k < s.n; k += 1) {
          const ci = index.get(xTicks ? Math.round(s.x[k]) : s.x[k]);
          if (ci === undefined || !Number.isFinite(s.y[k])) continue;
          if (s.y[k] >= 0) up[ci] += s.y[k];
          else down[ci] += s.y[k];
        }
      }
      extentOf([...up, ...down], ye);
    }
    // A y_range widens the axis to at least that range (bars never clip).
    if (Array.isArray(p.y_range)) extentOf(p.y_range.map(Number).filter(Number.isFinite), ye);
    const [lo, hi] = safeDomain(ye);
    out.yDomain = niceDomain(lo, hi);
    out.empty = values.length === 0 || out.series.length === 0;
    return out;
  }

  if (kind === 'scatter') {
    const [x0, x1] = safeDomain(xe);
    const [y0, y1] = safeDomain(ye);
    const px = (x1 - x0) * 0.05;
    const py = (y1 - y0) * 0.05;
    out.xDomain = [x0 - px, x1 + px];
    out.yDomain = [y0 - py, y1 + py];
    return out;
  }

  // line: x exactly spans the data; y expands to nice ticks (or the fixed y_range).
  // A reference value (ref_y, or a classifier's `threshold`) is drawn as a horizontal rule,
  // so the axis reaches it too.
  const ref = [p.ref_y, p.threshold].find((v) => v !== null && v !== undefined && v !== '' && typeof v !== 'boolean' && Number.isFinite(Number(v)));
  if (ref !== undefined) {
    out.refY = Number(ref);
    const label = p.ref_label ?? (ref === p.threshold ? `threshold ${formatSignificant(out.refY, 3)}` : '');
    if (label) out.refLabel = String(label);
    if (!out.empty) extentOf([out.refY], ye);
  }
  out.xDomain = safeDomain(xe);
  const [y0, y1] = safeDomain(ye);
  out.yDomain = niceDomain(y0, y1);
  const range = Array.isArray(p.y_range) ? p.y_range.map(Number) : null;
  if (range && range.length === 2 && range.every(Number.isFinite) && range[1] > range[0]) out.yDomain = range;
  return out;
}

function minGap(sorted) {
  let gap = Infinity;
  for (let i = 1; i < sorted.length; i += 1) gap = Math.min(gap, sorted[i] - sorted[i - 1]);
  return Number.isFinite(gap) && gap > 0 ? gap : 1;
}

/** Indices of runs of finite samples (gaps split lines and bands). */
export function finiteRuns(n, ok) {
  const runs = [];
  let start = -1;
  for (let i = 0; i <= n; i += 1) {
    const good = i < n && ok(i);
    if (good && start < 0) start = i;
    if (!good && start >= 0) {
      runs.push([start, i - 1]);
      start = -1;
    }
  }
  return runs;
}
