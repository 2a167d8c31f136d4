/**
 * The annotate page's short-lived messages: the marking status over the stage ("Marking from
 * frame 30 — press ] …"), a flash after a save, the "Deleted … · Undo" toast and the stage's
 * message box for load errors.
 */
import { el } from '../dom.js';

const FLASH_MS = 1600;
const UNDO_MS = 8000;

/** What the status line says for a mark phase: null when it is hidden. */
export function markStatus(mark) {
  if (mark.phase === 'started') return { kind: 'started', start: mark.start };
  if (mark.phase === 'dragging') return { kind: 'dragging', text: `Selecting frames ${mark.start}–${mark.end}` };
  return null;
}

/** The status line over the stage (#mark-status) for `getMark()`: render() and flash(text). */
export function markStatusBox(box, getMark) {
  let timer = null;
  const render = () => {
    clearTimeout(timer);
    const s = markStatus(getMark());
    if (s?.kind === 'started') {
      box.className = 'an-mark-status is-marking';
      box.replaceChildren(el('span', { class: 'rec-dot' }), `Marking from frame ${s.start} — press `, el('kbd', { text: ']' }), ' to close the span');
      box.hidden = false;
    } else if (s?.kind === 'dragging') {
      box.className = 'an-mark-status is-marking';
      box.textContent = s.text;
      box.hidden = false;
    } else box.hidden = true;
  };
  const flash = (text) => {
    box.textContent = text;
    box.className = 'an-mark-status is-flash';
    box.hidden = false;
    clearTimeout(timer);
    timer = setTimeout(() => render(), FLASH_MS);
  };
  return { render, flash };
}

/** "Deleted … · Undo" for a few seconds; one at a time. */
export function undoToast() {
  let timer = null;
  const hide = () => {
    clearTimeout(timer);
    document.getElementById('an-undo')?.remove();
  };
  const show = (text, onUndo) => {
    hide();
    const box = el(
      'div',
      { class: 'an-undo', id: 'an-undo', role: 'status', 'aria-live': 'polite' },
      el('span', { text }),
      el('button', { type: 'button', class: 'btn btn-small', id: 'an-undo-btn', text: 'Undo', onclick: () => { hide(); onUndo(); } }),
      el('button', { type: 'button', class: 'an-undo-close', 'aria-label': 'Dismiss', text: '×', onclick: () => hide() }),
    );
    document.body.append(box);
    timer = setTimeout(hide, UNDO_MS);
  };
  return { show, hide };
}

/** The stage's message box (#an-message): an error or loading notice with detail lines. */
export function showMessage(box, kind, title, lines = []) {
  box.replaceChildren(el('div', { class: 'viewer-message-title', text: title }), ...lines.map((l) => el('div', { text: l })));
  box.className = `viewer-message viewer-message-${kind}`;
  box.hidden = false;
}
