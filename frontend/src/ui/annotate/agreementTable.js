/**
 * The annotate page's agreement panel: per segment (the whole take first) the mean and median
 * of each Effort factor with its agreement (Krippendorff's α, Gwet's AC2 and r_wg together),
 * and κ / nominal α / AC1 / consensus of state and drive, all coloured by the one agreement
 * scale (ui/agreement.js).
 */
import { AGREEMENT_STATS, agreementExplanation, agreementFigures, agreementLegend, agreementLevel, formatStat } from '../agreement.js';
import { el } from '../dom.js';
import { FACTORS, capitalize, describeValue } from '../effort.js';

/** The α / AC2 / r_wg figures of one factor, one line each (block elements stack unstyled). */
export function agreementStack(figures) {
  return figures.map((f) => el('div', { class: `ag-stat ag-${f.level}`, title: f.title, dataset: { stat: f.key, level: f.level } }, el('span', { class: 'ag-stat-label muted', text: `${f.label} ` }), f.text));
}

function statCell(value, title) {
  const level = agreementLevel(value);
  return el('td', { class: `num ag-${level}`, title: `${title}${formatStat(value) === '—' ? ': undefined here' : ''}`, dataset: { level }, text: formatStat(value) });
}

/** "2 annotators: ana, ben · every 5 frames" above the table. */
export function agreementInfo(ag) {
  const names = ag?.annotators ?? [];
  return `${names.length} annotator${names.length === 1 ? '' : 's'}${names.length ? `: ${names.join(', ')}` : ''}${ag?.frame_step ? ` · every ${ag.frame_step} frames` : ''}`;
}

function table(segs) {
  const head = el(
    'thead',
    {},
    el('tr', {}, el('th', { rowspan: '2', text: 'Segment' }), el('th', { rowspan: '2', class: 'num', text: 'Frames' }), FACTORS.map((f) => el('th', { colspan: '3', class: 'ag-group', text: f.label })), el('th', { colspan: '4', class: 'ag-group', text: 'State / drive' })),
    el('tr', {}, FACTORS.map(() => [el('th', { class: 'num', text: 'mean' }), el('th', { class: 'num', title: 'median', text: 'med.' }), el('th', { class: 'num ag-greek', title: agreementExplanation(), text: AGREEMENT_STATS.map((x) => x.label).join(' · ') })]), el('th', { class: 'num ag-greek', title: 'Fleiss’ κ over the frames every annotator labelled', text: 'κ' }), el('th', { class: 'num ag-greek', title: 'Krippendorff’s α (nominal)', text: 'α nom.' }), el('th', { class: 'num', title: 'Gwet’s AC1: chance-corrected, stable when one state dominates', text: 'AC1' }), el('th', { text: 'consensus' })),
  );
  const rows = segs.map((s, i) =>
    el(
      'tr',
      { class: i === 0 ? 'ag-whole' : '' },
      el('th', { scope: 'row', text: i === 0 ? `${s.name || 'Whole take'}` : s.name }),
      el('td', { class: 'num', text: `${s.start_frame}–${s.end_frame}` }),
      FACTORS.map((f) => {
        const x = s.factors?.[f.key] ?? {};
        return [
          el('td', { class: 'num', title: describeValue(f.key, x.mean ?? 0), text: formatStat(x.mean) }),
          el('td', { class: 'num', text: formatStat(x.median) }),
          el('td', { class: 'num ag-alpha', dataset: { factor: f.key } }, agreementStack(agreementFigures(x, x.annotators))),
        ];
      }),
      statCell(s.state_drive?.fleiss_kappa, 'Fleiss’ κ'),
      statCell(s.state_drive?.alpha_nominal, 'Krippendorff’s α (nominal)'),
      statCell(s.state_drive?.ac1, 'Gwet’s AC1'),
      el('td', { text: s.state_drive?.consensus ? capitalize(s.state_drive.consensus) : '—' }),
    ),
  );
  return el('div', { class: 'table-wrap' }, el('table', { class: 'data-table ag-table' }, head, el('tbody', {}, rows)));
}

/** Fills #agreement-body and #agreement-info from GET /api/takes/{id}/agreement/. */
export function renderAgreement(body, info, { agreement: ag, error }) {
  if (error) {
    body.replaceChildren(el('div', { class: 'notice notice-error', text: error }));
    info.textContent = '';
    return;
  }
  if (!ag) {
    body.replaceChildren(el('div', { class: 'muted', text: 'Loading agreement…' }));
    return;
  }
  info.textContent = agreementInfo(ag);
  const segs = Array.isArray(ag.segments) ? ag.segments : [];
  if (segs.length === 0) {
    body.replaceChildren(el('div', { class: 'muted', text: 'No agreement yet: it needs annotations from at least two annotators.' }));
    return;
  }
  const dis = ag.disagreements ?? [];
  const chips = agreementLegend().flatMap((l) => [el('span', { class: `ag-chip ag-${l.level}`, title: l.title, text: l.text }), ' ']);
  body.replaceChildren(
    table(segs),
    el(
      'p',
      { class: 'ag-legend muted' },
      `Per factor over frames: ${agreementExplanation()} State/drive: Fleiss’ κ, nominal α and Gwet’s AC1. One colour scale for all: `,
      chips.slice(0, -1),
      dis.length ? ` · ${dis.length} disagreement span${dis.length === 1 ? '' : 's'} marked on the timeline.` : '',
    ),
  );
}
