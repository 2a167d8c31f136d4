import '../styles/survey_analysis.css';
import { closeSurvey, getMe, getSurvey, getSurveyAnalysis, surveyExportUrl, surveyPlayUrl } from '../api/index.js';
import { plotCard } from '../charts/PlotCard.js';
import { bradleyTerryPlot, expertEffectRows, formatAlpha, formatFixed, formatInterval, formatMaybe, formatP, intervalBar, intervalDomain, psychometricRows, ratePlot, strengthRows, tieSentence } from '../ui/analysis.js';
import { AGREEMENT_SCALES, agreementLevel } from '../ui/agreement.js';
import { el } from '../ui/dom.js';
import { describeError } from '../ui/errors.js';
import { capitalize } from '../ui/effort.js';
import { stateBadge } from '../ui/jobWidgets.js';
import { formatNumber } from '../ui/jobs.js';

/**
 * Survey analysis (/surveys/<id>/): generated-motion choice rate vs α per control with 95 %
 * CIs and the fitted logistic curve, Bradley-Terry strengths per α, the psychometric fit
 * table, per-expert quality checks, agreement, the rates table and a CSV export; the
 * strengths with ties (Davidson) and their intervals as numbers and bars, and the per-expert
 * effect (leave one expert out).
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
    stat('tie parameter ν', a.strengths ? formatFixed(a.strengths.tie_parameter, 2) : '—', a.strengths ? `${a.strengths.ties} ties in ${a.strengths.comparisons} comparisons` : 'no strengths yet'),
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
    el('div', { class: 'ag-big ag-second', id: 'agreement-ac1' }, el('span', { class: 'ag-value', dataset: { level: agreementLevel(ag.gwet_ac1) }, text: formatMaybe(ag.gwet_ac1, 3) }), el('span', { class: 'muted', text: ' Gwet’s AC1' })),
    el('p', { class: 'muted small', text: `${ag.experts ?? 0} experts over ${ag.items ?? 0} items answered by more than one expert. α and AC1 share one scale: ≥ ${AGREEMENT_SCALES.alpha.high} reliable, ${AGREEMENT_SCALES.alpha.mid}–${AGREEMENT_SCALES.alpha.high} tentative. α turns small or negative when nearly every answer picks one side even though the experts agree; AC1 stays meaningful then.` }),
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

  renderStrengths(a.strengths);
  renderEffects(a.expert_effects);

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

/** A panel the template has no room for, made once, placed before `beforeId`'s panel. */
function panel(id, title, beforeId) {
  let node = $(id);
  if (!node) {
    node = el('section', { class: 'panel', id }, el('h2', { text: title }), el('div', { class: 'panel-body' }));
    $(beforeId).before(node);
  }
  return node.querySelector('.panel-body');
}

function intervalCell(row, domain) {
  const bar = intervalBar(row.strength, row.interval, domain);
  return el(
    'div',
    { class: 'ci-bar', role: 'img', 'aria-label': `strength ${formatFixed(row.strength)}, interval ${formatInterval(row.interval)}` },
    el('span', { class: 'ci-zero', style: `left:${bar.zero}%` }),
    bar.left === null ? null : el('span', { class: 'ci-range', style: `left:${bar.left}%;width:${bar.width}%` }),
    el('span', { class: 'ci-mark', style: `left:${bar.mark}%` }),
  );
}

function renderStrengths(strengths) {
  const body = panel('strengths-panel', 'Strengths per α (Bradley-Terry with ties)', 'experts-panel');
  const rows = strengthRows(strengths);
  if (!rows.length) {
    body.replaceChildren(el('p', { class: 'muted', text: 'No strengths yet: they need comparisons between two or more α levels.' }));
    return;
  }
  const domain = intervalDomain(rows);
  const boot = rows.some((r) => r.method === 'bootstrap');
  body.replaceChildren(
    el('p', { class: 'tie-line', id: 'tie-parameter', text: tieSentence(strengths) }),
    table(
      ['α', 'Strength', boot ? '95 % CI (bootstrap over experts)' : '95 % CI (observed information)', 'Interval', 'Wins', 'Ties', 'Losses'],
      rows.map((r) => [formatAlpha(r.alpha), formatFixed(r.strength), formatInterval(r.interval), intervalCell(r, domain), String(r.wins), String(r.ties), String(r.losses)]),
      { numeric: [0, 1, 2, 4, 5, 6] },
    ),
    el('p', {
      class: 'muted small',
      text:
        'Strength: log-strength of Davidson’s (1970) Bradley-Terry model with ties, centred on 0 — a difference of 1 between two α levels multiplies the odds of choosing the higher by e ≈ 2.7. “Cannot tell” answers count as ties, not dropped. ' +
        (boot
          ? `Intervals: percentile bootstrap over experts (${strengths.bootstrap_resamples} resamples of whole experts, fixed seed), so one expert’s habits widen them; the bar marks the estimate, the line 0.`
          : 'Intervals: observed information of the likelihood (one expert, so no bootstrap over experts); the bar marks the estimate, the line 0.'),
    }),
  );
}

function renderEffects(effects) {
  const body = panel('effects-panel', 'Per-expert effect (leave one expert out)', 'rates-panel');
  const { controls, rows } = expertEffectRows(effects);
  if (!rows.length) {
    body.replaceChildren(el('p', { class: 'muted', text: effects?.note ? `No per-expert effect: it ${effects.note}.` : 'No per-expert effect yet.' }));
    return;
  }
  const flagged = rows.filter((r) => r.flagged).length;
  body.replaceChildren(
    el('p', { class: flagged ? 'warn' : 'muted', id: 'effects-summary', text: flagged ? `${flagged} expert${flagged === 1 ? '' : 's'} change${flagged === 1 ? 's' : ''} a conclusion when left out.` : 'Leaving out any one expert changes no conclusion.' }),
    table(
      ['Expert', 'Comparisons', 'Largest strength shift', 'Strongest α without', ...controls.map((c) => `Slope shift · ${c} control`), 'Conclusion changes'],
      rows.map((r) => [r.expert, String(r.comparisons), r.shift, r.strongest, ...r.slopes, r.flagged ? el('span', { class: 'warn', text: r.changes }) : r.changes]),
      { numeric: [1] },
    ),
    el('p', { class: 'muted small', text: 'Each row refits the strengths and the psychometric slopes without that expert: the shift is the refit minus the fit with everyone (log-strength units; slope per unit α, with the trend its 95 % interval supports). A flagged expert alone decides the strongest α or a slope’s direction.' }),
  );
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
  if (roles.some((r) => r === 'researcher' || r === 'admin') && ['ready', 'closed'].includes(state.survey?.state)) {
    const preview = el('a', { class: 'btn', id: 'preview-link', href: surveyPlayUrl(state.id, { preview: true }), title: 'Step through the pairs as an expert sees them; nothing is recorded', text: 'Preview' });
    $('play-link').after(preview);
  }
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
