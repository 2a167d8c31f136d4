// The viewer's camera controls as a reusable piece: "Follow root" (the camera tracks the mean
// root on the floor), "Reset view" (frame every take over its whole motion) and "Body" (the
// shaded body or the stick figure). The viewer
// page has them in its template; other stages (the annotation page) mount them with this.
import { el } from './dom.js';
import { isTyping } from './transport.js';

/**
 * The "Body" checkbox: shaded body (checked) or stick figure, for every take of the viewer.
 * The viewer remembers the choice (localStorage) for the next page.
 * @returns {{input: HTMLInputElement, element: HTMLLabelElement, dispose: () => void}}
 */
export function mountBodyToggle(viewer, parent, { before = null, idPrefix = 'view' } = {}) {
  const input = el('input', { type: 'checkbox', id: `${idPrefix}-body` });
  input.checked = viewer.drawing !== 'stick';
  input.addEventListener('change', () => viewer.setDrawing(input.checked ? 'body' : 'stick'));
  const element = el('label', { class: 'toggle', title: 'Shaded body or stick figure (B)' }, input, ' Body');
  parent.insertBefore(element, before);
  const off = viewer.on('state', (s) => {
    input.checked = s.drawing !== 'stick';
  });
  return { input, element, dispose: () => (off(), element.remove()) };
}

/**
 * The view keys every viewer page can share: B body / stick figure, A frame all (the whole
 * motion of every take), F frame the body and follow it. Returns true when handled.
 */
export function handleViewKey(viewer, e) {
  if (e.altKey || e.ctrlKey || e.metaKey || isTyping(e.target)) return false;
  const k = e.key.toLowerCase();
  if (k === 'b') viewer.setDrawing(viewer.drawing === 'stick' ? 'body' : 'stick');
  else if (k === 'a') viewer.frameCamera({ mode: 'all' });
  else if (k === 'f') viewer.frameCamera({ mode: 'body' });
  else return false;
  e.preventDefault();
  return true;
}

/**
 * Build the two controls, bind them to a MotionViewer and insert them into `parent`
 * (before `before` when given). The checkbox follows the viewer's state.
 * @returns {{follow: HTMLInputElement, reset: HTMLButtonElement, dispose: () => void}}
 */
export function mountViewControls(viewer, parent, { before = null, idPrefix = 'view' } = {}) {
  const follow = el('input', { type: 'checkbox', id: `${idPrefix}-follow` });
  follow.checked = Boolean(viewer.followRoot);
  follow.addEventListener('change', () => viewer.setFollowRoot(follow.checked));
  const reset = el('button', { type: 'button', class: 'btn', id: `${idPrefix}-reset`, title: 'Frame the whole take', text: 'Reset view' });
  reset.addEventListener('click', () => viewer.frameCamera());
  const toggle = el('label', { class: 'toggle', title: 'Camera follows the root on the floor' }, follow, ' Follow root');
  parent.insertBefore(toggle, before);
  parent.insertBefore(reset, before);
  const body = mountBodyToggle(viewer, parent, { before, idPrefix });
  const off = viewer.on('state', (s) => {
    follow.checked = Boolean(s.followRoot);
  });
  return {
    follow,
    reset,
    dispose: () => {
      off();
      body.dispose();
      toggle.remove();
      reset.remove();
    },
  };
}
