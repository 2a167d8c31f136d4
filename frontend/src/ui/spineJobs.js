/**
 * DOM-free shaping of the spine jobs' results for the job page: the learner comparison of
 * spine_train (train/test error, jitter, the selected learner) and its evaluation tables.
 */

export const SPINE_JOB_TYPES = ['spine_train', 'spine_reconstruct', 'spine_exaggerate'];

export const spineViewUrl = (take) => `/spine/${encodeURIComponent(take)}/`;

const num = (v) => (typeof v === 'number' && Number.isFinite(v) ? v : null);

/**
 * A learner's jitter as {column: number}: a bare number is one column (''), a mapping such
 * as {none, ukf, smoother} (per temporal filter) gives one column per key.
 */
function jitterCells(v) {
  if (num(v) !== null) return { '': v };
  const out = {};
  if (v && typeof v === 'object') for (const [k, x] of Object.entries(v)) if (num(x) !== null) out[k] = x;
  return out;
}

/**
 * One row per learner named in train_mse / test_mse / jitter, sorted by test error (then
 * train error; learners without numbers last), the selected one flagged, plus its ratio to
 * the global PCA baseline when both are known.
 * @returns {{name, train, test, jitter: Object<string, number>, selected, vsPca}[]}
 */
export function learnerRows(metrics) {
  const m = metrics && typeof metrics === 'object' ? metrics : {};
  const train = m.train_mse && typeof m.train_mse === 'object' ? m.train_mse : {};
  const test = m.test_mse && typeof m.test_mse === 'object' ? m.test_mse : {};
  const jitter = m.jitter && typeof m.jitter === 'object' ? m.jitter : {};
  const names = [...new Set([...Object.keys(test), ...Object.keys(train), ...Object.keys(jitter)])];
  const pca = num(test.global_pca);
  const rows = names.map((name) => {
    const t = num(test[name]);
    return {
      name,
      train: num(train[name]),
      test: t,
      jitter: jitterCells(jitter[name]),
      selected: name === m.selected,
      vsPca: t !== null && pca !== null && pca > 0 && name !== 'global_pca' ? t / pca : null,
    };
  });
  const key = (r) => (r.test ?? r.train ?? Infinity);
  rows.sort((a, b) => key(a) - key(b) || a.name.localeCompare(b.name));
  return rows;
}

/** Jitter columns over all rows, in first-seen order ('' = a single unnamed column). */
export function jitterColumns(rows) {
  const cols = [];
  for (const r of rows) for (const k of Object.keys(r.jitter || {})) if (!cols.includes(k)) cols.push(k);
  return cols;
}

/** metrics entries the learner table and the tables do not show (e.g. a filter summary). */
export function otherMetrics(metrics) {
  const shown = new Set(['train_mse', 'test_mse', 'jitter', 'selected', 'units', 'error_units', 'tables']);
  return Object.fromEntries(Object.entries(metrics || {}).filter(([k]) => !shown.has(k)));
}

/** The best (lowest) finite value of a column, to highlight it. */
export function bestOf(rows, key) {
  let best = null;
  for (const r of rows) if (num(r[key]) !== null && (best === null || r[key] < best)) best = r[key];
  return best;
}

/** Column keys of a list of records, in first-seen order. */
export function tableColumns(rows) {
  const cols = [];
  for (const r of Array.isArray(rows) ? rows : []) {
    if (!r || typeof r !== 'object') continue;
    for (const k of Object.keys(r)) if (!cols.includes(k)) cols.push(k);
  }
  return cols;
}

/** Tables of metrics.tables as [{name, columns, rows}] (non-list entries are skipped). */
export function metricTables(metrics) {
  const tables = metrics?.tables;
  if (!tables || typeof tables !== 'object') return [];
  return Object.entries(tables)
    .filter(([, rows]) => Array.isArray(rows) && rows.length > 0)
    .map(([name, rows]) => ({ name, columns: tableColumns(rows), rows: rows.filter((r) => r && typeof r === 'object') }));
}

/** The take a spine job produced (or null): spine_reconstruct and spine_exaggerate. */
export function spineResultTake(job) {
  if (!job || !['spine_reconstruct', 'spine_exaggerate'].includes(job.type)) return null;
  const t = job.result?.take;
  return Number.isInteger(t) || (typeof t === 'string' && /^\d+$/.test(t)) ? String(t) : null;
}

/** Display precision of spine_exaggerate's ranges: length ratios (unitless) and angles (°). */
export const RANGE_RESOLUTION = { ratio: 0.001, degrees: 0.1 };

const pair = (v) => (Array.isArray(v) && v.length === 2 && v.every((x) => num(x) !== null) ? [v[0], v[1]] : null);
const widthOf = (p) => (p ? p[1] - p[0] : null);

/**
 * spine_exaggerate's ranges as one row per segment: the length-ratio and angle ranges
 * ([min, max]) of the input and of the result, angles turned from radians into degrees, and
 * how many times wider each range became. Empty when the result has no ranges.
 * `axesGain` is [least, most] of the per-axis widenings of the bend (`ranges.axis_angles`).
 * @returns {{segment: string, ratioIn, ratioOut, ratioGain, angleIn, angleOut, angleGain, axesGain}[]}
 */
export function rangeRows(result) {
  const r = result?.ranges;
  if (!r || typeof r !== 'object' || !Array.isArray(r.length_ratios) || !Array.isArray(r.angles)) return [];
  const inp = r.input && typeof r.input === 'object' ? r.input : {};
  const names = Array.isArray(result.segments) ? result.segments : [];
  const deg = (p) => (p ? [(p[0] * 180) / Math.PI, (p[1] * 180) / Math.PI] : null);
  // A range narrower than its quantity's display precision (RANGE_RESOLUTION) has no width
  // to widen: its "gain" would be a ratio of rounding noise (3e-6 -> 2.76x).
  const gain = (a, b, resolution) => {
    const wa = widthOf(a);
    const wb = widthOf(b);
    return wa !== null && wb !== null && wa >= resolution ? wb / wa : null;
  };
  const n = Math.max(r.length_ratios.length, r.angles.length);
  const rows = [];
  for (let i = 0; i < n; i += 1) {
    const ratioIn = pair(inp.length_ratios?.[i]);
    const ratioOut = pair(r.length_ratios[i]);
    const angleIn = deg(pair(inp.angles?.[i]));
    const angleOut = deg(pair(r.angles[i]));
    // Per bend axis (the segment frame's x, y, z): how much wider each axis's range became;
    // the bend angle above is their vector's length, which can fold (see spine_axis_angles).
    const axisGains = [0, 1, 2]
      .map((k) => gain(pair(inp.axis_angles?.[i]?.[k]), pair(r.axis_angles?.[i]?.[k]), (RANGE_RESOLUTION.degrees * Math.PI) / 180))
      .filter((g) => g !== null);
    rows.push({
      segment: typeof names[i] === 'string' && names[i] ? names[i] : `segment ${i + 1}`,
      ratioIn,
      ratioOut,
      ratioGain: gain(ratioIn, ratioOut, RANGE_RESOLUTION.ratio),
      angleIn,
      angleOut,
      angleGain: gain(angleIn, angleOut, RANGE_RESOLUTION.degrees),
      axesGain: axisGains.length ? [Math.min(...axisGains), Math.max(...axisGains)] : null,
    });
  }
  return rows;
}
