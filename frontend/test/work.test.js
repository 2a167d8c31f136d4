import { describe, expect, it } from 'vitest';
import { expertRows, mayManage, ownProgress, panelContext, panelPayload, panelProgressText, sortSurveys, surveyStatus } from '../src/ui/work.js';

const panel = {
  id: 4,
  name: 'Punches',
  take_list: [{ id: 1, name: 'punch low' }, { id: 2, name: 'punch high' }, { id: 3, name: 'wave' }],
  progress: [
    { expert: 'bob', takes: [1, 2, 3], annotated_takes: 3, annotations: 7 },
    { expert: 'ann', takes: [2], annotated_takes: 1, annotations: 2 },
  ],
  created_by: 'rita',
};

describe('an expert on a panel', () => {
  it('ticks the takes they annotated and counts them', () => {
    const own = ownProgress(panel, 'ann');
    expect(own.takes.map((t) => [t.id, t.done])).toEqual([[1, false], [2, true], [3, false]]);
    expect([own.annotated, own.total, own.annotations]).toEqual([1, 3, 2]);
    expect(panelProgressText(own)).toBe('1 of 3 takes annotated');
  });
  it('says none and all in words', () => {
    expect(panelProgressText(ownProgress(panel, 'carol'))).toBe('none of 3 takes annotated yet');
    expect(panelProgressText(ownProgress(panel, 'bob'))).toBe('all 3 takes annotated');
    expect(panelProgressText({ annotated: 1, total: 1 })).toBe('the take is annotated');
  });
});

describe('survey status from my_progress', () => {
  const s = (state, answered, total, finished = answered >= total) => ({ id: 1, state, my_progress: { answered, total, finished } });
  it('offers Start, Continue, and nothing once finished or closed', () => {
    expect(surveyStatus(s('ready', 0, 34))).toMatchObject({ key: 'new', action: 'Start' });
    expect(surveyStatus(s('ready', 10, 34))).toEqual({ key: 'in_progress', label: '10 / 34 answered', action: 'Continue' });
    expect(surveyStatus(s('ready', 34, 34))).toEqual({ key: 'finished', label: 'Finished · 34 / 34 answered', action: null });
    expect(surveyStatus(s('closed', 10, 34))).toEqual({ key: 'closed', label: 'Closed · 10 / 34 answered', action: null });
    expect(surveyStatus(s('closed', 34, 34)).key).toBe('finished');
    expect(surveyStatus({ state: 'generating', my_progress: null }).action).toBeNull();
  });
  it('lists what is left to answer first', () => {
    const list = [{ id: 1, ...s('ready', 34, 34) }, { id: 2, ...s('ready', 0, 8) }, { id: 3, ...s('ready', 3, 8) }, { id: 4, ...s('closed', 1, 8) }];
    list.forEach((x, i) => (x.id = i + 1));
    expect(sortSurveys(list).map((x) => x.id)).toEqual([3, 2, 1, 4]);
  });
});

describe('a researcher watching a panel', () => {
  it('has one row per expert, by name, with done when every take is annotated', () => {
    expect(expertRows(panel)).toEqual([
      { expert: 'ann', annotated: 1, total: 3, annotations: 2, done: false },
      { expert: 'bob', annotated: 3, total: 3, annotations: 7, done: true },
    ]);
  });
  it('lets the maker or an admin manage it, any researcher a script-made one', () => {
    expect(mayManage(panel, { username: 'rita', roles: ['researcher'] })).toBe(true);
    expect(mayManage(panel, { username: 'sam', roles: ['researcher'] })).toBe(false);
    expect(mayManage(panel, { username: 'root', roles: ['admin'] })).toBe(true);
    expect(mayManage({ ...panel, created_by: null }, { username: 'sam', roles: ['researcher'] })).toBe(true);
    expect(mayManage({ ...panel, created_by: null }, { username: 'ann', roles: ['laban_expert'] })).toBe(false);
  });
});

describe('the new-panel form', () => {
  it('needs a name, a take and an expert', () => {
    const bad = panelPayload({ name: '  ', takes: [], experts: [] });
    expect(bad.ok).toBe(false);
    expect(Object.keys(bad.errors).sort()).toEqual(['experts', 'name', 'takes']);
  });
  it('sends ids as numbers, once each, and a trimmed name', () => {
    const good = panelPayload({ name: ' Round 1 ', takes: ['3', '3', '5'], experts: ['ann', 'bob', 'ann'] });
    expect(good).toEqual({ ok: true, errors: {}, body: { name: 'Round 1', takes: [3, 5], experts: ['ann', 'bob'] } });
  });
});

describe('the annotate page strip', () => {
  const open = { ...panel, is_open: true, experts: ['ann'] };
  it('counts this take from the annotations on the page and points at the next take left', () => {
    const none = panelContext({ panels: [open], takeId: 1, username: 'ann', annotations: [] });
    expect([none.annotated, none.total, none.next]).toEqual([1, 3, { id: 3, name: 'wave' }]);
    const saved = panelContext({ panels: [open], takeId: 1, username: 'ann', annotations: [{ annotator: 'ann', take: 1 }] });
    expect([saved.annotated, saved.next.id, saved.done]).toEqual([2, 3, false]);
  });
  it('says done when every take is annotated, and nothing off the panel', () => {
    const all = { ...open, progress: [{ expert: 'ann', takes: [2, 3], annotated_takes: 2, annotations: 2 }] };
    expect(panelContext({ panels: [all], takeId: 1, username: 'ann', annotations: [{ annotator: 'ann', take: 1 }] })).toMatchObject({ done: true, next: null });
    expect(panelContext({ panels: [open], takeId: 9, username: 'ann' })).toBeNull();
    expect(panelContext({ panels: [{ ...open, is_open: false }], takeId: 1, username: 'ann' })).toBeNull();
  });
});
