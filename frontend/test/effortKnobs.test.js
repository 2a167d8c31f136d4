import { afterEach, describe, expect, it, vi } from 'vitest';
import { encodeFrames } from '../src/api/frames.js';
import { getEffortPreview, getEffortSuggestions } from '../src/api/effort.js';
import {
  KNOB,
  clampKnobValue,
  editJobParams,
  editSummaryParts,
  effortJobView,
  effortPanelView,
  initialEffortState,
  isNeutralKnobs,
  knobPct,
  knobPoles,
  knobReadout,
  knobsFromParam,
  knobsFromQuery,
  knobsToParam,
  modelLabel,
  predictedRows,
  previewLoop,
  previewQuery,
  previewTag,
  sameKnobs,
} from '../src/ui/effortKnobs.js';

afterEach(() => {
  vi.unstubAllGlobals();
});

describe('knob values', () => {
  it('clamps to [-2, 2] and snaps to 0.1 without float noise or -0', () => {
    expect(clampKnobValue(0.1 + 0.2)).toBe(0.3);
    expect(clampKnobValue(1.26)).toBe(1.3);
    expect(clampKnobValue(-3)).toBe(-2);
    expect(clampKnobValue(7)).toBe(2);
    expect(clampKnobValue(-0.01)).toBe(0);
    expect(Object.is(clampKnobValue(-0.04), -0)).toBe(false);
    expect(clampKnobValue('abc')).toBe(0);
    expect(clampKnobValue('')).toBe(0);
    expect(clampKnobValue(null)).toBe(0);
    expect(clampKnobValue('-1.5')).toBe(-1.5);
  });

  it('puts -2, 0 and 2 at the ends and the middle of the track', () => {
    expect(knobPct(KNOB.min)).toBe(0);
    expect(knobPct(0)).toBe(50);
    expect(knobPct(KNOB.max)).toBe(100);
    expect(knobPct(1)).toBe(75);
  });

  it('knows neutral and equal knob sets', () => {
    expect(isNeutralKnobs({ space: 0, weight: 0, time: 0, flow: 0 })).toBe(true);
    expect(isNeutralKnobs({})).toBe(true);
    expect(isNeutralKnobs({ time: 0.1 })).toBe(false);
    expect(sameKnobs({ space: 0.5 }, { space: 0.5, weight: 0 })).toBe(true);
    expect(sameKnobs({ space: 0.5 }, { space: 0.6 })).toBe(false);
  });
});

describe('slider <-> query mapping', () => {
  it('writes all four factors, and model / region only when given', () => {
    expect(previewQuery({ space: 0.5, time: -1 })).toEqual({ space: '0.5', weight: '0', time: '-1', flow: '0' });
    expect(previewQuery({ weight: 1.25 }, { model: 7, region: 'right_arm' })).toEqual({ space: '0', weight: '1.3', time: '0', flow: '0', model: '7', region: 'right_arm' });
    // whole_body is the server's default: not sent.
    expect(previewQuery({ flow: 2 }, { region: 'whole_body', model: '' })).toEqual({ space: '0', weight: '0', time: '0', flow: '2' });
  });

  it('reads the values back from a query string', () => {
    const q = new URLSearchParams(previewQuery({ space: -0.7, weight: 1.9, time: 0, flow: -2 }));
    expect(knobsFromQuery(q)).toEqual({ space: -0.7, weight: 1.9, time: 0, flow: -2 });
    expect(knobsFromQuery({ space: '9', time: 'x' })).toEqual({ space: 2, weight: 0, time: 0, flow: 0 });
  });

  it('round-trips the viewer URL parameter with only the turned knobs', () => {
    const text = knobsToParam({ space: 0.5, weight: 0, time: -1, flow: 0 });
    expect(text).toBe('space:0.5,time:-1');
    expect(knobsFromParam(text)).toEqual({ space: 0.5, weight: 0, time: -1, flow: 0 });
    expect(knobsToParam({})).toBe('');
    expect(knobsFromParam('bogus:1,flow:abc,weight:3')).toEqual({ space: 0, weight: 2, time: 0, flow: 0 });
    expect(knobsFromParam(null)).toEqual({ space: 0, weight: 0, time: 0, flow: 0 });
  });
});

describe('pole labels and readouts', () => {
  it('puts the negative pole left and the positive pole right', () => {
    expect(knobPoles('space')).toEqual({ key: 'space', label: 'Space', left: 'Indirect', right: 'Direct' });
    expect(knobPoles('weight')).toMatchObject({ left: 'Light', right: 'Strong' });
    expect(knobPoles('time')).toMatchObject({ left: 'Sustained', right: 'Sudden' });
    expect(knobPoles('flow')).toMatchObject({ left: 'Free', right: 'Bound' });
    expect(() => knobPoles('speed')).toThrow(/unknown Effort factor/);
  });

  it('says which pole a value moves towards and when it extrapolates', () => {
    expect(knobReadout('time', 0)).toBe('unchanged');
    expect(knobReadout('time', 0.5)).toBe('+0.5 more Sudden');
    expect(knobReadout('weight', -1)).toBe('−1 more Light');
    expect(knobReadout('flow', 1.5)).toBe('+1.5 more Bound (extrapolated)');
    expect(knobReadout('space', -2)).toBe('−2 more Indirect (extrapolated)');
  });

  it('tags the previewed figure with the turned knobs', () => {
    expect(previewTag({ space: 0.5, time: -1 })).toBe('preview · S+0.5 T−1');
    expect(previewTag({})).toBe('');
  });
});

describe('the preview header', () => {
  const effort = {
    predicted: { before: { space: 0.1, weight: -0.2, time: 0.3, flow: 0 }, after: { space: 0.1, weight: -0.2, time: 0.81, flow: 0.05 } },
    edit: { size: 0.4213, band_gains: { low: 1.2, high: 0.9 }, warp: [0.9, 1.1], feet: 'contact', big: { nested: { deep: 1 } } },
    model: { id: 3, name: 'descriptor prior' },
  };

  it('gives each factor its before, after and change', () => {
    const rows = predictedRows(effort);
    expect(rows.map((r) => r.key)).toEqual(['space', 'weight', 'time', 'flow']);
    expect(rows[2]).toMatchObject({ before: 0.3, after: 0.81, text: '0.30 → 0.81 (+0.51)' });
    expect(rows[2].delta).toBeCloseTo(0.51, 9);
    expect(rows[1].text).toBe('-0.20 → -0.20 (±0.00)');
    expect(predictedRows({ predicted: { before: { flow: 0.3 }, after: { flow: 0.299 } } })[3].text).toBe('0.30 → 0.30 (±0.00)');
    expect(predictedRows({ predicted: { before: { flow: 0.3 }, after: { flow: 0.1 } } })[3].text).toBe('0.30 → 0.10 (−0.20)');
    expect(predictedRows(null).every((r) => r.text === '—')).toBe(true);
    expect(predictedRows({ predicted: { before: { space: 0.2 } } })[0].text).toBe('0.20 → —');
  });

  it('names the model and flattens the edit summary one level', () => {
    expect(modelLabel(effort)).toBe('descriptor prior (#3)');
    expect(modelLabel({ model: { id: null, name: 'prior' } })).toBe('prior');
    expect(modelLabel({})).toBe('');
    const parts = editSummaryParts(effort.edit);
    expect(parts).toEqual(['size 0.421', 'band_gains.low 1.2', 'band_gains.high 0.9', 'warp [0.9, 1.1]', 'feet contact']);
    expect(editSummaryParts({ parameters: { amp_arms: 0.35612, tempo: -0.5 }, region: 'whole_body', gains: [1, 2, 3, 4, 5] })).toEqual(['amp arms 0.356', 'tempo -0.5', 'region whole_body', 'gains 5 values']);
    expect(editSummaryParts(null)).toEqual([]);
  });
});

describe('effort_edit params', () => {
  it('sends the four values, and model / region / feet when set', () => {
    expect(editJobParams('12', { time: 1.04 })).toEqual({ take: 12, space: 0, weight: 0, time: 1, flow: 0 });
    expect(editJobParams(12, { weight: -0.5 }, { model: '4', region: 'left_arm', feet: 'free' })).toEqual({ take: 12, space: 0, weight: -0.5, time: 0, flow: 0, model: 4, region: 'left_arm', feet: 'free' });
    expect(editJobParams(12, { weight: -0.5 }, { region: 'whole_body', feet: 'sliding' })).toEqual({ take: 12, space: 0, weight: -0.5, time: 0, flow: 0 });
  });

  it('refuses an edit that changes nothing, and a bad take id', () => {
    expect(() => editJobParams(12, { space: 0.04 })).toThrow(/at least one knob/);
    expect(() => editJobParams('abc', { space: 1 })).toThrow(/invalid take id/);
  });
});

describe('panel and job views', () => {
  it('shows the prediction only while a preview is drawn', () => {
    const s = initialEffortState({ takeId: '5' });
    let v = effortPanelView(s);
    expect(v.badge).toBe('');
    expect(v.canCreate).toBe(false);
    expect(v.canReset).toBe(false);
    expect(v.knobs[0]).toMatchObject({ left: 'Indirect', right: 'Direct', valueText: '0', predicted: 'model: —' });
    s.values.time = 1.5;
    s.shown = { space: 0, weight: 0, time: 1.5, flow: 0 };
    s.effort = { predicted: { before: { time: 0.1 }, after: { time: 0.6 } }, model: { id: 2, name: 'prior' } };
    v = effortPanelView(s);
    expect(v.badge).toBe('preview');
    expect(v.knobs[2]).toMatchObject({ valueText: '+1.5', extrapolated: true, predicted: 'model: 0.10 → 0.60 (+0.50)' });
    expect(v.status).toEqual({ kind: 'shown', text: 'Preview drawn · model: prior (#2)' });
    expect(v.canCreate).toBe(true);
    s.values.weight = -0.5;
    expect(effortPanelView(s).knobs[1].valueText).toBe('−0.5');
    expect(effortPanelView(s).status.text).toMatch(/\(updating\)$/);
    s.phase = 'loading';
    expect(effortPanelView(s).status).toEqual({ kind: 'loading', text: 'Previewing…' });
    s.phase = 'idle';
    s.previewError = 'Model 9 does not exist. (model: unknown)';
    expect(effortPanelView(s).status.kind).toBe('error');
  });

  it('follows the job from submission to the created take', () => {
    const s = initialEffortState({ takeId: '5' });
    expect(effortJobView(s).kind).toBe('none');
    s.creating = true;
    expect(effortJobView(s).kind).toBe('submitting');
    s.creating = false;
    s.jobId = 41;
    s.job = { state: 'running', progress: 0.5, message: 'solving' };
    expect(effortJobView(s)).toMatchObject({ kind: 'running', progress: 0.5, jobUrl: '/jobs/41/', text: 'Job #41 running 50% · solving' });
    expect(effortPanelView({ ...s, values: { space: 1, weight: 0, time: 0, flow: 0 } }).canCreate).toBe(false);
    s.job = { state: 'succeeded', progress: 1, result: { take: 77 } };
    expect(effortJobView(s).kind).toBe('error'); // succeeded, but the page has not added the take yet
    s.createdTake = '77';
    expect(effortJobView(s)).toMatchObject({ kind: 'done', takeId: '77' });
    s.job = { state: 'failed', error: 'Unknown model\nTraceback…' };
    expect(effortJobView(s).text).toBe('Job #41 failed: Unknown model');
  });
});

// ---- the preview loop ---------------------------------------------------------------------

function fakeTimers() {
  const timers = new Map();
  let id = 0;
  return {
    setTimer: (fn, ms) => {
      id += 1;
      timers.set(id, { fn, ms });
      return id;
    },
    clearTimer: (t) => timers.delete(t),
    fire: () => {
      const all = [...timers.values()];
      timers.clear();
      return Promise.all(all.map((t) => t.fn()));
    },
    get size() {
      return timers.size;
    },
    get delays() {
      return [...timers.values()].map((t) => t.ms);
    },
  };
}

/** A load whose answers the test releases by hand, recording each request and its signal. */
function manualLoad() {
  const calls = [];
  const load = (values, { signal }) =>
    new Promise((resolve, reject) => {
      const call = { values, signal, resolve, reject };
      signal.addEventListener('abort', () => reject(Object.assign(new Error('aborted'), { name: 'AbortError' })));
      calls.push(call);
    });
  return { load, calls };
}

const tick = () => new Promise((r) => setTimeout(r, 0));

describe('previewLoop', () => {
  it('debounces a drag into one request with the last values', async () => {
    const t = fakeTimers();
    const { load, calls } = manualLoad();
    const applied = [];
    const loop = previewLoop({ load, apply: (r, v) => applied.push([r, v]), setTimer: t.setTimer, clearTimer: t.clearTimer });
    loop.request({ space: 0.1 });
    loop.request({ space: 0.2 });
    loop.request({ space: 0.3 });
    expect(t.size).toBe(1);
    expect(t.delays).toEqual([120]);
    expect(loop.state.phase).toBe('waiting');
    expect(calls.length).toBe(0);
    t.fire();
    expect(calls.length).toBe(1);
    expect(calls[0].values.space).toBe(0.3);
    expect(loop.state.phase).toBe('loading');
    calls[0].resolve('frames-0.3');
    await tick();
    expect(applied).toEqual([['frames-0.3', { space: 0.3, weight: 0, time: 0, flow: 0 }]]);
    expect(loop.state).toMatchObject({ phase: 'idle', shown: { space: 0.3, weight: 0, time: 0, flow: 0 }, requests: 1, aborted: 0 });
  });

  it('aborts the stale request and applies only the newest answer', async () => {
    const t = fakeTimers();
    const { load, calls } = manualLoad();
    const applied = [];
    const loop = previewLoop({ load, apply: (r) => applied.push(r), setTimer: t.setTimer, clearTimer: t.clearTimer });
    loop.request({ time: 1 });
    t.fire();
    loop.request({ time: 2 });
    expect(loop.state.phase).toBe('loading'); // the first still runs while the next waits
    t.fire();
    expect(calls[0].signal.aborted).toBe(true);
    expect(calls[1].signal.aborted).toBe(false);
    // The stale answer arriving late (a server that ignored the abort) is dropped.
    calls[0].resolve('old');
    calls[1].resolve('new');
    await tick();
    expect(applied).toEqual(['new']);
    expect(loop.state).toMatchObject({ requests: 2, aborted: 1, phase: 'idle' });
    expect(loop.state.shown.time).toBe(2);
  });

  it('goes back to the take itself at neutral without asking the server', async () => {
    const t = fakeTimers();
    const { load, calls } = manualLoad();
    const applied = [];
    const loop = previewLoop({ load, apply: (r) => applied.push(r), setTimer: t.setTimer, clearTimer: t.clearTimer });
    loop.request({ flow: -1 });
    t.fire();
    calls[0].resolve('edited');
    await tick();
    loop.request({ flow: 0 });
    expect(t.size).toBe(0);
    expect(applied).toEqual(['edited', null]);
    expect(loop.state.shown).toBeNull();
    // Neutral while a request runs: it is aborted and its answer never lands.
    loop.request({ flow: 1 });
    t.fire();
    loop.request({});
    expect(calls[1].signal.aborted).toBe(true);
    await tick();
    expect(applied).toEqual(['edited', null]);
    expect(loop.state.requests).toBe(2);
  });

  it('sends nothing for the values already drawn unless forced', async () => {
    const t = fakeTimers();
    const { load, calls } = manualLoad();
    const loop = previewLoop({ load, apply: () => {}, setTimer: t.setTimer, clearTimer: t.clearTimer });
    loop.request({ weight: 0.5 });
    t.fire();
    calls[0].resolve('a');
    await tick();
    loop.request({ weight: 0.5 });
    await t.fire();
    expect(calls.length).toBe(1);
    loop.request({ weight: 0.5 }, { force: true });
    t.fire(); // (its load stays pending: nothing to await)
    expect(calls.length).toBe(2);
    expect(calls[1].values.weight).toBe(0.5);
  });

  it('keeps the last preview and reports a failure; flush skips the wait', async () => {
    const t = fakeTimers();
    const { load, calls } = manualLoad();
    const seen = [];
    const applied = [];
    const loop = previewLoop({ load, apply: (r) => applied.push(r), onChange: (s) => seen.push(s.phase), setTimer: t.setTimer, clearTimer: t.clearTimer });
    loop.request({ space: 1 });
    loop.flush();
    expect(t.size).toBe(0);
    expect(calls.length).toBe(1);
    calls[0].reject(Object.assign(new Error('Unknown model'), { code: 'invalid' }));
    await tick();
    expect(loop.state.phase).toBe('error');
    expect(loop.state.error.message).toBe('Unknown model');
    expect(applied).toEqual([]);
    expect(seen).toEqual(['waiting', 'loading', 'error']);
    loop.cancel();
    expect(loop.state.phase).toBe('idle');
  });
});

// ---- API wrappers -----------------------------------------------------------------------------

describe('effort API', () => {
  it('fetches the preview as EMSF and returns the header effort', async () => {
    const effort = { predicted: { before: { time: 0 }, after: { time: 0.4 } }, edit: {}, model: { id: 1, name: 'prior' } };
    const buf = encodeFrames({ frames: 1, points: 1, fps: 30, names: ['Hips'], parents: [-1], end_site: [false], units: 'm', up: 'y', source: 'generated', layout: 'positions', effort }, [1, 2, 3]);
    const fetch = vi.fn(async () => new Response(buf, { status: 200, headers: { 'Content-Type': 'application/octet-stream' } }));
    vi.stubGlobal('fetch', fetch);
    const out = await getEffortPreview(5, previewQuery({ time: 0.5 }, { model: 1 }));
    expect(fetch.mock.calls[0][0]).toBe('/api/takes/5/effort/preview/?space=0&weight=0&time=0.5&flow=0&model=1');
    expect(Array.from(out.frames.positions)).toEqual([1, 2, 3]);
    expect(out.effort).toEqual(effort);
  });

  it('reads the suggestions list and refuses odd take ids', async () => {
    const fetch = vi.fn(async () => new Response(JSON.stringify({ take: 5, suggestions: [{ id: 1 }] }), { status: 200 }));
    vi.stubGlobal('fetch', fetch);
    expect(await getEffortSuggestions(5)).toEqual([{ id: 1 }]);
    expect(fetch.mock.calls[0][0]).toBe('/api/takes/5/effort/');
    await expect(getEffortSuggestions('../x')).rejects.toThrow(/Invalid take id/);
  });
});
