import { describe, expect, it } from 'vitest';
import { FACTORS, describeValue, effortSummary, nudgeValue, polesFor, snapValue, valueToPct } from '../src/ui/effort.js';
import { IDLE, liveSpan, markReducer, spanOf } from '../src/ui/marking.js';
import { annotatorColor, annotatorColors, OWN_COLOR, frameToPct, hashName, nextSegmentName, packLanes, rulerTicks, splitPlan, visibleRegions, xToFrame } from '../src/ui/timeline.js';
import { exportFileName, importSummary } from '../src/ui/annotate/io.js';
import { isDeleteShortcut } from '../src/ui/annotate/keyboard.js';
import { canEditSegment, splitNames, splitTarget } from '../src/ui/annotate/segments.js';

const N = 240;
const run = (actions) => actions.reduce((s, a) => markReducer(s, a, N), IDLE);

describe('span marking state machine', () => {
  it('[ then ] marks [start, end) with the end frame included', () => {
    const s = run([{ type: 'markStart', frame: 30 }, { type: 'markEnd', frame: 59 }]);
    expect(s).toMatchObject({ phase: 'span', start: 30, end: 60 });
  });
  it('marking backwards swaps the ends; a single frame is a span of one', () => {
    expect(run([{ type: 'markStart', frame: 80 }, { type: 'markEnd', frame: 20 }])).toMatchObject({ start: 20, end: 81 });
    expect(run([{ type: 'markStart', frame: 5 }, { type: 'markEnd', frame: 5 }])).toMatchObject({ start: 5, end: 6 });
  });
  it('] without [ is ignored; ] again moves the end; Esc cancels', () => {
    expect(run([{ type: 'markEnd', frame: 10 }])).toBe(IDLE);
    expect(run([{ type: 'markStart', frame: 10 }, { type: 'markEnd', frame: 20 }, { type: 'markEnd', frame: 40 }])).toMatchObject({ start: 10, end: 41 });
    expect(run([{ type: 'markStart', frame: 10 }, { type: 'cancel' }])).toBe(IDLE);
  });
  it('[ again restarts the mark', () => {
    expect(run([{ type: 'markStart', frame: 10 }, { type: 'markStart', frame: 50 }])).toMatchObject({ phase: 'started', start: 50 });
  });
  it('drags select a span from the anchor in either direction', () => {
    const s = run([{ type: 'dragStart', frame: 100 }, { type: 'dragMove', frame: 60 }, { type: 'dragMove', frame: 70 }]);
    expect(s).toMatchObject({ phase: 'dragging', start: 70, end: 101 });
    expect(markReducer(s, { type: 'dragEnd' }, N)).toMatchObject({ phase: 'span', start: 70, end: 101 });
    expect(markReducer(IDLE, { type: 'dragMove', frame: 3 }, N)).toBe(IDLE);
  });
  it('clamps to the take and sets explicit spans', () => {
    expect(spanOf(-5, 999, N)).toEqual({ start: 0, end: 240 });
    expect(markReducer(IDLE, { type: 'set', start: 10, end: 50 }, N)).toMatchObject({ phase: 'span', start: 10, end: 50 });
    expect(markReducer(IDLE, { type: 'set', start: 10, end: 10 }, N)).toMatchObject({ start: 9, end: 10 });
  });
  it('a started mark grows to the playhead', () => {
    const s = run([{ type: 'markStart', frame: 30 }]);
    expect(liveSpan(s, 45, N)).toEqual({ start: 30, end: 46, open: true });
    expect(liveSpan(IDLE, 45, N)).toBeNull();
  });
});

describe('Effort sliders and poles', () => {
  it('names the poles of each factor, negative first', () => {
    expect(FACTORS.map((f) => [f.negative, f.positive])).toEqual([
      ['Indirect', 'Direct'],
      ['Light', 'Strong'],
      ['Sustained', 'Sudden'],
      ['Free', 'Bound'],
    ]);
    expect(polesFor('time')).toEqual(['sustained', 'sudden']);
  });
  it('snaps to 0.05 steps inside [-1, 1] without float noise', () => {
    expect(snapValue(0.1 + 0.2)).toBe(0.3);
    expect(snapValue(0.337)).toBe(0.35);
    expect(snapValue(7)).toBe(1);
    expect(snapValue(-0.01)).toBe(0);
    expect(Object.is(snapValue(-0.01), -0)).toBe(false);
    expect(snapValue('x')).toBe(0);
    expect(nudgeValue(0.95, 1)).toBe(1);
    expect(nudgeValue(1, 1)).toBe(1);
    expect(nudgeValue(0, -5)).toBe(-0.25);
  });
  it('describes values by pole, 0 = not exhibited', () => {
    expect(describeValue('weight', 0.6)).toBe('Strong 0.60');
    expect(describeValue('time', -0.25)).toBe('Sustained 0.25');
    expect(describeValue('space', 0)).toBe('not exhibited');
    expect(valueToPct(-1)).toBe(0);
    expect(valueToPct(0)).toBe(50);
    expect(valueToPct(0.5)).toBe(75);
    expect(effortSummary({ space: 0.5, weight: -0.3, time: 0, flow: 0, state_drive: 'action' })).toBe('S+0.5 W−0.3 Action');
    expect(effortSummary({ space: 0, weight: 0, time: 0, flow: 0 })).toBe('no Effort marked');
  });
});

describe('timeline layout', () => {
  const a = (id, annotator, s, e, region = 'whole_body') => ({ id, annotator, start_frame: s, end_frame: e, body_region: region });
  it('packs overlapping spans into lanes, own first', () => {
    const items = [a(1, 'ben', 0, 50), a(2, 'ana', 10, 60), a(3, 'chloe', 50, 90), a(4, 'ana', 60, 100)];
    const { lanes, count } = packLanes(items, 'ana');
    expect(lanes.get(2)).toBe(0);
    expect(lanes.get(4)).toBe(0);
    expect(count).toBe(2);
    expect(lanes.get(1)).toBe(1);
    expect(lanes.get(3)).toBe(1);
  });
  it('shows regions with annotations plus the edited one, in body order', () => {
    expect(visibleRegions([a(1, 'x', 0, 1, 'right_leg'), a(2, 'x', 0, 1, 'head')], 'torso')).toEqual(['torso', 'head', 'right_leg']);
  });
  it('colours own annotations with the accent, others per annotator', () => {
    const c = annotatorColors(['chloe', 'ana', 'ben'], 'ana');
    expect(c.get('ana')).toBe(OWN_COLOR);
    expect(c.get('ben')).not.toBe(c.get('chloe'));
  });
  it('maps frames and pixels', () => {
    expect(frameToPct(60, 240)).toBe(25);
    expect(xToFrame(0, 480, 240)).toBe(0);
    expect(xToFrame(479.9, 480, 240)).toBe(239);
    expect(xToFrame(100, 0, 240)).toBe(0);
    expect(rulerTicks(240, 30, 10).map((t) => t.frame)).toEqual([0, 30, 60, 90, 120, 150, 180, 210]);
  });
  it('plans segment splits', () => {
    expect(splitPlan([], 100, 240)).toEqual({ patch: [], create: [{ start_frame: 0, end_frame: 100 }, { start_frame: 100, end_frame: 240 }] });
    const segs = [{ id: 1, start_frame: 0, end_frame: 80 }, { id: 2, start_frame: 120, end_frame: 240 }];
    expect(splitPlan(segs, 40, 240)).toEqual({ patch: [{ id: 1, end_frame: 40 }], create: [{ start_frame: 40, end_frame: 80 }] });
    expect(splitPlan(segs, 100, 240)).toEqual({ patch: [], create: [{ start_frame: 100, end_frame: 120 }] });
    expect(splitPlan(segs, 120, 240).error).toMatch(/already starts/);
    expect(splitPlan(segs, 0, 240).error).toBeTruthy();
    expect(nextSegmentName([{ name: 'Phrase 1' }, { name: 'Phrase 3' }])).toBe('Phrase 2');
  });
});

describe('annotate helpers', () => {
  it('Backspace/Delete never delete from inside a form control', () => {
    const key = (k, target, extra = {}) => isDeleteShortcut({ key: k, target, ...extra });
    for (const target of [{ tagName: 'INPUT', type: 'range' }, { tagName: 'INPUT', type: 'number' }, { tagName: 'SELECT' }, { tagName: 'TEXTAREA' }, { tagName: 'DIV', isContentEditable: true }]) {
      expect(key('Backspace', target)).toBe(false);
      expect(key('Delete', target)).toBe(false);
    }
    expect(key('Backspace', { tagName: 'BODY' })).toBe(true);
    expect(key('Delete', { tagName: 'BUTTON' })).toBe(true); // a selected timeline block
    expect(key('Delete', { tagName: 'BODY' }, { ctrlKey: true })).toBe(false);
    expect(key('x', { tagName: 'BODY' })).toBe(false);
  });
  it('lets experts edit only the segments they made; researchers and admins any', () => {
    const seg = { created_by: 'ann' };
    expect(canEditSegment(seg, { username: 'ann', roles: ['laban_expert'] })).toBe(true);
    expect(canEditSegment(seg, { username: 'bob', roles: ['laban_expert'] })).toBe(false);
    expect(canEditSegment({ created_by: null }, { username: 'bob', roles: ['laban_expert'] })).toBe(false);
    expect(canEditSegment(seg, { username: 'rex', roles: ['researcher'] })).toBe(true);
    expect(canEditSegment(seg, { username: 'vic', roles: ['viewer'] })).toBe(false);
  });
  it('says how many rows an import stored and skipped', () => {
    expect(importSummary({ imported: 2, duplicates: [] }, 'a.csv')).toBe('Imported 2 annotations from a.csv.');
    expect(importSummary({ imported: 0, duplicates: [1] }, 'a.csv')).toBe('Imported 0 annotations from a.csv. 1 row was already stored and skipped.');
    expect(importSummary({ imported: 1, duplicates: [1, 2] }, 'b.json')).toMatch(/^Imported 1 annotation from b\.json\. 2 rows were/);
  });
  it('gives each annotator the same colour for every viewer', () => {
    const a = annotatorColors(['expert1', 'expert2', 'expert3'], 'expert3');
    const b = annotatorColors(['expert2', 'expert1'], 'researcher');
    const c = annotatorColors(['expert1'], 'expert2');
    expect(a.get('expert3')).toBe(OWN_COLOR);
    expect(b.get('researcher')).toBe(OWN_COLOR);
    expect(a.get('expert1')).toBe(b.get('expert1'));
    expect(a.get('expert1')).toBe(c.get('expert1'));
    expect(a.get('expert2')).toBe(b.get('expert2'));
    expect(annotatorColor('expert1')).toBe(a.get('expert1'));
    expect(hashName('expert1')).toBe(hashName('expert1'));
    expect(hashName('expert1')).not.toBe(hashName('expert2'));
  });
  it('a typed segment name goes to the first piece a split creates', () => {
    const N = 92;
    const first = splitPlan([], 30, N);
    expect(splitNames(first, [], 'Preparation')).toEqual(['Preparation', 'Phrase 1']);
    expect(splitNames(first, [], '  ')).toEqual(['Phrase 1', 'Phrase 2']);
    expect(splitTarget([], 30, N)).toEqual({ start_frame: 0, end_frame: 30 });
    const segs = [{ id: 1, name: 'Phrase 1', start_frame: 0, end_frame: 30 }, { id: 2, name: 'Phrase 2', start_frame: 30, end_frame: 92 }];
    const inside = splitPlan(segs, 60, N);
    expect(splitNames(inside, segs, 'Recovery')).toEqual(['Recovery']);
    expect(splitNames(inside, segs)).toEqual(['Phrase 3']);
    expect(splitTarget(segs, 60, N)).toEqual({ start_frame: 60, end_frame: 92 });
    expect(splitTarget(segs, 0, N)).toBeNull();
  });
  it('names exports after the take', () => {
    expect(exportFileName(7, 'json')).toBe('annotations-take-7.json');
    expect(exportFileName('7', 'csv')).toBe('annotations-take-7.csv');
  });
});
