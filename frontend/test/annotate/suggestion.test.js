import { describe, expect, it } from 'vitest';
import { FACTOR_COLORS, timelineModel } from '../../src/ui/annotate/lanes.js';
import { initialState } from '../../src/ui/annotate/model.js';
import { copyPlan, copySummary, curvePath, modelName, newestSuggestion, roundTenth, spanMeans, suggestionLabel, suggestionLane, valueToY } from '../../src/ui/annotate/suggestion.js';

// 10 frames sampled every 2 frames: samples at frames 0, 2, 4, 6, 8.
function suggestion(overrides = {}) {
  return {
    id: 3,
    model: 1,
    model_name: 'descriptor prior',
    job: 9,
    created_at: '2025-05-01T10:00:00Z',
    values: { space: 0.2, weight: null, time: 0.5, flow: -0.1 },
    frames: 10,
    frame_step: 2,
    curves: {
      space: [0.1, 0.2, 0.3, 0.4, 0.5],
      weight: [null, null, null, null, null],
      time: [-1, -0.5, null, 0.5, 1],
      flow: [0.04, 0.04, 0.04, 0.04, 0.04],
    },
    ...overrides,
  };
}

describe('which suggestion the lane shows', () => {
  it('takes the newest whole-body one', () => {
    const old = suggestion({ id: 1, created_at: '2025-01-01T00:00:00Z' });
    const arm = suggestion({ id: 2, created_at: '2025-09-01T00:00:00Z', region: 'right_arm' });
    const fresh = suggestion({ id: 4, created_at: '2025-06-01T00:00:00Z' });
    expect(newestSuggestion([old, arm, fresh]).id).toBe(4);
    expect(newestSuggestion([old, arm, fresh], 'right_arm').id).toBe(2);
    // Without times the API's order (newest first) decides.
    expect(newestSuggestion([suggestion({ id: 7, created_at: null }), suggestion({ id: 8, created_at: null })]).id).toBe(7);
    expect(newestSuggestion([])).toBeNull();
    expect(newestSuggestion(undefined)).toBeNull();
  });

  it('labels it as the model’s, never an expert’s', () => {
    expect(suggestionLabel(suggestion())).toBe('Model suggestion (descriptor prior) — not an expert annotation');
    expect(modelName(suggestion({ model_name: '', model: 12 }))).toBe('model #12');
    expect(modelName(suggestion({ model_name: null, model: null }))).toBe('unnamed model');
  });
});

describe('span means', () => {
  it('averages the samples whose frame lies in [start, end), rounded to 0.1', () => {
    // frames 2..6 -> samples 1, 2 (frames 2, 4); end 6 is exclusive.
    expect(spanMeans(suggestion(), 2, 6)).toEqual({ space: 0.3, weight: null, time: -0.5, flow: 0 });
    // the whole take: every sample; time skips its null: (-1 - 0.5 + 0.5 + 1) / 4 = 0
    expect(spanMeans(suggestion(), 0, 10)).toEqual({ space: 0.3, weight: null, time: 0, flow: 0 });
    expect(spanMeans(suggestion(), 6, 10)).toEqual({ space: 0.5, weight: null, time: 0.8, flow: 0 });
  });

  it('uses the sample nearest the middle of a span shorter than the step', () => {
    // [5, 6) holds no sample frame; its middle 5 is nearest to sample 2 or 3 (frames 4, 6).
    const m = spanMeans(suggestion(), 5, 6);
    expect([0.3, 0.4]).toContain(m.space);
    expect(spanMeans(suggestion({ frame_step: 1, curves: { space: [0, 1, 0.26] } }), 2, 3).space).toBe(0.3);
  });

  it('rounds to a tenth within [-1, 1] without -0', () => {
    expect(roundTenth(0.25)).toBe(0.3);
    expect(roundTenth(-0.04)).toBe(0);
    expect(Object.is(roundTenth(-0.04), -0)).toBe(false);
    expect(roundTenth(1.7)).toBe(1);
    expect(roundTenth(-3)).toBe(-1);
  });
});

describe('what Copy reads', () => {
  const base = () => ({ ...initialState(), frameCount: 10, annotations: [] });

  it('prefers the draft, then the selection, then the whole take', () => {
    const s = base();
    expect(copyPlan(s, suggestion())).toMatchObject({ start: 0, end: 10, source: 'take', missing: ['weight'] });
    s.annotations = [{ id: 5, start_frame: 6, end_frame: 10, body_region: 'whole_body', annotator: 'other' }];
    s.selectedId = 5;
    expect(copyPlan(s, suggestion())).toMatchObject({ start: 6, end: 10, source: 'selection', values: { space: 0.5, time: 0.8 } });
    s.draft = { id: null, start_frame: 2, end_frame: 6 };
    expect(copyPlan(s, suggestion())).toMatchObject({ start: 2, end: 6, source: 'draft', values: { space: 0.3, time: -0.5 } });
  });

  it('never reaches past the take for a suggestion made on more frames', () => {
    const s = { ...base(), frameCount: 8 };
    expect(copyPlan(s, suggestion({ frames: 10 }))).toMatchObject({ start: 0, end: 8 });
  });

  it('summarises what it copied', () => {
    expect(copySummary({ space: 0.3, weight: null, time: -0.5, flow: 0 })).toBe('S+0.3 T−0.5 F+0.0');
  });
});

describe('the lane as data', () => {
  it('draws one path per factor with a defined sample, breaking at nulls', () => {
    const lane = suggestionLane(suggestion(), 10, FACTOR_COLORS);
    expect(lane.label).toMatch(/^Model suggestion \(descriptor prior\)/);
    expect(lane.curves.map((c) => c.key)).toEqual(['space', 'time', 'flow']); // weight is all null
    expect(lane.curves[0].color).toBe(FACTOR_COLORS.space);
    // Space: 5 points at the middle of each 2-frame cell: x = 100, 300, ..., 900.
    expect(lane.curves[0].d).toBe(`M100.0 ${valueToY(0.1).toFixed(1)}L300.0 ${valueToY(0.2).toFixed(1)}L500.0 ${valueToY(0.3).toFixed(1)}L700.0 ${valueToY(0.4).toFixed(1)}L900.0 ${valueToY(0.5).toFixed(1)}`);
    // Time breaks at its null: two runs.
    expect(lane.curves[1].d.match(/M/g).length).toBe(2);
    expect(lane.summary).toBe('whole take: S+0.2 T+0.5 F−0.1');
    expect(lane.legend.map((l) => l.label)).toEqual(['Space', 'Weight', 'Time', 'Flow']);
  });

  it('puts +1 at the top and -1 at the bottom; a lone sample is a dash', () => {
    expect(valueToY(1)).toBeLessThan(valueToY(0));
    expect(valueToY(-1)).toBeGreaterThan(valueToY(0));
    expect(valueToY(0)).toBe(50);
    expect(curvePath([null, 0.5, null], 2, 6)).toMatch(/^M\d+\.\d \d+\.\dH\d+\.\d$/);
    expect(curvePath([], 2, 6)).toBe('');
    // Samples past the take's end are not drawn.
    expect(curvePath([0, 0, 0, 0], 2, 4).match(/[ML]/g).length).toBe(2);
  });

  it('is in the timeline model only when there is a suggestion, with Copy for experts', () => {
    const s = { ...initialState(), frameCount: 10, fps: 30, me: { username: 'ann' } };
    expect(timelineModel(s).suggestion).toBeNull();
    s.suggestions = [suggestion()];
    expect(timelineModel(s).suggestion).toMatchObject({ id: 3, canCopy: false });
    s.canAnnotate = true;
    expect(timelineModel(s).suggestion.canCopy).toBe(true);
    s.lock = { blocked: { id: 1, name: 'closed' }, frozen: new Map() };
    expect(timelineModel(s).suggestion.canCopy).toBe(false);
    // A suggestion is never an expert annotation: it adds no region tier.
    expect(timelineModel(s).regions).toEqual([]);
  });
});
