/** Small DOM-free formatting helpers shared by the pages. */

/** 83.4 -> "1:23.4"; 3723 -> "1:02:03.0" */
export function formatClock(seconds, decimals = 1) {
  // Rounded to the shown precision before splitting into h/m/s: 59.99994 s (frame 1800 at
  // 30.00003 fps) must read 1:00.0, not 0:60.0.
  const scale = 10 ** Math.max(0, decimals);
  const s = Math.round(Math.max(0, Number(seconds) || 0) * scale) / scale;
  const h = Math.floor(s / 3600);
  const m = Math.floor((s % 3600) / 60);
  const rest = s - h * 3600 - m * 60;
  const width = decimals > 0 ? 3 + decimals : 2;
  const sec = rest.toFixed(decimals).padStart(width, '0');
  return h > 0 ? `${h}:${String(m).padStart(2, '0')}:${sec}` : `${m}:${sec}`;
}

export function formatFps(fps) {
  const n = Number(fps);
  if (!Number.isFinite(n)) return '—';
  return Number.isInteger(n) ? String(n) : n.toFixed(2).replace(/0+$/, '').replace(/\.$/, '');
}

export function formatCount(n) {
  return Number.isFinite(Number(n)) ? Number(n).toLocaleString('en-US') : '—';
}

/** Badge text for a take's source, or '' for captured data (the normal case). */
export function sourceBadge(source) {
  const s = String(source || '').toLowerCase();
  return s && s !== 'captured' ? s : '';
}

/** "1,2, 3,,x" -> ["1","2","3"]: ids in order, de-duplicated, junk dropped. */
export function parseIdList(text) {
  const out = [];
  for (const part of String(text || '').split(',')) {
    const id = part.trim();
    if (/^[A-Za-z0-9_-]+$/.test(id) && !out.includes(id)) out.push(id);
  }
  return out;
}

export function viewerUrl(ids) {
  return `/viewer/?takes=${ids.map((id) => encodeURIComponent(id)).join(',')}`;
}

// ---- result tables: numbers rounded to what they mean --------------------------------

/** Decimals that show steps of `resolution` (0.001 -> 3, 0.5 -> 1, 10 -> 0). */
export function decimalsFor(resolution) {
  const r = Math.abs(Number(resolution));
  if (!Number.isFinite(r) || r <= 0) return 4;
  return Math.max(0, Math.min(12, Math.ceil(-Math.log10(r) - 1e-9)));
}

/**
 * A value of a quantity shown to `resolution` (its display precision), with an optional
 * unit: a value below half the resolution is 0 (never 6.4e-15), never an exponent.
 */
export function formatFixed(value, resolution, unit = '') {
  const v = Number(value);
  if (value === null || value === undefined || !Number.isFinite(v)) return '—';
  const d = decimalsFor(resolution);
  let text = Math.abs(v) < Math.abs(resolution) / 2 ? (0).toFixed(d) : v.toFixed(d);
  if (/^-0(\.0*)?$/.test(text)) text = text.slice(1);
  return `${text}${unit}`;
}

/** [min, max] as "0.950 – 1.050" (with the unit on both ends, e.g. "0.0° – 12.3°"). */
export function formatRange(pair, resolution, unit = '') {
  if (!Array.isArray(pair) || pair.length !== 2) return '—';
  return `${formatFixed(pair[0], resolution, unit)} – ${formatFixed(pair[1], resolution, unit)}`;
}

/**
 * How many times wider a range became ("2.76×"), or '—' when the input's range is below the
 * quantity's resolution: a rigid segment's 3e-6 range has no width to widen, and dividing by
 * it only prints noise.
 */
export function formatGain(gain, inputWidth, resolution) {
  const g = Number(gain);
  if (gain === null || gain === undefined || !Number.isFinite(g)) return '—';
  if (!(Math.abs(Number(inputWidth)) >= Math.abs(resolution))) return '—';
  return `${formatFixed(g, 0.01)}×`;
}

/**
 * One formatter for a column (or a matrix) of numbers, so the column reads at one precision:
 * the largest magnitude keeps `digits` significant digits (less the trailing zeros all values
 * share), every value gets the same decimals, and a value that rounds to 0 at that precision is "0" (no 1e-15 noise beside
 * 0.5). Integer columns keep their integers; a column whose largest value is itself tiny
 * (< 1e-6) or huge (>= 1e9) is written with exponents, all alike.
 */
export function columnFormat(values, digits = 4) {
  const finite = (Array.isArray(values) ? values : []).map(Number).filter((v) => Number.isFinite(v));
  const max = finite.length ? Math.max(...finite.map(Math.abs)) : 0;
  if (finite.every((v) => Number.isInteger(v)) && max < 1e15) return (v) => (Number.isFinite(Number(v)) && v !== null ? Number(v).toLocaleString('en-US') : '—');
  if (max === 0) return (v) => (Number.isFinite(Number(v)) && v !== null ? '0' : '—');
  const exponent = Math.floor(Math.log10(max));
  if (max < 1e-6 || max >= 1e9) {
    return (v) => {
      const x = Number(v);
      if (v === null || !Number.isFinite(x)) return '—';
      return Math.abs(x) < max * 1e-9 ? '0' : x.toExponential(Math.max(0, digits - 1));
    };
  }
  let decimals = Math.max(0, Math.min(10, digits - 1 - exponent));
  // Drop decimals every value leaves at zero (alphas -1.25 and 2 read -1.25 and 2.00).
  while (decimals > 0 && finite.every((v) => Math.abs(v) < 10 ** -decimals / 2 || v.toFixed(decimals).endsWith('0'))) decimals -= 1;
  return (v) => formatFixed(v, 10 ** -decimals).replace(/^(-?)0\.0+$/, '0');
}

/**
 * Result keys that only repeat the job's own parameters (same name, same value): the page
 * shows the params in their own block, so the result leaves them out.
 */
export function repeatedParamKeys(result, params) {
  if (!result || typeof result !== 'object' || !params || typeof params !== 'object') return [];
  const same = (a, b) => JSON.stringify(a) === JSON.stringify(b);
  return Object.keys(result).filter((k) => Object.prototype.hasOwnProperty.call(params, k) && same(result[k], params[k]));
}
