// The playback controls every viewer page shares: play/step/camera buttons, the scrubber (which
// pauses while dragged and resumes after), the speed menu and the loop checkbox. Pages keep
// their own extra controls; the element ids are the ones the page templates use.
import { el } from './dom.js';

export const SPEEDS = [0.1, 0.25, 0.5, 0.75, 1, 1.25, 1.5, 2, 3, 4];

export function bindTransport(viewer, { speeds = SPEEDS, byId = (id) => document.getElementById(id) } = {}) {
  byId('btn-play').addEventListener('click', () => viewer.toggle());
  byId('btn-back').addEventListener('click', () => viewer.step(-1));
  byId('btn-fwd').addEventListener('click', () => viewer.step(1));
  byId('btn-camera').addEventListener('click', () => viewer.frameCamera());
  const scrub = byId('scrubber');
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
  const speed = byId('speed');
  speed.replaceChildren(
    ...speeds.map((s) => el('option', { value: String(s), text: `${s}×`, selected: s === 1 })),
  );
  speed.addEventListener('change', () => viewer.setSpeed(Number(speed.value)));
  byId('loop').addEventListener('change', (e) => viewer.setLoop(e.target.checked));
}
