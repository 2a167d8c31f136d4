import { describe, expect, it } from 'vitest';
import { History, changedFields, inverseStep, stepAction } from '../../src/ui/annotate/history.js';

const ann = (id, start, end, extra = {}) => ({ id, start_frame: start, end_frame: end, space: 0, ...extra });

/** A fake server of records by id, carrying out steps the way the page does (new ids on create). */
function replay(history, direction, db, nextId) {
  const plan = direction === 'undo' ? history.peekUndo() : history.peekRedo();
  for (const step of plan.steps) {
    const action = stepAction(step);
    if (action === 'delete') db.delete(step.before.id);
    else if (action === 'create') {
      const id = nextId();
      db.set(id, { ...step.after, id });
      history.remap(step.kind, step.after.id, id);
    } else db.set(step.after.id, { ...db.get(step.after.id), ...changedFields(step, ['start_frame', 'end_frame', 'space']) });
  }
  if (direction === 'undo') history.commitUndo(plan.entry);
  else history.commitRedo(plan.entry);
}

describe('undo / redo history', () => {
  it('inverts creations, deletions and updates', () => {
    const a = ann(1, 0, 10);
    expect(stepAction({ kind: 'annotation', before: null, after: a })).toBe('create');
    expect(stepAction(inverseStep({ kind: 'annotation', before: null, after: a }))).toBe('delete');
    expect(stepAction({ kind: 'annotation', before: a, after: { ...a, end_frame: 12 } })).toBe('update');
    expect(changedFields({ before: a, after: { ...a, end_frame: 12 } }, ['start_frame', 'end_frame'])).toEqual({ end_frame: 12 });
  });
  it('undoes a delete, then an edit made before it, and redoes both in order', () => {
    const h = new History();
    let id = 10;
    const nextId = () => (id += 1);
    const db = new Map([[1, ann(1, 0, 10)]]);
    // edit: move the end edge, then delete
    h.push({ label: 'move end', steps: [{ kind: 'annotation', before: ann(1, 0, 10), after: ann(1, 0, 14) }] });
    db.set(1, ann(1, 0, 14));
    h.push({ label: 'delete', steps: [{ kind: 'annotation', before: ann(1, 0, 14), after: null }] });
    db.delete(1);
    expect(h.undoLabel).toBe('delete');

    replay(h, 'undo', db, nextId); // re-created as #11
    expect([...db.values()]).toEqual([ann(11, 0, 14)]);
    replay(h, 'undo', db, nextId); // the edge move undone on #11, not on the gone #1
    expect([...db.values()]).toEqual([ann(11, 0, 10)]);
    expect(h.canUndo).toBe(false);
    expect(h.redoLabel).toBe('move end');

    replay(h, 'redo', db, nextId);
    expect(db.get(11)).toEqual(ann(11, 0, 14));
    replay(h, 'redo', db, nextId);
    expect(db.size).toBe(0);
    expect(h.canRedo).toBe(false);
  });
  it('undoes a multi-step edit (a split) in reverse order, and a new edit clears redo', () => {
    const h = new History();
    const seg = { id: 1, name: 'A', start_frame: 0, end_frame: 100 };
    h.push({ label: 'split', steps: [{ kind: 'segment', before: seg, after: { ...seg, end_frame: 50 } }, { kind: 'segment', before: null, after: { id: 2, name: 'B', start_frame: 50, end_frame: 100 } }] });
    const { steps } = h.peekUndo();
    expect(steps.map(stepAction)).toEqual(['delete', 'update']);
    expect(steps[1].after.end_frame).toBe(100);
    h.commitUndo(h.peekUndo().entry);
    expect(h.canRedo).toBe(true);
    h.push({ label: 'other', steps: [{ kind: 'annotation', before: null, after: ann(5, 0, 1) }] });
    expect(h.canRedo).toBe(false);
    h.push({ label: 'nothing', steps: [] });
    expect(h.undoLabel).toBe('other');
  });
  it('follows a re-created segment into the annotations filed under it', () => {
    const h = new History();
    h.push({ label: 'x', steps: [{ kind: 'annotation', before: ann(3, 0, 5, { segment: 1 }), after: null }] });
    h.remap('segment', 1, 9);
    expect(h.peekUndo().steps[0].after.segment).toBe(9);
  });
  it('keeps at most `limit` entries', () => {
    const h = new History(3);
    for (let i = 0; i < 5; i += 1) h.push({ label: `e${i}`, steps: [{ kind: 'annotation', before: null, after: ann(i, 0, 1) }] });
    expect(h.done.map((e) => e.label)).toEqual(['e2', 'e3', 'e4']);
  });

  it('keeps only the steps a refused undo did not carry out', () => {
    const h = new History();
    // a split: the segment shortened, then a second one created
    const seg = { id: 1, name: 'a', start_frame: 0, end_frame: 100 };
    const steps = [
      { kind: 'segment', before: seg, after: { ...seg, end_frame: 50 } },
      { kind: 'segment', before: null, after: { id: 2, name: 'b', start_frame: 50, end_frame: 100 } },
    ];
    h.push({ label: 'split', steps });
    const plan = h.peekUndo();
    expect(stepAction(plan.steps[0])).toBe('delete'); // newest first: the created half goes
    h.commitPart(plan.entry, 1, 'undo'); // ... and then the shortening was refused
    const again = h.peekUndo();
    expect(again.steps.map(stepAction)).toEqual(['update']); // not the delete again
    expect(h.redoLabel).toBe('split (in part)');
    expect(h.peekRedo().steps.map(stepAction)).toEqual(['create']);
    h.commitPart(again.entry, 0, 'undo'); // nothing went through: nothing moves
    expect(h.peekUndo().steps.map(stepAction)).toEqual(['update']);
  });

  it("relinks the user's annotations to a deleted segment re-created by an undo", () => {
    const h = new History();
    const seg = { id: 5, name: 'reach', start_frame: 0, end_frame: 40 };
    const linked = ann(1, 0, 20, { segment: 5 });
    h.push({
      label: 'delete segment',
      steps: [{ kind: 'annotation', before: linked, after: { ...linked, segment: null } }, { kind: 'segment', before: seg, after: null }],
    });
    const plan = h.peekUndo();
    expect(plan.steps.map(stepAction)).toEqual(['create', 'update']); // the segment first
    h.remap('segment', 5, 9); // the server gave the re-created segment id 9
    // the page reads each step afresh after the one before went through
    expect(changedFields(h.peekUndo().steps[1], ['segment'])).toEqual({ segment: 9 });
  });
});
