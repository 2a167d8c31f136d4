/**
 * The one colour scale for agreement statistics, used by the annotate page's table, the
 * dashboard's agreement column and the survey analysis. Krippendorff's α follows his own
 * reading (2004): ≥ 0.8 reliable, 0.667–0.8 only for tentative conclusions, below that not
 * reliable. r_wg (the single-target agreement shown where α is undefined) uses the usual
 * 0.7 / 0.9 bands of James, Demaree & Wolf. Levels: 'high' | 'mid' | 'low' | 'none'.
 */

export const AGREEMENT_SCALES = Object.freeze({
  alpha: Object.freeze({ mid: 0.667, high: 0.8 }),
  rwg: Object.freeze({ mid: 0.7, high: 0.9 }),
});

function finite(v) {
  return v !== null && v !== undefined && v !== '' && Number.isFinite(Number(v));
}

/** The band of a statistic on its scale ('alpha' also serves κ and nominal α). */
export function agreementLevel(value, scale = 'alpha') {
  if (!finite(value)) return 'none';
  const { mid, high } = AGREEMENT_SCALES[scale] ?? AGREEMENT_SCALES.alpha;
  const v = Number(value);
  if (v >= high) return 'high';
  if (v >= mid) return 'mid';
  return 'low';
}

/** A statistic with `d` decimals; values that round to zero read "0.00", never "-0.00". */
export function formatStat(v, d = 2) {
  if (!finite(v)) return '—';
  const s = Number(v).toFixed(d);
  return /^-0(\.0*)?$/.test(s) ? s.slice(1) : s;
}

/**
 * What one factor's agreement cell shows: Krippendorff's α, or, where α is undefined (every
 * frame holds the same values, e.g. one span per expert), r_wg marked "r" (the backend's
 * single-target agreement: 1 exact, 0 as if random). Returns {text, level, title}.
 */
export function agreementFigure(alpha, rwg, annotators) {
  const who = annotators !== undefined && annotators !== null ? `, ${annotators} annotators` : '';
  if (finite(alpha)) {
    return { text: formatStat(alpha), level: agreementLevel(alpha), title: `Krippendorff’s α (interval)${who}` };
  }
  if (finite(rwg)) {
    return {
      text: `r ${formatStat(rwg)}`,
      level: agreementLevel(rwg, 'rwg'),
      title: `r_wg: α is undefined here (every frame holds the same values), so this is the single-target agreement of the annotators’ values${who}`,
    };
  }
  return { text: '—', level: 'none', title: who ? who.slice(2) : 'fewer than two annotators rate this factor' };
}

/**
 * Legend labels of a scale, high to low ("α ≥ 0.8", "0.667–0.8", "< 0.667") or, with
 * `ascending`, low to high ("α < 0.667", "0.667–0.8", "≥ 0.8"): [{level, text}].
 */
export function agreementLegend(scale = 'alpha', { ascending = false } = {}) {
  const { mid, high } = AGREEMENT_SCALES[scale] ?? AGREEMENT_SCALES.alpha;
  const sym = scale === 'rwg' ? 'r ' : 'α ';
  const items = [
    { level: 'high', text: `≥ ${high}` },
    { level: 'mid', text: `${mid}–${high}` },
    { level: 'low', text: `< ${mid}` },
  ];
  if (ascending) items.reverse();
  items[0] = { ...items[0], text: `${sym}${items[0].text}` };
  return items;
}
