import { describe, expect, it } from 'vitest';
import { isDeleteShortcut, isFormControl, keyCommand } from '../../src/ui/annotate/keyboard.js';

const body = { tagName: 'BODY' };
const ctx = (extra = {}) => ({ typing: false, inEditor: false, hasDraft: false, canDelete: false, onButton: false, factorSlider: null, otherRange: false, activeFactor: 'space', ...extra });
const key = (k, extra = {}) => ({ key: k, target: body, shiftKey: false, ctrlKey: false, metaKey: false, altKey: false, ...extra });

describe('annotate keys', () => {
  it('leaves playback keys to the shared transport handler outside the editor', () => {
    for (const k of [' ', 'ArrowLeft', 'ArrowRight', 'Home', 'End']) expect(keyCommand(key(k), ctx())).toEqual({ type: 'transport', prevent: true });
    // Space plays even from the editor; arrows and Home/End there belong to the editor.
    expect(keyCommand(key(' '), ctx({ inEditor: true }))).toMatchObject({ type: 'transport' });
    expect(keyCommand(key('Home'), ctx({ inEditor: true }))).toBeNull();
    expect(keyCommand(key('ArrowLeft'), ctx({ inEditor: true }))).toBeNull();
  });
  it('marks with [ ] and i o', () => {
    expect(keyCommand(key('['), ctx())).toEqual({ type: 'mark', action: 'markStart', prevent: true });
    expect(keyCommand(key('i'), ctx()).action).toBe('markStart');
    expect(keyCommand(key(']'), ctx()).action).toBe('markEnd');
    expect(keyCommand(key('o'), ctx()).action).toBe('markEnd');
  });
  it('nudges the chosen factor by one step, five with Shift, in the editor with a draft', () => {
    expect(keyCommand(key('ArrowRight'), ctx({ inEditor: true, hasDraft: true, activeFactor: 'weight' }))).toEqual({ type: 'nudge', factor: 'weight', steps: 1, prevent: true });
    expect(keyCommand(key('ArrowLeft', { shiftKey: true }), ctx({ inEditor: true, hasDraft: true, factorSlider: 'flow' }))).toMatchObject({ factor: 'flow', steps: -5 });
    // the confidence slider keeps its own arrows
    expect(keyCommand(key('ArrowLeft'), ctx({ inEditor: true, hasDraft: true, otherRange: true }))).toBeNull();
  });
  it('chooses a factor with 1–4, focusing its slider only with a draft open', () => {
    expect(keyCommand(key('2'), ctx({ hasDraft: true }))).toEqual({ type: 'factor', factor: 'weight', focus: true, prevent: true });
    expect(keyCommand(key('4'), ctx())).toEqual({ type: 'factor', factor: 'flow', focus: false, prevent: false });
    expect(keyCommand(key('0'), ctx({ inEditor: true, hasDraft: true, activeFactor: 'time' }))).toEqual({ type: 'zero', factor: 'time', prevent: true });
    expect(keyCommand(key('0'), ctx({ hasDraft: true }))).toBeNull();
  });
  it('saves with Enter (not on a button), and with Ctrl+Enter while typing in the editor', () => {
    expect(keyCommand(key('Enter'), ctx({ hasDraft: true }))).toEqual({ type: 'save', prevent: true });
    expect(keyCommand(key('Enter'), ctx({ hasDraft: true, onButton: true }))).toBeNull();
    expect(keyCommand(key('Enter'), ctx())).toBeNull();
    expect(keyCommand(key('Enter'), ctx({ typing: true, inEditor: true, hasDraft: true }))).toBeNull();
    expect(keyCommand(key('Enter', { ctrlKey: true }), ctx({ typing: true, inEditor: true }))).toMatchObject({ type: 'save' });
    expect(keyCommand(key('Enter', { metaKey: true }), ctx({ typing: true, inEditor: false }))).toBeNull();
  });
  it('ignores every other key while typing, but Escape still cancels and blurs', () => {
    for (const k of [' ', '[', '1', 'ArrowLeft']) expect(keyCommand(key(k), ctx({ typing: true }))).toBeNull();
    expect(keyCommand(key('Escape'), ctx({ typing: true }))).toEqual({ type: 'cancel', blur: true, prevent: false });
    expect(keyCommand(key('Escape'), ctx())).toMatchObject({ type: 'cancel', blur: false });
  });
  it('deletes only an editable selection, never from a form control, never with modifiers', () => {
    expect(keyCommand(key('Delete'), ctx({ canDelete: true }))).toEqual({ type: 'delete', prevent: true });
    expect(keyCommand(key('Backspace'), ctx({ canDelete: false }))).toBeNull();
    expect(keyCommand(key('Backspace', { target: { tagName: 'INPUT', type: 'range' } }), ctx({ canDelete: true }))).toBeNull();
    expect(keyCommand(key('Delete', { ctrlKey: true }), ctx({ canDelete: true }))).toBeNull();
    expect(keyCommand(key('[', { altKey: true }), ctx())).toBeNull();
    expect(keyCommand(key('[', { ctrlKey: true }), ctx())).toBeNull();
  });
  it('Backspace/Delete never delete from inside a form control', () => {
    const del = (k, target, extra = {}) => isDeleteShortcut({ key: k, target, ...extra });
    for (const target of [{ tagName: 'INPUT', type: 'range' }, { tagName: 'input', type: 'number' }, { tagName: 'SELECT' }, { tagName: 'TEXTAREA' }, { tagName: 'DIV', isContentEditable: true }]) {
      expect(isFormControl(target)).toBe(true);
      expect(del('Delete', target)).toBe(false);
    }
    expect(isFormControl(null)).toBe(false);
    expect(del('Delete', { tagName: 'BUTTON' })).toBe(true); // a selected timeline block
  });
});

describe('studio keys (issue 21)', () => {
  it('undoes with Ctrl+Z and redoes with Ctrl+Shift+Z or Ctrl+Y, but not while typing', () => {
    expect(keyCommand(key('z', { ctrlKey: true }), ctx())).toEqual({ type: 'undo', prevent: true });
    expect(keyCommand(key('Z', { ctrlKey: true, shiftKey: true }), ctx())).toEqual({ type: 'redo', prevent: true });
    expect(keyCommand(key('z', { metaKey: true, shiftKey: true }), ctx())).toEqual({ type: 'redo', prevent: true });
    expect(keyCommand(key('y', { ctrlKey: true }), ctx())).toEqual({ type: 'redo', prevent: true });
    expect(keyCommand(key('z', { ctrlKey: true }), ctx({ typing: true, inEditor: true }))).toBeNull();
    expect(keyCommand(key('c', { ctrlKey: true }), ctx())).toBeNull();
  });
  it('zooms with + - and \\, steps between annotations with , and ., loops with L, maps keys on ?', () => {
    expect(keyCommand(key('+'), ctx())).toMatchObject({ type: 'zoom', dir: 1 });
    expect(keyCommand(key('='), ctx())).toMatchObject({ type: 'zoom', dir: 1 });
    expect(keyCommand(key('-'), ctx())).toMatchObject({ type: 'zoom', dir: -1 });
    expect(keyCommand(key('\\'), ctx())).toMatchObject({ type: 'zoom', dir: 0 });
    expect(keyCommand(key('.'), ctx())).toMatchObject({ type: 'neighbour', dir: 1 });
    expect(keyCommand(key(','), ctx())).toMatchObject({ type: 'neighbour', dir: -1 });
    expect(keyCommand(key('l'), ctx())).toMatchObject({ type: 'loop' });
    expect(keyCommand(key('?', { shiftKey: true }), ctx())).toMatchObject({ type: 'help' });
    for (const k of ['+', '-', '.', ',', 'l', '?']) expect(keyCommand(key(k), ctx({ typing: true }))).toBeNull();
  });
});
