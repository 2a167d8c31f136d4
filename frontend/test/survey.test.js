import { describe, expect, it } from 'vitest';
import { bradleyTerryPlot, formatP, logistic, psychometricRows, ratePlot, rateGroups } from '../src/ui/analysis.js';
import { normalisePlot } from '../src/charts/plotData.js';
import { plotSvg } from '../src/charts/svgChart.js';
import { answerOutcome, choiceForKey, createLru, createResponseTimer, progressOf, promptText } from '../src/ui/survey.js';
import { surveyPayload } from '../src/ui/surveyForm.js';

describe('survey player helpers', () => {
  it('tells a closed campaign from a double submission when an answer is refused', () => {
    // closed while the pair was on screen: not saved, and no more answers
    expect(answerOutcome({ status: 409, code: 'campaign_closed' })).toBe('closed');
    expect(answerOutcome({ status: 409, code: 'campaign_not_ready' })).toBe('closed');
    // already answered (another tab, a double click): the stored answer stands
    expect(answerOutcome({ status: 409, code: 'conflict' })).toBe('saved');
    // anything else: not saved, the expert may answer again
    expect(answerOutcome({ status: 0, code: 'network_error' })).toBe('retry');
    expect(answerOutcome({ status: 400, code: 'invalid' })).toBe('retry');
    expect(answerOutcome({ status: 500, code: 'http_500' })).toBe('retry');
  });
  it('maps answer keys', () => {
    expect(['ArrowLeft', '1', 'ArrowRight', '2', 'ArrowDown', '0', 'c', 'C', 'x'].map(choiceForKey)).toEqual(['left', 'left', 'right', 'right', 'cannot_tell', 'cannot_tell', 'cannot_tell', 'cannot_tell', null]);
  });
  it('times responses from when both motions play, once per question', () => {
    let now = 1000;
    const t = createResponseTimer(() => now);
    expect(t.elapsed()).toBeNull();
    now = 1500;
    t.start();
    now = 1800;
    t.start(); // a second start (e.g. a re-render) does not restart the clock
    now = 3734.4;
    expect(t.elapsed()).toBe(2234);
    t.reset();
    expect(t.started).toBe(false);
    expect(t.elapsed()).toBeNull();
  });
  it('computes progress and prompts', () => {
    expect(progressOf({ answered: 3, total: 30 })).toEqual({ answered: 3, total: 30, fraction: 0.1 });
    expect(progressOf({ answered: 5, total: 0 }).fraction).toBe(0);
    expect(promptText({ prompt: 'Which is more Strong?' })).toBe('Which is more Strong?');
    expect(promptText({ factor: 'weight', pole: 'Strong' })).toBe('Which motion shows more strong weight Effort?');
  });
  it('keeps a small LRU of prefetched frames', () => {
    const lru = createLru(2);
    lru.set('a', 1);
    lru.set('b', 2);
    lru.get('a');
    lru.set('c', 3);
    expect(lru.has('a') && lru.has('c') && !lru.has('b')).toBe(true);
  });
});

describe('survey create form', () => {
  const raw = { name: ' Weight ', low_take: '11', high_take: '12', alphas: '-1, 0.5 2', controls: 'both', questions_per_segment: '2', factor: 'weight', pole: 'strong', attention_checks: '0', segments: [] };
  it('builds the POST body', () => {
    expect(surveyPayload(raw).payload).toEqual({ name: 'Weight', low_take: 11, high_take: 12, alphas: [-1, 0.5, 2], controls: 'both', questions_per_segment: 2, attention_checks: 0, factor: 'weight', pole: 'strong' });
  });
  it('reports field errors like the API', () => {
    const { errors } = surveyPayload({ ...raw, name: '', high_take: '11', alphas: '1, x', pole: 'direct', questions_per_segment: '0' });
    expect(Object.keys(errors).sort()).toEqual(['alphas', 'high_take', 'name', 'pole', 'questions_per_segment']);
  });
  it('converts segment rows with optional overrides', () => {
    const segs = [{ name: 'Reach', low_start: '0', low_end: '90', high_start: '10', high_end: '100', factor: 'time', pole: '' }];
    expect(surveyPayload({ ...raw, segments: segs }).payload.segments).toEqual([{ name: 'Reach', low_range: [0, 90], high_range: [10, 100], factor: 'time', pole: 'sudden' }]);
    expect(surveyPayload({ ...raw, segments: [{ ...segs[0], low_end: '0' }] }).errors.segments[0]).toMatch(/end after/);
  });
});

describe('analysis shaping', () => {
  const rates = [
    { factor: 'weight', pole: 'strong', control: 'high', alpha: 1.5, rate: 0.8, ci95: [0.6, 0.9], decided: 20 },
    { factor: 'weight', pole: 'strong', control: 'high', alpha: -0.5, rate: 0.1, ci95: [0.02, 0.3], decided: 20 },
    { factor: 'weight', pole: 'strong', control: 'low', alpha: 0.5, rate: null, ci95: [null, null], decided: 0 },
  ];
  it('groups rates per control, alphas ascending', () => {
    const g = rateGroups(rates);
    expect(g.map((x) => x.control)).toEqual(['high', 'low']);
    expect(g[0].rows.map((r) => r.alpha)).toEqual([-0.5, 1.5]);
  });
  it('draws no curve for a fit that did not converge, and says why', () => {
    const p = ratePlot(rates, { high: { intercept: 46.4, slope: -46.7, converged: false }, low: { intercept: 0, slope: 1, converged: true } });
    expect(p.series.map((s) => s.name)).toEqual(['high control', 'low control', 'logistic fit · low']);
    expect(p.note).toMatch(/No curve for the high control: the fit did not converge/);
  });
  it('builds the rate plot with CI bands, markers and fitted curves', () => {
    const p = ratePlot(rates, { high: { intercept: -1, slope: 2 }, low: null });
    expect(p.series.map((s) => s.name)).toEqual(['high control', 'low control', 'logistic fit · high']);
    expect(p.series[0].band).toEqual({ lower: [0.02, 0.6], upper: [0.3, 0.9] });
    expect(Number.isNaN(p.series[1].y[0])).toBe(true);
    const fit = p.series[2];
    expect(fit.x[0]).toBe(-0.5);
    expect(fit.x.at(-1)).toBe(1.5);
    expect(fit.y[0]).toBeCloseTo(logistic(-0.5, -1, 2));
    const n = normalisePlot(p);
    expect(n.yDomain).toEqual([0, 1]);
    expect(n.series[2].dash).toBe('5 4');
    expect(n.series[0].markers).toBe(true);
    const svg = plotSvg({ ...n, domId: 't' }, { width: 500, height: 280 });
    expect(svg).toContain('stroke-dasharray="5 4"');
    expect((svg.match(/<circle/g) || []).length).toBe(2);
  });
  it('sorts Bradley-Terry strengths by alpha', () => {
    const p = bradleyTerryPlot({ '1.5': 0.9, '-2': -1, '0': 0, bad: 3 });
    expect(p.x_ticks).toEqual(['-2', '0', '1.5']);
    expect(p.series[0].y).toEqual([-1, 0, 0.9]);
    expect(bradleyTerryPlot(null).series[0].y).toEqual([]);
  });
  it('formats p values and psychometric rows', () => {
    expect([formatP(0.0004), formatP(0.0123), formatP(null)]).toEqual(['<0.001', '0.012', '—']);
    expect(psychometricRows({ low: null, high: { slope: 1 } }).map((r) => [r.control, Boolean(r.fit)])).toEqual([['high', true], ['low', false]]);
    expect(logistic(0, 0, 1)).toBe(0.5);
  });
});

describe('campaign form (surveys page)', async () => {
  const { campaignPayload, errorSummary } = await import('../src/ui/surveyForm.js');
  const raw = { name: 'Pilot', low_take: '1', high_take: '2', alphas: '0, 0.5, 1', controls: 'both', questions_per_segment: '2', factor: 'weight', pole: 'strong', segments: [] };
  it('sends attention_checks as a boolean', () => {
    expect(campaignPayload({ ...raw, attention_checks: true }).payload.attention_checks).toBe(true);
    expect(campaignPayload({ ...raw, attention_checks: false }).payload.attention_checks).toBe(false);
    expect(campaignPayload({ ...raw, attention_checks: true }).payload).toMatchObject({ name: 'Pilot', low_take: 1, high_take: 2, alphas: [0, 0.5, 1], questions_per_segment: 2 });
  });
  it('keeps the other field errors and never reports attention_checks', () => {
    const { errors } = campaignPayload({ ...raw, name: '', attention_checks: true });
    expect(Object.keys(errors)).toEqual(['name']);
  });
  it('summarises field errors with their labels in form order', () => {
    const lines = errorSummary({ attention_checks: ['Must be a valid boolean.'], name: ['Required.'], non_field_errors: ['Boom'] }, { name: 'Name', attention_checks: 'Attention checks' }, ['name', 'attention_checks']);
    expect(lines.map((l) => l.text)).toEqual(['Name: Required.', 'Attention checks: Must be a valid boolean.', 'Boom']);
    expect(errorSummary({ low_take: 'Pick a take.' }).map((l) => l.text)).toEqual(['low take: Pick a take.']);
  });
});
