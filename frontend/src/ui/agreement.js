/**
 * Agreement statistics as every page shows them (the annotate page's table, the dashboard's
 * agreement column, the survey analysis): which statistics, what each means in one line, and
 * the ONE colour scale they all share.
 *
 * The scale is Krippendorff's (2004, "Content Analysis", 2nd ed., 12.6): ≥ 0.8 good (reliable),
 * 0.667–0.8 tentative (only for tentative conclusions), below 0.667 low. It is applied to every
 * statistic alike, α, Gwet's AC1/AC2, Fleiss' κ and r_wg, because all of them read 1 as perfect
 * agreement and 0 as chance; for r_wg 0.8 is also about where LeBreton & Senter (2008) put
 * "strong agreement" (0.71–0.90), so one scale does not flatter any of them.
 * Levels: 'high' | 'mid' | 'low' | 'none'.
 */

/** The one scale: `mid` and `high` thresholds (inclusive). */
export const AGREEMENT_SCALE = Object.freeze({ mid: 0.667, high: 0.8 });

/** Kept for callers that name a statistic: every statistic reads the one scale. */
export const AGREEMENT_SCALES = Object.freeze({ alpha: AGREEMENT_SCALE, ac2: AGREEMENT_SCALE, ac1: AGREEMENT_SCALE, kappa: AGREEMENT_SCALE, rwg: AGREEMENT_SCALE });

/** The statistics shown for each Effort factor, in order, with their one-line meaning. */
export const AGREEMENT_STATS = Object.freeze([
  Object.freeze({ key: 'alpha', label: 'α', name: 'Krippendorff’s α', meaning: 'chance-corrected over frames, can be low or negative when ratings crowd one pole' }),
  Object.freeze({ key: 'ac2', label: 'AC2', name: 'Gwet’s AC2', meaning: 'chance-corrected too, and stable when ratings crowd one pole' }),
  Object.freeze({ key: 'rwg', label: 'r', name: 'r_wg', meaning: 'within-group agreement of the annotators’ values against uniform ratings' }),
]);

/** One line that says what each statistic means (legends and headers' titles). */
export function agreementExplanation() {
  return `${AGREEMENT_STATS.map((s) => `${s.label === s.name ? s.name : `${s.label} (${s.name})`}: ${s.meaning}`).join(' · ')}.`;
}

function finite(v) {
  return v !== null && v !== undefined && v !== '' && Number.isFinite(Number(v));
}

/** The band of any agreement statistic on the one scale. */
export function agreementLevel(value) {
  if (!finite(value)) return 'none';
  const v = Number(value);
  if (v >= AGREEMENT_SCALE.high) return 'high';
  if (v >= AGREEMENT_SCALE.mid) return 'mid';
  return 'low';
}

const LEVEL_WORDS = { high: 'good', mid: 'tentative', low: 'low', none: 'not defined' };

/** A statistic with `d` decimals; values that round to zero read "0.00", never "-0.00". */
export function formatStat(v, d = 2) {
  if (!finite(v)) return '—';
  const s = Number(v).toFixed(d);
  return /^-0(\.0*)?$/.test(s) ? s.slice(1) : s;
}

function undefinedWhy(key) {
  if (key === 'alpha') return 'undefined: every frame holds the same values, or fewer than two annotators rate it';
  if (key === 'rwg') return 'undefined: fewer than two annotators rate it';
  return 'undefined: no frame that two annotators rate';
}

/**
 * What one factor's agreement shows: α, AC2 and r_wg side by side, each coloured on the one
 * scale, from `{alpha, ac2, rwg}` (a factor of GET /api/takes/{id}/agreement/, or the
 * dashboard's per-factor values). Returns [{key, label, text, level, title}].
 */
export function agreementFigures(stats, annotators) {
  const s = stats && typeof stats === 'object' ? stats : {};
  const who = annotators !== undefined && annotators !== null ? ` · ${annotators} annotators` : '';
  return AGREEMENT_STATS.map((stat) => {
    const v = s[stat.key];
    const level = agreementLevel(v);
    const head = finite(v) ? `${stat.name} ${formatStat(v, 3)}, ${LEVEL_WORDS[level]}` : `${stat.name} ${undefinedWhy(stat.key)}`;
    return { key: stat.key, label: stat.label, text: formatStat(v), level, title: `${head}: ${stat.meaning}${who}` };
  });
}

/**
 * Legend of the one scale, high to low ("≥ 0.8", "0.667–0.8", "< 0.667") or, with
 * `ascending`, low to high: [{level, text, title}].
 */
export function agreementLegend({ ascending = false } = {}) {
  const { mid, high } = AGREEMENT_SCALE;
  const items = [
    { level: 'high', text: `≥ ${high}`, title: `${LEVEL_WORDS.high}: ${high} or more (Krippendorff 2004: reliable)` },
    { level: 'mid', text: `${mid}–${high}`, title: `${LEVEL_WORDS.mid}: ${mid} to ${high} (Krippendorff 2004: tentative conclusions only)` },
    { level: 'low', text: `< ${mid}`, title: `${LEVEL_WORDS.low}: below ${mid}` },
  ];
  if (ascending) items.reverse();
  return items;
}
