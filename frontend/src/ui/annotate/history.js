/**
 * The annotate page's undo / redo history, without the DOM or the network: every edit of the
 * session is one entry of steps, each step a record change `{kind, before, after}` (kind
 * 'annotation' or 'segment'; before null for a creation, after null for a deletion). Undo
 * applies the inverse steps in reverse order, redo the steps again; the page carries each step
 * out through the API (applyStep) and reports the record the server answered, because undoing
 * a deletion re-creates the record under a new id: `remap` points every entry at the new id.
 *
 * A new edit clears the redo side (as in every editor); the history keeps at most `limit`
 * entries.
 */

/** The step that undoes `step`. */
export function inverseStep(step) {
  return { kind: step.kind, before: step.after, after: step.before };
}

/** What a step does to the server: 'create', 'delete' or 'update'. */
export function stepAction(step) {
  if (!step.before) return 'create';
  if (!step.after) return 'delete';
  return 'update';
}

/** The fields of `after` that differ from `before` (for an update's PATCH), from `fields`. */
export function changedFields(step, fields) {
  const patch = {};
  for (const k of fields) if (step.before?.[k] !== step.after?.[k]) patch[k] = step.after?.[k];
  return patch;
}

export class History {
  constructor(limit = 200) {
    this.limit = limit;
    this.done = [];
    this.undone = [];
  }

  /** Records an edit already carried out: {label, steps: [{kind, before, after}]}. */
  push(entry) {
    if (!entry?.steps?.length) return;
    this.done.push({ label: entry.label, steps: entry.steps.map((s) => ({ ...s })) });
    if (this.done.length > this.limit) this.done.shift();
    this.undone = [];
  }

  get canUndo() {
    return this.done.length > 0;
  }

  get canRedo() {
    return this.undone.length > 0;
  }

  /** The label of what Ctrl+Z would undo (null when nothing). */
  get undoLabel() {
    return this.done.at(-1)?.label ?? null;
  }

  get redoLabel() {
    return this.undone.at(-1)?.label ?? null;
  }

  /**
   * The steps that undo the newest edit, in the order to carry them out, with the entry; the
   * page calls `commitUndo(entry)` once they went through (a refused step leaves the history
   * as it was). null when there is nothing to undo.
   */
  peekUndo() {
    const entry = this.done.at(-1);
    if (!entry) return null;
    return { entry, steps: [...entry.steps].reverse().map(inverseStep) };
  }

  commitUndo(entry) {
    const i = this.done.lastIndexOf(entry);
    if (i < 0) return;
    this.done.splice(i, 1);
    this.undone.push(entry);
  }

  peekRedo() {
    const entry = this.undone.at(-1);
    if (!entry) return null;
    return { entry, steps: entry.steps.map((s) => ({ ...s })) };
  }

  commitRedo(entry) {
    const i = this.undone.lastIndexOf(entry);
    if (i < 0) return;
    this.undone.splice(i, 1);
    this.done.push(entry);
  }

  /**
   * The first `applied` steps of an undo (or redo) plan went through and the next was refused:
   * the history keeps the rest where it was and moves what went through to the other side,
   * so that the next Ctrl+Z does not replay a step the server already has.
   */
  commitPart(entry, applied, direction) {
    if (applied <= 0) return;
    const n = entry.steps.length;
    if (applied >= n) {
      if (direction === 'undo') this.commitUndo(entry);
      else this.commitRedo(entry);
      return;
    }
    const from = direction === 'undo' ? this.done : this.undone;
    const to = direction === 'undo' ? this.undone : this.done;
    if (from.lastIndexOf(entry) < 0) return;
    // An undo carries out the newest steps first, a redo the oldest.
    const moved = direction === 'undo' ? entry.steps.slice(n - applied) : entry.steps.slice(0, applied);
    entry.steps = direction === 'undo' ? entry.steps.slice(0, n - applied) : entry.steps.slice(applied);
    to.push({ label: `${entry.label} (in part)`, steps: moved });
  }

  /**
   * A record of `kind` now lives under `newId` instead of `oldId` (a deletion undone, a
   * creation redone): every step of every entry follows it, and so does its segment link.
   */
  remap(kind, oldId, newId) {
    if (oldId === newId || oldId === null || oldId === undefined) return;
    for (const entry of [...this.done, ...this.undone]) {
      for (const step of entry.steps) {
        for (const side of ['before', 'after']) {
          const rec = step[side];
          if (!rec) continue;
          if (step.kind === kind && rec.id === oldId) step[side] = { ...rec, id: newId };
          if (kind === 'segment' && step.kind === 'annotation' && rec.segment === oldId) step[side] = { ...step[side], segment: newId };
        }
      }
    }
  }

  clear() {
    this.done = [];
    this.undone = [];
  }
}
