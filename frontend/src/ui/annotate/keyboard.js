/**
 * The annotate page's keys as commands, without the DOM: the page describes where the key
 * landed (`ctx`), `keyCommand` says what it means, and the page carries it out. Playback keys
 * (Space, arrows, Home/End outside the editor) come back as {type: 'transport'}, for
 * ui/transport.js's handleTransportKey, the one every viewer page shares.
 */
import { FACTORS } from '../effort.js';

/** Form controls where Backspace/Delete edit the control and must never delete the annotation. */
export function isFormControl(t) {
  if (!t || typeof t !== 'object') return false;
  if (t.isContentEditable) return true;
  return ['INPUT', 'SELECT', 'TEXTAREA'].includes(String(t.tagName || '').toUpperCase());
}

/** Backspace/Delete act as the delete shortcut only outside form controls. */
export function isDeleteShortcut(e) {
  return (e?.key === 'Delete' || e?.key === 'Backspace') && !e.ctrlKey && !e.metaKey && !e.altKey && !isFormControl(e.target);
}

/**
 * @param {KeyboardEvent|{key: string, shiftKey?, ctrlKey?, metaKey?, altKey?, target?}} e
 * @param {{typing: boolean, inEditor: boolean, hasDraft: boolean, canDelete: boolean,
 *   onButton: boolean, factorSlider: string|null, otherRange: boolean, activeFactor: string}} ctx
 *   typing: the target takes text (ui/transport.js isTyping); onButton: a button or link has
 *   the focus; factorSlider: the factor of the focused Effort slider; otherRange: another
 *   slider (confidence) has the focus.
 * @returns {null | {type: string, prevent: boolean, [k: string]: any}} null: not ours.
 */
export function keyCommand(e, ctx) {
  if (e.altKey) return null;
  const key = e.key;
  if ((key === 'Delete' || key === 'Backspace') && !isDeleteShortcut(e)) return null; // editing a control
  if (key === 'Escape') return { type: 'cancel', blur: ctx.typing, prevent: false };
  if (ctx.typing) {
    return key === 'Enter' && (e.ctrlKey || e.metaKey) && ctx.inEditor ? { type: 'save', prevent: true } : null;
  }
  if (e.ctrlKey || e.metaKey) {
    // Ctrl+Z / Ctrl+Shift+Z (and Ctrl+Y) undo and redo the session's edits; in a text field
    // (handled above) they stay the field's own.
    const k = key.toLowerCase();
    if (k === 'z') return { type: e.shiftKey ? 'redo' : 'undo', prevent: true };
    if (k === 'y' && !e.shiftKey) return { type: 'redo', prevent: true };
    return null;
  }
  switch (key) {
    case '+':
    case '=':
      return { type: 'zoom', dir: 1, prevent: true };
    case '-':
    case '_':
      return { type: 'zoom', dir: -1, prevent: true };
    case '\\':
      return { type: 'zoom', dir: 0, prevent: true };
    case '.':
      return { type: 'neighbour', dir: 1, prevent: true };
    case ',':
      return { type: 'neighbour', dir: -1, prevent: true };
    case 'l':
    case 'L':
      return { type: 'loop', prevent: true };
    case '?':
      return { type: 'help', prevent: true };
    case ' ':
      return { type: 'transport', prevent: true };
    case '[':
    case 'i':
      return { type: 'mark', action: 'markStart', prevent: true };
    case ']':
    case 'o':
      return { type: 'mark', action: 'markEnd', prevent: true };
    case 'Enter':
      return !ctx.onButton && ctx.hasDraft ? { type: 'save', prevent: true } : null;
    case 'Delete':
    case 'Backspace':
      return ctx.canDelete ? { type: 'delete', prevent: true } : null;
    case '1':
    case '2':
    case '3':
    case '4':
      // Choosing a factor always works; only with a draft open does it take the focus.
      return { type: 'factor', factor: FACTORS[Number(key) - 1].key, focus: ctx.hasDraft, prevent: ctx.hasDraft };
    case '0':
      return ctx.inEditor && ctx.hasDraft ? { type: 'zero', factor: ctx.activeFactor, prevent: true } : null;
    case 'ArrowLeft':
    case 'ArrowRight': {
      const dir = key === 'ArrowLeft' ? -1 : 1;
      if (ctx.inEditor && ctx.hasDraft && !ctx.otherRange) {
        return { type: 'nudge', factor: ctx.factorSlider ?? ctx.activeFactor, steps: dir * (e.shiftKey ? 5 : 1), prevent: true };
      }
      return ctx.inEditor ? null : { type: 'transport', prevent: true };
    }
    case 'Home':
    case 'End':
      return ctx.inEditor ? null : { type: 'transport', prevent: true };
    default:
      return null;
  }
}
