// The playback controls every viewer page shares: play/step/camera buttons, the scrubber (which
// pauses while dragged and resumes after), the speed menu and the loop checkbox. Pages keep
// their own extra controls; the element ids are the ones the page templates use. A page whose
// template leaves out the camera button, the scrubber or the loop box (annotate) gets the rest.
import { el } from './dom.js';

export const SPEEDS = [0.1, 0.25, 0.5, 0.75, 1, 1.25, 1.5, 2, 3, 4];

export function bindTransport(viewer, { speeds = SPEEDS, byId = (id) => document.getElementById(id) } = {}) {
  byId('btn-play').addEventListener('click', () => viewer.toggle());
  byId('btn-back').addEventListener('click', () => viewer.step(-1));
  byId('btn-fwd').addEventListener('click', () => viewer.step(1));
  byId('btn-camera')?.addEventListener('click', () => viewer.frameCamera());
  const speed = byId('speed');
  speed.replaceChildren(
    ...speeds.map((s) => el('option', { value: String(s), text: `${s}×`, selected: s === 1 })),
  );
  speed.addEventListener('change', () => viewer.setSpeed(Number(speed.value)));
  byId('loop')?.addEventListener('change', (e) => viewer.setLoop(e.target.checked));
  const scrub = byId('scrubber');
  if (!scrub) return;
  let resume = false;
  scrub.addEventListener('pointerdown', () => {
    scrub.dataset.dragging = '1';
    resume = viewer.playing;
    viewer.pause();
  });
  const endDrag = () => {
    if (!scrub.dataset.dragging) return;
    delete scrub.dataset.dragging;
    if (resume) viewer.play();
    resume = false;
  };
  scrub.addEventListener('pointerup', endDrag);
  scrub.addEventListener('pointercancel', endDrag);
  scrub.addEventListener('input', () => viewer.setFrame(Number(scrub.value)));
}

// Inputs whose keys are free for playback: sliders, checkboxes and file pickers take no text.
const KEYLESS_INPUTS = ['range', 'checkbox', 'file'];

// True when a key event belongs to a text field or menu rather than to playback.
export function isTyping(target) {
  return typeof HTMLElement !== 'undefined' && target instanceof HTMLElement && (
    target.isContentEditable || target.tagName === 'TEXTAREA' || target.tagName === 'SELECT'
    || (target.tagName === 'INPUT' && !KEYLESS_INPUTS.includes(target.type)));
}

// A focused button would otherwise also "click" on the Space keyup after Space played.
export function guardSpaceKeyup(target = window) {
  target.addEventListener('keyup', (e) => {
    if (e.code === 'Space' && e.target instanceof HTMLButtonElement) e.preventDefault();
  });
}

// The playback keys every viewer page shares: Space plays/pauses, arrows step (Shift: 10
// frames), Home/End jump. Returns true when the key was one of them (and was handled).
export function handleTransportKey(viewer, e) {
  if (e.code === 'Space') {
    viewer.toggle();
  } else if (e.key === 'ArrowLeft' || e.key === 'ArrowRight') {
    viewer.step((e.key === 'ArrowLeft' ? -1 : 1) * (e.shiftKey ? 10 : 1));
  } else if (e.key === 'Home') {
    viewer.setFrame(0);
  } else if (e.key === 'End') {
    viewer.setFrame(viewer.frameCount - 1);
  } else {
    return false;
  }
  e.preventDefault();
  return true;
}
