import '../styles/survey_analysis.css';
import { closeSurvey, getMe, getSurvey, getSurveyAnalysis, surveyExportUrl, surveyPlayUrl } from '../api/index.js';
import { plotCard } from '../charts/PlotCard.js';
import { bradleyTerryPlot, formatMaybe, formatP, psychometricRows, ratePlot } from '../ui/analysis.js';
import { AGREEMENT_SCALES, agreementLevel } from '../ui/agreement.js';
import { el } from '../ui/dom.js';
import { describeError } from '../ui/errors.js';
import { capitalize } from '../ui/effort.js';
import { stateBadge } from '../ui/jobWidgets.js';
import { formatNumber } from '../ui/jobs.js';

/**
 * Survey analysis (/surveys/<id>/): generated-motion choice rate vs α per control with 95 %
 * CIs and the fitted logistic curve, Bradley-Terry strengths per α, the psychometric fit
 * table, per-expert quality checks, agreement, the rates table and a CSV export.
 */

const state = { id: null, survey: null, analysis: null, ready: false, plotsRendered: 0, error: null };
const $ = (id) => document.getElementById(id);

function table(head, rows, { numeric = [] } = {}) {
  return el(
    'div',
    { class: 'table-wrap' },
    el(
      'table',
      { class: 'data-table' },
      el('thead', {}, el('tr', {}, head.map((h, i) => el('th', { class: numeric.includes(i) ? 'num' : '', text: h })))),
      el('tbody', {}, rows.map((r) => el('tr', {}, r.map((c, i) => (c instanceof Node ? el('td', { class: numeric.includes(i) ? 'num' : '' }, c) : el('td', { class: numeric.includes(i) ? 'num' : '', text: c ?? '—' })))))),
    ),
  );
}

function stat(label, value, sub = '') {
  return el('div', { class: 'stat' }, el('div', { class: 'stat-value', text: value }), el('div', { class: 'stat-label', text: label }), sub ? el('div', { class: 'stat-sub', text: sub }) : null);
}

function pct(a, b) {
  return b > 0 ? `${Math.round((a / b) * 100)} %` : '—';
}

function render() {
  const a = state.analysis;
  const s = state.survey;
  const ag = a.agreement ?? {};
  $('stat-row').replaceChildren(
    stat('responses', String(a.responses ?? 0)),
    stat('comparisons', String(a.comparisons ?? 0), a.decided !== undefined ? `${a.decided} decided · ${a.cannot_tell ?? 0} cannot tell` : 'pairs answered'),
    stat('experts', String(a.experts?.length ?? 0)),
    stat('Krippendorff α', formatMaybe(ag.krippendorff_alpha, 3), `${ag.experts ?? 0} experts · ${ag.items ?? 0} items`),
    stat('new quality reports', String(a.new_quality_reports ?? 0), '“another Effort quality appears”'),
  );

  const plots = [ratePlot(a.rates ?? [], a.psychometric), bradleyTerryPlot(a.bradley_terry)];
  const grid = $('analysis-plots');
  grid.replaceChildren();
  const cards = plots.map((p, i) => plotCard(p, i));
  for (const c of cards) grid.append(c.element);
  state.plotsRendered = cards.filter((c) => c.draw()).length;

  const rows = psychometricRows(a.psychometric);
  $('psychometric').replaceChildren(
    rows.length
      ? table(
          ['Control', 'Intercept', 'Slope', 'Slope p', 'α₅₀', 'Linearity LR', 'Linearity p', 'Converged'],
          rows.map(({ control, fit }) =>
            fit
              ? [capitalize(control), formatMaybe(fit.intercept), formatMaybe(fit.slope), formatP(fit.slope_p), formatMaybe(fit.alpha_50), formatMaybe(fit.linearity_lr, 2), formatP(fit.linearity_p), fit.converged ? 'yes' : el('span', { class: 'warn', text: 'no' })]
              : [capitalize(control), 'not enough data', '', '', '', '', '', ''],
          ),
          { numeric: [1, 2, 3, 4, 5, 6] },
        )
      : el('p', { class: 'muted', text: 'No fit yet.' }),
    el('p', { class: 'muted small', text: 'P(chose generated) = 1 / (1 + e^−(intercept + slope·α)); α₅₀ is where the generated motion is chosen half the time. The linearity test is a likelihood-ratio test of adding an α² term: a small p means the response is not logistic-linear in α.' }),
  );

  $('agreement').replaceChildren(
    el('div', { class: 'ag-big' }, el('span', { class: 'ag-value', dataset: { level: agreementLevel(ag.krippendorff_alpha) }, text: formatMaybe(ag.krippendorff_alpha, 3) }), el('span', { class: 'muted', text: ' Krippendorff’s α (nominal)' })),
    el('p', { class: 'muted small', text: `${ag.experts ?? 0} experts over ${ag.items ?? 0} items answered by more than one expert. α ≥ ${AGREEMENT_SCALES.alpha.high} is reliable, ${AGREEMENT_SCALES.alpha.mid}–${AGREEMENT_SCALES.alpha.high} tentative.` }),
  );

  const experts = a.experts ?? [];
  $('experts').replaceChildren(
    experts.length
      ? table(
          ['Expert', 'Answered', 'Attention checks', 'Consistency (repeats)', 'Median response'],
          experts.map((x) => {
            const passedAll = x.attention_checks > 0 && x.attention_passed === x.attention_checks;
            return [
              x.expert,
              String(x.answered),
              el('span', { class: passedAll ? 'ok' : x.attention_checks ? 'warn' : '' , text: x.attention_checks ? `${x.attention_passed} / ${x.attention_checks} passed` : '—' }),
              x.repeated_items ? `${x.repeated_consistent} / ${x.repeated_items} (${pct(x.repeated_consistent, x.repeated_items)})` : '—',
              x.median_response_ms === null || x.median_response_ms === undefined ? '—' : `${(x.median_response_ms / 1000).toFixed(1)} s`,
            ];
          }),
          { numeric: [1, 4] },
        )
      : el('p', { class: 'muted', text: 'No responses yet.' }),
  );

  const rates = [...(a.rates ?? [])].sort((p, q) => String(p.control).localeCompare(String(q.control)) || p.alpha - q.alpha);
  $('rates').replaceChildren(
    rates.length
      ? table(
          ['Quality', 'Control', 'α', 'Chose generated', 'Decided', 'Cannot tell', 'Rate', '95 % CI'],
          rates.map((r) => [`${capitalize(r.factor)} · ${capitalize(r.pole)}`, r.control, formatNumber(r.alpha), String(r.chose_generated), String(r.decided), String(r.cannot_tell), formatMaybe(r.rate, 3), r.ci95 ? `${formatMaybe(r.ci95[0], 2)} – ${formatMaybe(r.ci95[1], 2)}` : '—']),
          { numeric: [2, 3, 4, 5, 6] },
        )
      : el('p', { class: 'muted', text: 'No rates yet.' }),
  );
  if (s) {
    $('analysis-title').textContent = s.name || `Survey ${state.id}`;
    $('crumb-name').textContent = s.name || `Survey ${state.id}`;
    renderInfo(s);
  }
}

function renderInfo(s) {
  const closed = s.state === 'closed' && s.closed_at ? ` · closed ${new Date(s.closed_at).toISOString().slice(0, 16).replace('T', ' ')} UTC` : '';
  $('analysis-info').replaceChildren(stateBadge(s.state), ` ${capitalize(s.factor)} · ${capitalize(s.pole)} · takes #${s.low_take} → #${s.high_take} · controls ${s.controls} · ${s.questions} questions${closed}`);
}

/** Researchers and admins close a ready campaign: experts can no longer answer. */
function offerClose(roles) {
  const button = $('close-campaign');
  const s = state.survey;
  button.hidden = !(s && s.state === 'ready' && roles.some((r) => r === 'researcher' || r === 'admin'));
  if (button.hidden) return;
  button.addEventListener('click', async () => {
    if (!window.confirm(`Close "${s.name}"? Experts can no longer answer it; the answers so far and this analysis stay.`)) return;
    button.disabled = true;
    try {
      state.survey = { ...s, ...(await closeSurvey(state.id)) };
      button.hidden = true;
      $('play-link').hidden = true;
      renderInfo(state.survey);
    } catch (err) {
      const box = $('analysis-error');
      box.textContent = `The campaign could not be closed: ${describeError(err)}`;
      box.hidden = false;
      button.disabled = false;
    }
  });
}

async function main() {
  window.__analysis = {
    get ready() {
      return state.ready;
    },
    get plotsRendered() {
      return state.plotsRendered;
    },
    get analysis() {
      return state.analysis;
    },
    get error() {
      return state.error;
    },
  };
  const m = window.location.pathname.match(/\/surveys\/(\d+)\/?/);
  if (!m) return;
  state.id = m[1];
  $('export-csv').href = surveyExportUrl(state.id);
  const [survey, analysis, me] = await Promise.allSettled([getSurvey(state.id), getSurveyAnalysis(state.id), getMe()]);
  if (survey.status === 'fulfilled') state.survey = survey.value;
  const roles = me.status === 'fulfilled' ? (me.value.roles ?? []) : [];
  if (roles.includes('laban_expert') && state.survey?.state === 'ready') {
    $('play-link').href = surveyPlayUrl(state.id);
    $('play-link').hidden = false;
  }
  offerClose(roles);
  if (analysis.status === 'rejected') {
    state.error = describeError(analysis.reason);
    const box = $('analysis-error');
    box.textContent = `The analysis could not be loaded: ${state.error}${analysis.reason?.status === 403 ? ' (the analysis is for researchers)' : ''}`;
    box.hidden = false;
    if (state.survey) $('analysis-title').textContent = state.survey.name;
    return;
  }
  state.analysis = analysis.value;
  render();
  // PlotCard draws on layout; wait a frame so both have their width.
  requestAnimationFrame(() => {
    state.plotsRendered = document.querySelectorAll('#analysis-plots svg').length;
    state.ready = state.plotsRendered === 2;
    document.body.dataset.analysisReady = String(state.ready);
  });
}

main().catch((err) => {
  console.error(err);
  $('analysis-error').textContent = describeError(err);
  $('analysis-error').hidden = false;
});
