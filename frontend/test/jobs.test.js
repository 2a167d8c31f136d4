import { afterEach, describe, expect, it, vi } from 'vitest';
import { cancelJob, createJob, getJobPlots, listJobs, retryJob } from '../src/api/jobs.js';
import { alphaScale, familyFromJob, nearestIndex, slotLabel } from '../src/ui/family.js';
import { alphaLabel, classifyValue, formatNumber, formatProgress, formatSeconds, isActive, isFinished, jobDuration, matrixLabels, splitError, vectorLabels } from '../src/ui/jobs.js';

afterEach(() => vi.unstubAllGlobals());

const json = (status, body) => new Response(JSON.stringify(body), { status, headers: { 'Content-Type': 'application/json' } });

describe('job helpers', () => {
  it('knows active and finished states', () => {
    expect(isActive('running')).toBe(true);
    expect(isActive('failed')).toBe(false);
    expect(isFinished('cancelled')).toBe(true);
    expect(isFinished('queued')).toBe(false);
    expect(isFinished('weird')).toBe(false);
  });

  it('splits an error into headline and traceback', () => {
    expect(splitError('\nBad input.\nTraceback (most recent call last):\n  File "x"\n')).toEqual({ headline: 'Bad input.', detail: 'Traceback (most recent call last):\n  File "x"' });
    expect(splitError('')).toEqual({ headline: '', detail: '' });
    expect(splitError('only one line')).toEqual({ headline: 'only one line', detail: '' });
  });

  it('formats progress, durations and numbers', () => {
    expect(formatProgress(0.423)).toBe('42%');
    expect(formatProgress(0.019)).toBe('1.9%');
    expect(formatProgress(7)).toBe('100%');
    expect(formatSeconds(75)).toBe('1m 15s');
    expect(formatSeconds(3725)).toBe('1h 2m');
    expect(jobDuration({ started_at: '2024-01-01T00:00:00Z', finished_at: '2024-01-01T00:00:48Z' })).toBe('48s');
    expect(jobDuration({ started_at: null })).toBe('');
    expect(formatNumber(0.1 + 0.2)).toBe('0.3');
    expect(formatNumber(1234567)).toBe('1,234,567');
    expect(alphaLabel(-1.5)).toBe('α = -1.5');
  });

  it('classifies result values', () => {
    expect(classifyValue(3)).toBe('scalar');
    expect(classifyValue([1, 2])).toBe('vector');
    expect(classifyValue([[1, 2], [3, 4]])).toBe('matrix');
    expect(classifyValue([[1, 2], [3]])).toBe('list');
    expect(classifyValue([{ a: 1 }, { a: 2, b: 'x' }])).toBe('records');
    expect(classifyValue({})).toBe('empty');
    expect(classifyValue({ a: 1 })).toBe('object');
    expect(matrixLabels([[1, 2], [3, 4]], ['x', 'y'])).toEqual({ rows: ['x', 'y'], cols: ['x', 'y'] });
    expect(matrixLabels([[1, 2]], ['x', 'y'])).toEqual({ rows: ['0'], cols: ['x', 'y'] });
  });
});

describe('interpolation family', () => {
  const job = { id: 4, type: 'interpolate', state: 'succeeded', params: {}, result: { takes: [9, 7, 8], alphas: [1.5, -0.5, 0.5], low_take: 1, high_take: 2 } };

  it('reads the family sorted by alpha', () => {
    const { family } = familyFromJob(job);
    expect(family.members).toEqual([{ id: '7', alpha: -0.5 }, { id: '8', alpha: 0.5 }, { id: '9', alpha: 1.5 }]);
    expect(family.low).toBe('1');
    expect(familyFromJob({ ...job, state: 'running' }).error).toMatch(/running/);
    expect(familyFromJob({ ...job, result: {} }).error).toMatch(/no takes/);
  });

  it('snaps to the nearest stop and places low/high marks', () => {
    expect(nearestIndex([-0.5, 0.5, 1.5], 0.9)).toBe(1);
    expect(nearestIndex([-0.5, 0.5, 1.5], 99)).toBe(2);
    expect(nearestIndex([], 1)).toBe(-1);
    const s = alphaScale([-0.5, 0.5, 1.5]);
    expect([s.min, s.max]).toEqual([-0.5, 1.5]);
    expect(s.low).toBe(25);
    expect(s.high).toBe(75);
    expect(alphaScale([0.25, 0.75]).min).toBe(0); // 0 and 1 always on the scale
    expect(slotLabel('low')).toBe('low · α=0');
    expect(slotLabel('generated', 1.5)).toBe('α=1.5 (generated)');
    expect(slotLabel('high')).toBe('high · α=1');
  });
});

describe('jobs api', () => {
  it('lists with filters and posts with CSRF', async () => {
    const fetch = vi.fn(async () => json(202, { job: 5 }));
    vi.stubGlobal('fetch', fetch);
    vi.stubGlobal('document', { cookie: 'csrftoken=t' });
    await listJobs({ page: 2, state: 'running', type: '', ordering: '-created_at' });
    expect(fetch.mock.calls[0][0]).toBe('/api/jobs/?page=2&state=running&ordering=-created_at');
    expect(await createJob('interpolate', { low_take: 1 })).toEqual({ job: 5 });
    const [url, init] = fetch.mock.calls[1];
    expect(url).toBe('/api/jobs/');
    expect(init.headers['X-CSRFToken']).toBe('t');
    expect(JSON.parse(init.body)).toEqual({ type: 'interpolate', params: { low_take: 1 } });
    await cancelJob(3);
    await retryJob(3);
    expect(fetch.mock.calls.slice(2).map((c) => [c[0], c[1].method])).toEqual([['/api/jobs/3/cancel/', 'POST'], ['/api/jobs/3/retry/', 'POST']]);
  });

  it('returns [] for missing plots and rejects bad ids', async () => {
    vi.stubGlobal('fetch', async () => json(200, {}));
    expect(await getJobPlots(1)).toEqual([]);
    await expect(getJobPlots('../x')).rejects.toThrow(/Invalid job id/);
  });

  it('carries field errors from the API error shape', async () => {
    vi.stubGlobal('fetch', async () => json(400, { error: { code: 'invalid', message: 'Invalid job parameters.', fields: { params: { low_take: ['required'] } } } }));
    vi.stubGlobal('document', { cookie: '' });
    const err = await createJob('interpolate', {}).catch((e) => e);
    expect(err.status).toBe(400);
    expect(err.fields.params.low_take).toEqual(['required']);
  });
});

describe('result matrices name their rows and columns', () => {
  // timenorm's band_regression: coefficients are joints x bands, pairs are [high, low] takes.
  const reg = {
    joints: ['UpperArm_L', 'UpperArm_R'],
    bands: ['L0', 'L1', 'G2'],
    coefficients: [[1, 0.5, -1], [0.2, 1.1, 0.9]],
    residual_rms: [0.1, 0.2],
    pairs: [[11, 13], [12, 14]],
  };

  it('takes row and column names from the lists beside the matrix', () => {
    expect(matrixLabels(reg.coefficients, undefined, { key: 'coefficients', siblings: reg })).toEqual({ rows: ['UpperArm_L', 'UpperArm_R'], cols: ['L0', 'L1', 'G2'] });
  });

  it('names the roles of a pair matrix and keeps indices where nothing fits', () => {
    expect(matrixLabels(reg.pairs, undefined, { key: 'pairs', siblings: reg })).toEqual({ rows: ['0', '1'], cols: ['high take', 'low take'] });
    expect(matrixLabels([[1, 2, 3, 4]], undefined, { key: 'x', siblings: reg })).toEqual({ rows: ['0'], cols: ['0', '1', '2', '3'] });
  });

  it('names a per-joint vector only when a joints list of its length is beside it', () => {
    expect(vectorLabels(reg.residual_rms, 'residual_rms', reg)).toEqual(['UpperArm_L', 'UpperArm_R']);
    expect(vectorLabels([1, 2, 3], 'x', reg)).toBeNull();
    expect(vectorLabels([1, 2], 'x', null)).toBeNull();
  });
});
