// The viewer's camera controls as a reusable piece: "Follow root" (the camera tracks the mean
// root on the floor) and "Reset view" (frame every take over its whole motion). The viewer
// page has them in its template; other stages (the annotation page) mount them with this.
import { el } from './dom.js';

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
  const off = viewer.on('state', (s) => {
    follow.checked = Boolean(s.followRoot);
  });
  return {
    follow,
    reset,
    dispose: () => {
      off();
      toggle.remove();
      reset.remove();
    },
  };
}
