import { FACTOR_KEYS, polesFor } from './effort.js';
import { errorMessages } from './errors.js';
import { parseNumbers } from './params.js';

export const ALPHA_MIN = -2;
export const ALPHA_MAX = 2;

/**
 * Survey create form -> POST /api/surveys/ body, or field errors keyed like the API's.
 * Raw values are strings as the inputs hold them; segments are rows
 * {name, low_start, low_end, high_start, high_end, factor, pole}.
 */
export function surveyPayload(raw) {
  const errors = {};
  const payload = {};
  const name = String(raw.name ?? '').trim();
  if (!name) errors.name = ['Give the campaign a name.'];
  payload.name = name;
  for (const key of ['low_take', 'high_take']) {
    const v = String(raw[key] ?? '').trim();
    if (!v) errors[key] = ['Pick a take.'];
    else payload[key] = /^\d+$/.test(v) ? Number(v) : v;
  }
  if (payload.low_take !== undefined && payload.low_take === payload.high_take) errors.high_take = ['The high take must differ from the low take.'];
  const alphas = parseNumbers(raw.alphas);
  if (alphas.error) errors.alphas = [alphas.error];
  else if (alphas.value.length === 0) errors.alphas = ['Give at least one alpha.'];
  else {
    // The API's bound (surveys.serializers); caught here so the answer is not a 400.
    const out = alphas.value.filter((a) => a < ALPHA_MIN || a > ALPHA_MAX);
    if (out.length) errors.alphas = out.map((a) => `α = ${a} is outside [${ALPHA_MIN}, ${ALPHA_MAX}].`);
    else payload.alphas = alphas.value;
  }
  if (!['high', 'low', 'both'].includes(raw.controls)) errors.controls = ['Choose high, low or both.'];
  else payload.controls = raw.controls;
  const int = (key, min) => {
    const text = String(raw[key] ?? '').trim();
    const n = Number(text);
    if (text === '' || !Number.isInteger(n) || n < min) errors[key] = [`A whole number ≥ ${min}.`];
    else payload[key] = n;
  };
  int('questions_per_segment', 1);
  int('attention_checks', 0);
  if (!FACTOR_KEYS.includes(raw.factor)) errors.factor = ['Choose a factor.'];
  else payload.factor = raw.factor;
  if (payload.factor && !polesFor(payload.factor).includes(raw.pole)) errors.pole = [`${payload.factor} has the poles ${polesFor(payload.factor).join(' and ')}.`];
  else if (payload.factor) payload.pole = raw.pole;
  const segs = Array.isArray(raw.segments) ? raw.segments : [];
  const segErrors = [];
  const segments = segs.map((s, i) => {
    const nums = ['low_start', 'low_end', 'high_start', 'high_end'].map((k) => Number(String(s[k] ?? '').trim() === '' ? NaN : s[k]));
    const [ls, le, hs, he] = nums;
    if (!nums.every((n) => Number.isInteger(n) && n >= 0)) segErrors.push(`Segment ${i + 1}: every frame must be a whole number ≥ 0.`);
    else if (!(le > ls) || !(he > hs)) segErrors.push(`Segment ${i + 1}: each range must end after it starts.`);
    const out = { name: String(s.name ?? '').trim() || `Segment ${i + 1}`, low_range: [ls, le], high_range: [hs, he] };
    if (s.factor) {
      out.factor = s.factor;
      out.pole = polesFor(s.factor).includes(s.pole) ? s.pole : polesFor(s.factor)[1];
    }
    return out;
  });
  if (segErrors.length) errors.segments = segErrors;
  if (segments.length) payload.segments = segments;
  return Object.keys(errors).length ? { errors } : { payload };
}

/**
 * The POST body from the raw form values. `attention_checks` is a boolean in the API (true
 * adds an identical-pair and an obvious-pair check per segment), so it is sent as true/false
 * whatever the shared form helper does with it.
 */
export function campaignPayload(raw) {
  const { payload, errors } = surveyPayload({ ...raw, attention_checks: '0' });
  if (errors) {
    delete errors.attention_checks;
    return Object.keys(errors).length ? { errors } : { payload: withChecks(payload, raw) };
  }
  return { payload: withChecks(payload, raw) };
}

function withChecks(payload, raw) {
  const v = raw.attention_checks;
  return { ...payload, attention_checks: v === true || v === 'true' || v === 'on' || v === 1 || v === '1' };
}

/** Field errors as "Label: message" lines, in form order, for the summary by the submit button. */
export function errorSummary(map, labels = {}, order = []) {
  const keys = Object.keys(map ?? {});
  const rank = (k) => (order.includes(k) ? order.indexOf(k) : order.length);
  return keys
    .sort((a, b) => rank(a) - rank(b))
    .flatMap((k) => {
      const label = k === 'non_field_errors' ? '' : labels[k] || k.replace(/_/g, ' ');
      // Nested API errors ({"2": ["..."]} for the third alpha) read as "item 3: ...".
      return errorMessages(map[k]).map((text) => ({ key: k, text: label ? `${label}: ${text}` : text }));
    });
}
