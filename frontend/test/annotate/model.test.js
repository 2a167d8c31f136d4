import { describe, expect, it } from 'vitest';
import { IDLE } from '../../src/ui/marking.js';
import {
  EDITABLE_FIELDS,
  activeRegion,
  createBody,
  draftFromAnnotation,
  editable,
  frozenBy,
  initialState,
  isOwn,
  lockNotice,
  newDraft,
  patchFor,
  refreshLock,
  replaceById,
  rolesOf,
  segmentFor,
  selectedAnnotation,
  spanErrorFor,
  spanLabel,
} from '../../src/ui/annotate/model.js';

const ann = (id, annotator, extra = {}) => ({ id, annotator, take: 1, start_frame: 0, end_frame: 10, body_region: 'whole_body', space: 0, weight: 0, time: 0, flow: 0, state_drive: '', confidence: null, comment: '', ...extra });

function stateWith(extra = {}) {
  return Object.assign(initialState(), { takeId: '1', me: { username: 'ana', roles: ['laban_expert'] }, canAnnotate: true, ...extra });
}

describe('annotate state', () => {
  it('starts idle with nothing selected', () => {
    const s = initialState();
    expect(s.mark).toBe(IDLE);
    expect([s.draft, s.selectedId, s.ready, s.region]).toEqual([null, null, false, 'whole_body']);
    expect(initialState()).not.toBe(s); // a fresh object each time
  });
  it('derives edit rights from the roles', () => {
    expect(rolesOf({ roles: ['laban_expert'] })).toEqual({ canAnnotate: true, canSegment: true });
    expect(rolesOf({ roles: ['admin'] })).toEqual({ canAnnotate: true, canSegment: true });
    expect(rolesOf({ roles: ['researcher'] })).toEqual({ canAnnotate: false, canSegment: true });
    expect(rolesOf({ roles: ['viewer'] })).toEqual({ canAnnotate: false, canSegment: false });
    expect(rolesOf(null)).toEqual({ canAnnotate: false, canSegment: false });
  });
  it('lets an expert edit only their own annotations that no closed panel froze', () => {
    const mine = ann(1, 'ana');
    const theirs = ann(2, 'ben');
    const frozen = ann(3, 'ana', { panel: 9, created_at: '2026-01-01T00:00:00Z' });
    const s = stateWith({ annotations: [mine, theirs, frozen], panels: [{ id: 9, name: 'Pilot', takes: [1], experts: ['ana'], is_open: false, created_at: '2025-12-01', closed_at: '2026-02-01T10:00:00Z' }] });
    refreshLock(s);
    expect([isOwn(s, mine), isOwn(s, theirs)]).toEqual([true, false]);
    expect(frozenBy(s, frozen)?.name).toBe('Pilot');
    expect([editable(s, mine), editable(s, theirs), editable(s, frozen)]).toEqual([true, false, false]);
    expect(editable({ ...s, canAnnotate: false }, mine)).toBe(false);
    expect(lockNotice(s).text).toMatch(/^Panel “Pilot” \(closed 2026-02-01 10:00 UTC\) froze its results/);
  });
  it('says how many annotations a closed panel froze while another panel is open', () => {
    const s = stateWith({
      annotations: [ann(3, 'ana', { panel: 9 }), ann(4, 'ana', { panel: 9 })],
      panels: [
        { id: 9, name: 'Pilot', takes: [1], experts: ['ana'], is_open: false, created_at: '2025-12-01', closed_at: '2026-02-01T10:00:00Z' },
        { id: 10, name: 'Main', takes: [1], experts: ['ana'], is_open: true, created_at: '2026-03-01' },
      ],
    });
    refreshLock(s);
    expect(s.lock.blocked).toBeNull();
    expect(lockNotice(s).text).toMatch(/froze the 2 annotations you made under it: they are read-only\.$/);
    expect(lockNotice({ ...s, canAnnotate: false })).toBeNull();
    expect(lockNotice(stateWith())).toBeNull();
  });
  it('opens an annotation as a draft with snapped values and no nulls in the text fields', () => {
    const d = draftFromAnnotation(ann(5, 'ana', { weight: 0.337, state_drive: null, comment: null, confidence: 0.5 }));
    expect(d).toMatchObject({ id: 5, weight: 0.35, state_drive: '', comment: '', confidence: 0.5 });
    expect(Object.keys(d).sort()).toEqual(['id', ...EDITABLE_FIELDS].sort());
    expect(newDraft(3, 9, 'torso')).toMatchObject({ id: null, start_frame: 3, end_frame: 9, body_region: 'torso', space: 0, confidence: null });
  });
  it('sends only the changed fields on update and the whole draft on create', () => {
    const original = ann(5, 'ana', { weight: 0.2 });
    const d = { ...draftFromAnnotation(original), weight: 0.4, comment: 'heavier' };
    expect(patchFor(original, d)).toEqual({ weight: 0.4, comment: 'heavier' });
    expect(patchFor(original, draftFromAnnotation(original))).toEqual({});
    const body = createBody('7', newDraft(0, 5), 3);
    expect(body).toMatchObject({ take: 7, segment: 3, start_frame: 0, end_frame: 5 });
    expect('segment' in createBody('7', newDraft(0, 5))).toBe(false);
    expect('id' in body).toBe(false);
  });
  it('files a span under the segment that holds it', () => {
    const segs = [{ id: 1, start_frame: 0, end_frame: 30 }, { id: 2, start_frame: 30, end_frame: 60 }];
    expect(segmentFor(segs, 30, 60)?.id).toBe(2);
    expect(segmentFor(segs, 20, 40)).toBeNull();
  });
  it('knows the selected annotation, the active region and this draft’s span error', () => {
    const a = ann(1, 'ana', { body_region: 'head' });
    const s = stateWith({ annotations: [a], selectedId: 1 });
    expect(selectedAnnotation(s)).toBe(a);
    expect(activeRegion(s)).toBe('head');
    s.draft = newDraft(0, 5, 'torso');
    expect(activeRegion(s)).toBe('torso');
    s.spanError = { draft: s.draft, message: 'bad' };
    expect(spanErrorFor(s, s.draft)).toBe('bad');
    expect(spanErrorFor(s, newDraft(0, 5))).toBeNull();
    expect(replaceById([a, ann(2, 'ben')], { id: 2, x: 1 })[1]).toEqual({ id: 2, x: 1 });
    expect(spanLabel(ann(3, 'ana', { body_region: 'right_arm', start_frame: 12, end_frame: 28 }))).toBe('right arm 12–28');
  });
});
