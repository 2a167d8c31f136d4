/**
 * Laban Effort vocabulary (Lees 2006): four factors on signed scales from the indulging to
 * the condensing pole, 0 = not exhibited; body regions; states (two factors) and drives
 * (three factors). Pure data and maths for sliders, labels and survey forms.
 */

export const FACTORS = [
  { key: 'space', label: 'Space', negative: 'Indirect', positive: 'Direct' },
  { key: 'weight', label: 'Weight', negative: 'Light', positive: 'Strong' },
  { key: 'time', label: 'Time', negative: 'Sustained', positive: 'Sudden' },
  { key: 'flow', label: 'Flow', negative: 'Free', positive: 'Bound' },
];
export const FACTOR_KEYS = FACTORS.map((f) => f.key);

export const BODY_REGIONS = [
  { key: 'whole_body', label: 'Whole body' },
  { key: 'torso', label: 'Torso' },
  { key: 'head', label: 'Head' },
  { key: 'left_arm', label: 'Left arm' },
  { key: 'right_arm', label: 'Right arm' },
  { key: 'left_leg', label: 'Left leg' },
  { key: 'right_leg', label: 'Right leg' },
];
export const REGION_KEYS = BODY_REGIONS.map((r) => r.key);

export const STATES = ['awake', 'dream', 'remote', 'rhythm', 'stable', 'mobile'];
export const DRIVES = ['action', 'passion', 'vision', 'spell'];

export const SLIDER_STEP = 0.05;

function factorInfo(key) {
  return FACTORS.find((f) => f.key === key) ?? null;
}

export function regionLabel(key) {
  return BODY_REGIONS.find((r) => r.key === key)?.label ?? String(key || '—');
}

export function capitalize(s) {
  const t = String(s ?? '');
  return t ? t.charAt(0).toUpperCase() + t.slice(1) : t;
}

/** Lower-case pole names of a factor: ['indirect', 'direct'] (negative first). */
export function polesFor(factor) {
  const f = factorInfo(factor);
  return f ? [f.negative.toLowerCase(), f.positive.toLowerCase()] : [];
}

/** Clamp to [-1, 1] and snap to the slider step (float noise removed: 0.1 + 0.2 -> 0.3). */
export function snapValue(v, step = SLIDER_STEP) {
  const n = Number(v);
  if (!Number.isFinite(n)) return 0;
  const clamped = Math.min(Math.max(n, -1), 1);
  const snapped = Math.round(clamped / step) * step;
  const out = Math.round(snapped * 1000) / 1000;
  return Object.is(out, -0) ? 0 : out;
}

export function nudgeValue(v, steps, step = SLIDER_STEP) {
  return snapValue((Number(v) || 0) + steps * step, step);
}

/**
 * Human label of a factor value: "not exhibited" at 0, else the pole and strength,
 * e.g. describe('weight', 0.6) -> "Strong 0.60", describe('time', -0.25) -> "Sustained 0.25".
 */
export function describeValue(factor, v) {
  const f = factorInfo(factor);
  const n = snapValue(v);
  if (!f) return String(n);
  if (n === 0) return 'not exhibited';
  return `${n > 0 ? f.positive : f.negative} ${Math.abs(n).toFixed(2)}`;
}

/** Slider value (-1..1) -> percentage along the track, for the zero mark and fills. */
export function valueToPct(v) {
  return ((snapValue(v) + 1) / 2) * 100;
}

/** Short summary of an annotation's factors for blocks and lists: "S+0.5 W−0.3". */
export function effortSummary(a) {
  const parts = [];
  for (const f of FACTORS) {
    const n = snapValue(a?.[f.key]);
    if (n !== 0) parts.push(`${f.label[0]}${n > 0 ? '+' : '−'}${Math.abs(n).toFixed(2).replace(/0$/, '')}`);
  }
  if (a?.state_drive) parts.push(capitalize(a.state_drive));
  return parts.join(' ') || 'no Effort marked';
}
