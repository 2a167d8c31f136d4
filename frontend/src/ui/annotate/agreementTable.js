/**
 * The annotate page's agreement panel: per segment (the whole take first) the mean, median
 * and α of each Effort factor, and κ / nominal α / consensus of state and drive, coloured by
 * the one agreement scale (ui/agreement.js).
 */
import { agreementFigure, agreementLegend, agreementLevel, formatStat } from '../agreement.js';
import { el } from '../dom.js';
import { FACTORS, capitalize, describeValue } from '../effort.js';

/** "2 annotators: ana, ben · every 5 frames" above the table. */
export function agreementInfo(ag) {
  const names = ag?.annotators ?? [];
  return `${names.length} annotator${names.length === 1 ? '' : 's'}${names.length ? `: ${names.join(', ')}` : ''}${ag?.frame_step ? ` · every ${ag.frame_step} frames` : ''}`;
}

function table(segs) {
  const head = el(
    'thead',
    {},
    el('tr', {}, el('th', { rowspan: '2', text: 'Segment' }), el('th', { rowspan: '2', class: 'num', text: 'Frames' }), FACTORS.map((f) => el('th', { colspan: '3', class: 'ag-group', text: f.label })), el('th', { colspan: '3', class: 'ag-group', text: 'State / drive' })),
    el('tr', {}, FACTORS.map(() => [el('th', { class: 'num', text: 'mean' }), el('th', { class: 'num', title: 'median', text: 'med.' }), el('th', { class: 'num ag-greek', text: 'α' })]), el('th', { class: 'num ag-greek', text: 'κ' }), el('th', { class: 'num ag-greek', text: 'α nom.' }), el('th', { text: 'consensus' })),
  );
  const rows = segs.map((s, i) =>
    el(
      'tr',
      { class: i === 0 ? 'ag-whole' : '' },
      el('th', { scope: 'row', text: i === 0 ? `${s.name || 'Whole take'}` : s.name }),
      el('td', { class: 'num', text: `${s.start_frame}–${s.end_frame}` }),
      FACTORS.map((f) => {
        const x = s.factors?.[f.key] ?? {};
        const cell = agreementFigure(x.alpha, x.rwg, x.annotators);
        return [
          el('td', { class: 'num', title: describeValue(f.key, x.mean ?? 0), text: formatStat(x.mean) }),
          el('td', { class: 'num', text: formatStat(x.median) }),
          el('td', { class: `num ag-alpha ag-${cell.level}`, title: cell.title, text: cell.text }),
        ];
      }),
      el('td', { class: 'num', text: formatStat(s.state_drive?.fleiss_kappa) }),
      el('td', { class: `num ag-${agreementLevel(s.state_drive?.alpha_nominal)}`, text: formatStat(s.state_drive?.alpha_nominal) }),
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
  const chips = agreementLegend().flatMap((l) => [el('span', { class: `ag-chip ag-${l.level}`, text: l.text }), ' ']);
  body.replaceChildren(
    table(segs),
    el(
      'p',
      { class: 'ag-legend muted' },
      'Krippendorff’s α (interval) per factor over frames; “r” where α is undefined (every frame holds the same values): r_wg, the agreement of the annotators’ values (1 exact, 0 as if random). Fleiss’ κ for state/drive. ',
      chips.slice(0, -1),
      dis.length ? ` · ${dis.length} disagreement span${dis.length === 1 ? '' : 's'} marked on the timeline.` : '',
    ),
  );
}
