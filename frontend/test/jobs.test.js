import { afterEach, describe, expect, it, vi } from 'vitest';
import { cancelJob, createJob, getJobPlots, listJobs, retryJob } from '../src/api/jobs.js';
import { alphaScale, familyFromJob, nearestIndex, slotLabel } from '../src/ui/family.js';
import { alphaLabel, classifyValue, formatNumber, formatParamValue, formatProgress, formatSeconds, isActive, isFinished, jobDuration, jobInputs, matrixLabels, runTimeText, splitError, vectorLabels, workerText } from '../src/ui/jobs.js';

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

describe('a jobs list row', () => {
  const types = [
    {
      type: 'bands',
      fields: [
        { name: 'take', kind: 'take', required: true },
        { name: 'joints', kind: 'strings', required: false, default: [] },
        { name: 'levels', kind: 'number', required: false, default: 5 },
        { name: 'force', kind: 'boolean', required: false, default: false },
      ],
    },
    {
      type: 'interpolate',
      fields: [
        { name: 'low_take', kind: 'take' },
        { name: 'high_take', kind: 'take' },
        { name: 'alphas', kind: 'numbers', default: [-2, -1.5, -1, -0.5, 0, 0.5, 1, 1.5, 2] },
        { name: 'timing', kind: 'choice', default: 'blend' },
      ],
    },
  ];

  it('names its takes and the parameters that differ from the defaults', () => {
    const job = { type: 'bands', params: { take: 7, joints: ['UpperArm_L', 'Hand_L'], levels: 5, force: false }, inputs: [{ param: 'take', take: 7, name: 'punch high' }] };
    const got = jobInputs(job, types);
    expect(got.text).toBe('punch high #7 · joints UpperArm_L, Hand_L');
    expect(got.takes).toEqual([{ param: 'take', label: '', items: [{ take: '7', name: 'punch high' }], more: 0 }]);
    expect(got.params).toEqual([{ key: 'joints', label: 'joints', text: 'UpperArm_L, Hand_L' }]);
    // Five "Frequency bands of a take" rows no longer look alike: their takes differ.
    const other = jobInputs({ ...job, params: { take: 8 }, inputs: [{ param: 'take', take: 8, name: 'punch low' }] }, types);
    expect(other.text).toBe('punch low #8');
  });

  it('labels each take parameter and cuts long lists', () => {
    const job = {
      type: 'interpolate',
      params: { low_take: 1, high_take: 2, alphas: [-1, 0.30000000000000004, 1, 1.5, 2], timing: 'high' },
      inputs: [
        { param: 'low_take', take: 1, name: 'walk low' },
        { param: 'high_take', take: 2, name: null },
      ],
    };
    expect(jobInputs(job, types).text).toBe('low take: walk low #1 · high take: deleted take #2 · alphas -1, 0.3, 1, 1.5 … (5) · timing high');
    const many = { type: 'timenorm', params: { takes: [1, 2, 3, 4, 5] }, inputs: [1, 2, 3, 4, 5].map((t) => ({ param: 'takes', take: t, name: `t${t}` })) };
    expect(jobInputs(many, []).text).toBe('takes: t1 #1, t2 #2, t3 #3 +2 more');
  });

  it('shows every non-take parameter when the type catalogue is not loaded', () => {
    expect(jobInputs({ type: 'bands', params: { take: 3, levels: 5 }, inputs: [{ param: 'take', take: 3, name: 'a' }] }).text).toBe('a #3 · levels 5');
    expect(jobInputs({ type: 'import', params: {} }).text).toBe('');
    expect(jobInputs(null).text).toBe('');
  });

  it('keeps parameter values short', () => {
    expect(formatParamValue(true)).toBe('yes');
    expect(formatParamValue(0.1 + 0.2)).toBe('0.3');
    expect(formatParamValue({ a: 1 })).toBe('{…}');
    expect(formatParamValue('a very long parameter value indeed')).toBe('a very long parameter v…');
  });

  it('says how long it ran, or for how long it has been running', () => {
    const now = Date.parse('2024-01-01T00:02:00Z');
    expect(runTimeText({ state: 'succeeded', started_at: '2024-01-01T00:00:00Z', finished_at: '2024-01-01T00:01:15Z', duration_s: 75 }, now)).toBe('1m 15s');
    expect(runTimeText({ state: 'running', started_at: '2024-01-01T00:01:48Z', duration_s: 3 }, now)).toBe('running for 12s');
    expect(runTimeText({ state: 'running', duration_s: 4.2 }, now)).toBe('running for 4.2s');
    expect(runTimeText({ state: 'queued' }, now)).toBe('queued');
    expect(runTimeText({ state: 'cancelled', started_at: null }, now)).toBe('—');
    expect(runTimeText({ state: 'failed', duration_s: 9 }, now)).toBe('9.0s');
  });

  it('names the worker that ran it', () => {
    expect(workerText({ worker: 'celery@lab-2' })).toBe('on celery@lab-2');
    expect(workerText({ worker: '' })).toBe('');
    expect(workerText({})).toBe('');
  });
});
