import { SERIES_COLORS } from '../charts/plotData.js';
import { classificationRows } from './jobs.js';

/**
 * Job-specific touches to the plots a job reports, before they are drawn. Pure: returns
 * new plot objects (API shape) and never changes the data values.
 *
 * - intensity_classify "scores": the worker colours each take's line by its predicted
 *   label, so two takes with the same label look the same. Colour per take instead (the
 *   legend keeps "name → label") and draw the decision threshold (score 0: above = high).
 * - intensity_train "projection": the threshold only comes as the note "threshold 383";
 *   draw it as a rule at that value.
 */
export function adaptJobPlots(job, plots) {
  if (!Array.isArray(plots)) return [];
  return plots.map((p) => {
    if (!p || typeof p !== 'object') return p;
    if (job?.type === 'intensity_classify' && p.id === 'scores') return perTakeScores(p, job.result);
    if (job?.type === 'intensity_train' && p.id === 'projection') return withNoteThreshold(p);
    return p;
  });
}

function perTakeScores(plot, result) {
  const rows = classificationRows(result);
  const series = (Array.isArray(plot.series) ? plot.series : []).map((s, i) => {
    if (!s || typeof s !== 'object') return s;
    // Series follow result.takes in order; add the label when the name does not carry it.
    const label = rows.length === plot.series.length ? rows[i].label : null;
    const name = s.name === undefined || s.name === null ? '' : String(s.name);
    const named = label && !name.includes(label) ? `${name} (${label})` : name;
    return { ...s, name: named, color: SERIES_COLORS[i % SERIES_COLORS.length] };
  });
  const hasRef = [plot.ref_y, plot.threshold].some((v) => v !== undefined && v !== null);
  return { ...plot, series, ...(hasRef ? {} : { ref_y: 0, ref_label: 'threshold 0 (above: high)' }) };
}

/** The number of a note like "threshold 383" or "threshold = -1.2e-3", else null. */
export function thresholdFromNote(note) {
  const m = /\bthreshold\s*[=:]?\s*(-?(?:\d+\.?\d*|\.\d+)(?:e[-+]?\d+)?)/i.exec(String(note ?? ''));
  return m ? Number(m[1]) : null;
}

function withNoteThreshold(plot) {
  if ([plot.ref_y, plot.threshold].some((v) => v !== undefined && v !== null)) return plot;
  const t = thresholdFromNote(plot.note);
  return Number.isFinite(t) ? { ...plot, threshold: t } : plot;
}
