import { describe, expect, it } from 'vitest';
import { editorView } from '../../src/ui/annotate/form.js';
import { initialState, newDraft, draftFromAnnotation } from '../../src/ui/annotate/model.js';

const ann = (id, annotator, extra = {}) => ({ id, annotator, start_frame: 0, end_frame: 10, body_region: 'head', space: 0, weight: 0.5, time: 0, flow: 0, state_drive: '', confidence: null, comment: '', ...extra });
const state = (extra = {}) => Object.assign(initialState(), { me: { username: 'ana', roles: ['laban_expert'] }, canAnnotate: true, ...extra });

describe('annotation editor view', () => {
  it('explains what to do when nothing is open, by role and lock', () => {
    expect(editorView(state())).toEqual({ empty: 'edit', lockedBy: null });
    expect(editorView(state({ canAnnotate: false })).empty).toBe('readonly');
    expect(editorView(state({ canAnnotate: false, me: null })).empty).toBe('loading');
    const locked = editorView(state({ lock: { blocked: { name: 'Pilot', closed_at: null }, frozen: new Map() } }));
    expect(locked).toEqual({ empty: 'locked', lockedBy: 'Panel “Pilot”' });
  });
  it('opens a new draft as editable and unsaved', () => {
    const v = editorView(state({ draft: newDraft(3, 8) }));
    expect(v).toMatchObject({ empty: null, title: 'New annotation', sub: 'unsaved', readonly: false, isNew: true, hasConf: false, message: '' });
    expect(v.values).toMatchObject({ start_frame: 3, end_frame: 8 });
  });
  it('shows someone else’s annotation read-only', () => {
    const a = ann(4, 'ben', { confidence: 0.7 });
    const v = editorView(state({ annotations: [a], selectedId: 4 }));
    expect(v).toMatchObject({ title: 'Annotation #4', sub: 'by ben · read-only', readonly: true, isNew: false, hasConf: true });
  });
  it('says when a closed panel froze the expert’s own annotation', () => {
    const a = ann(5, 'ana');
    const v = editorView(state({ annotations: [a], selectedId: 5, lock: { blocked: null, frozen: new Map([[5, { name: 'Pilot' }]]) } }));
    expect(v).toMatchObject({ sub: 'by you · read-only (panel closed)', readonly: true });
  });
  it('names the region of an own saved annotation and shows the span error first', () => {
    const a = ann(6, 'ana');
    const s = state({ annotations: [a], selectedId: 6 });
    s.draft = draftFromAnnotation(a);
    expect(editorView(s)).toMatchObject({ title: 'Annotation #6', sub: 'by you · Head', readonly: false });
    s.error = 'server said no';
    expect(editorView(s).message).toBe('server said no');
    s.spanError = { draft: s.draft, message: 'The end must be a whole frame number.' };
    expect(editorView(s)).toMatchObject({ spanError: 'The end must be a whole frame number.', message: 'The end must be a whole frame number.' });
  });
});
