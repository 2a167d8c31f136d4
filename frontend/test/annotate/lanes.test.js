import { describe, expect, it } from 'vitest';
import { FACTOR_COLORS, liveModel, pctStyle, playheadLeft, rulerModel, timelineModel } from '../../src/ui/annotate/lanes.js';
import { initialState, newDraft } from '../../src/ui/annotate/model.js';
import { OWN_COLOR } from '../../src/ui/timeline.js';

const ann = (id, annotator, start, end, extra = {}) => ({ id, annotator, start_frame: start, end_frame: end, body_region: 'whole_body', space: 0, weight: 0, time: 0, flow: 0, ...extra });

function state(extra = {}) {
  return Object.assign(initialState(), { frameCount: 100, fps: 25, me: { username: 'ana', roles: ['laban_expert'] }, canAnnotate: true, canSegment: true, ...extra });
}

describe('timeline model', () => {
  it('places spans as percentages of the take, never thinner than a hairline', () => {
    expect(pctStyle(25, 50, 100)).toBe('left:25.000%;width:25.000%');
    expect(pctStyle(10, 10, 100)).toBe('left:10.000%;width:0.150%');
    expect(playheadLeft(49, 100)).toBe('calc(var(--tl-label) + (100% - var(--tl-label)) * 0.49500)');
    expect(playheadLeft(3, 0)).toContain('* 0.00000');
  });
  it('labels the ruler in frames and seconds, the last ticks from the right', () => {
    const ticks = rulerModel(97, 25); // a tick every 10 frames
    expect(ticks[0]).toEqual({ frame: 0, seconds: '0:00.0', end: false, style: 'left:0%' });
    expect(ticks[5]).toEqual({ frame: 50, seconds: '0:02.0', end: false, style: `left:${(50 / 97) * 100}%` });
    expect(ticks.at(-1)).toEqual({ frame: 90, seconds: '0:03.6', end: true, style: `right:${100 - (90 / 97) * 100}%` });
  });
  it('gives each body region with annotations a tier, own annotations first in the accent colour', () => {
    const s = state({ annotations: [ann(1, 'ben', 0, 50), ann(2, 'ana', 10, 60, { weight: 0.5, comment: 'heavy' }), ann(3, 'ben', 0, 20, { body_region: 'right_arm' })], selectedId: 2 });
    const m = timelineModel(s);
    expect(m.regions.map((r) => r.region)).toEqual(['whole_body', 'right_arm']);
    const whole = m.regions[0];
    expect(whole).toMatchObject({ label: 'Whole body', lanes: 2, sub: '2', active: true, live: null });
    const own = whole.blocks.find((b) => b.id === 2);
    expect(own).toMatchObject({ own: true, selected: true, text: 'W+0.5' });
    expect(own.style).toContain(`--lane:0;--c:${OWN_COLOR}`);
    expect(own.title).toBe('ana (you) · frames 10–60 · W+0.5 · “heavy”');
    expect(whole.blocks.find((b) => b.id === 1).style).toContain('--lane:1');
    expect(m.legend.map((l) => l.label)).toEqual(['ana (you)', 'ben']);
    expect(m.summary).toBe('3 on 2 regions');
    expect(m.othersHidden).toBe(false);
  });
  it('adds the tier being marked on and draws the live span there', () => {
    const s = state({ region: 'torso', mark: { phase: 'started', start: 40, end: null, anchor: 40 } });
    const m = timelineModel(s, 59);
    expect(m.regions.map((r) => r.region)).toEqual(['torso']);
    expect(m.regions[0].live).toEqual({ open: true, style: pctStyle(40, 60, 100) });
    expect(m.editingRegion).toBe('torso');
    // an unsaved draft keeps its span on the timeline
    const d = state({ draft: newDraft(5, 15, 'head') });
    expect(liveModel(d, 0)).toEqual({ open: false, style: pctStyle(5, 15, 100) });
    expect(liveModel(state(), 0)).toBeNull();
  });
  it('stacks disagreement spans in factor colours and names a non-whole-body region', () => {
    const s = state({ agreementRegion: 'right_arm', agreement: { disagreements: [{ factor: 'weight', start_frame: 0, end_frame: 40 }, { factor: 'space', start_frame: 20, end_frame: 60 }] } });
    const dis = timelineModel(s).disagreements;
    expect(dis.lanes).toBe(2);
    expect(dis.sub).toBe('Right arm');
    expect(dis.items[0]).toMatchObject({ label: 'Weight', title: 'Weight: annotators disagree on frames 0–40' });
    expect(dis.items[0].style).toContain(`--c:${FACTOR_COLORS.weight};--lane:0`);
    expect(dis.items[1].style).toContain('--lane:1');
  });
  it('sorts segments and says why the tiers may be empty', () => {
    const s = state({ segments: [{ id: 2, name: 'B', start_frame: 50, end_frame: 100 }, { id: 1, name: 'A', start_frame: 0, end_frame: 50, notes: 'wind-up' }], selectedSegment: 1 });
    const m = timelineModel(s);
    expect(m.segments.map((x) => [x.name, x.selected])).toEqual([['A', true], ['B', false]]);
    expect(m.segments[0].title).toBe('A: frames 0–50 · wind-up');
    expect(m.regions).toEqual([]);
    expect(m.empty).toMatch(/press \[ … \]/);
    expect(timelineModel(state({ canAnnotate: false, canSegment: false }))).toMatchObject({ empty: 'No annotations on this take.', segmentsEmpty: 'No segments' });
  });
  it('notes when only the signed-in expert’s own annotations are visible', () => {
    expect(timelineModel(state({ annotations: [ann(1, 'ana', 0, 5)] })).othersHidden).toBe(true);
    expect(timelineModel(state({ annotations: [] })).othersHidden).toBe(false);
  });
});
