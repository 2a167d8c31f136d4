/**
 * The Segments panel: the take's phrase components with rename / delete for those who may,
 * and "Split at frame N" at the playhead. Who may edit and what a split names are pure.
 */
import { el, setChildren } from '../dom.js';
import { nextSegmentName, splitPlan } from '../timeline.js';

/**
 * Whether the signed-in user may rename or delete a segment: researchers and admins any;
 * a Laban expert only the ones they made (the server also refuses while a panel is open).
 */
export function canEditSegment(segment, me) {
  const roles = new Set(me?.roles ?? []);
  if (roles.has('researcher') || roles.has('admin')) return true;
  return roles.has('laban_expert') && Boolean(me?.username) && segment?.created_by === me.username;
}

/**
 * Names for the segments a split creates (plan.create, in time order): the typed name goes
 * to the first created piece — the one that starts earliest, i.e. frames 0..playhead when the
 * take has no segments yet — and the others get the next free default names.
 */
export function splitNames(plan, segments, typed = '') {
  const clean = String(typed ?? '').trim();
  const taken = [...segments];
  return (plan?.create ?? []).map((c, i) => {
    const name = i === 0 && clean ? clean : nextSegmentName(taken);
    taken.push({ name });
    return name;
  });
}

/** The piece of the take a split at `frame` would name, for the name field's placeholder. */
export function splitTarget(segments, frame, frameCount) {
  const plan = splitPlan(segments, frame, frameCount);
  if (plan.error) return null;
  return plan.create[0] ?? null;
}

/** The hint under the name field and its placeholder, for a split at `frame`. */
export function splitHint(segments, frame, frameCount) {
  const target = splitTarget(segments, frame, frameCount);
  return target
    ? { text: `The name goes to the new segment ${target.start_frame}–${target.end_frame}.`, placeholder: `Name for frames ${target.start_frame}–${target.end_frame}` }
    : { text: '', placeholder: nextSegmentName(segments) };
}

/**
 * Draws the panel. `on`: rename(segment, name), remove(segment), go(segment), split().
 * The status line keeps its text across redraws.
 */
export function renderSegments(root, { segments, selectedSegment, me, canSegment, frame }, on) {
  const sorted = [...segments].sort((a, b) => a.start_frame - b.start_frame);
  const status = root.querySelector('#seg-status')?.textContent ?? '';
  const rows = sorted.map((s) => {
    const mayEdit = canEditSegment(s, me);
    return el(
      'li',
      { class: `seg-item${selectedSegment === s.id ? ' is-selected' : ''}`, dataset: { segment: String(s.id) } },
      mayEdit
        ? el('input', {
            type: 'text',
            class: 'seg-name-input',
            value: s.name,
            'aria-label': `Name of segment ${s.start_frame}–${s.end_frame}`,
            onchange: (e) => on.rename(s, e.target.value),
            onkeydown: (e) => {
              if (e.key === 'Enter') e.target.blur();
            },
          })
        : el('span', { class: 'seg-name', text: s.name }),
      el('button', { type: 'button', class: 'btn btn-small seg-range', title: 'Go to the segment start', text: `${s.start_frame}–${s.end_frame}`, onclick: () => on.go(s) }),
      mayEdit ? el('button', { type: 'button', class: 'btn btn-small btn-danger', 'aria-label': `Delete segment ${s.name}`, title: 'Delete segment', text: '×', onclick: () => on.remove(s) }) : null,
    );
  });
  setChildren(
    root,
    el('div', { class: 'panel-head' }, el('h2', { id: 'segments-title', text: 'Segments' }), el('span', { class: 'muted', text: `${sorted.length} phrase component${sorted.length === 1 ? '' : 's'}` })),
    rows.length ? el('ul', { class: 'seg-list' }, rows) : el('p', { class: 'muted seg-empty', text: 'The take has no segments.' }),
    canSegment
      ? el(
          'div',
          { class: 'seg-tools' },
          el('input', { type: 'text', id: 'seg-name', placeholder: nextSegmentName(segments), 'aria-label': 'Name of the new segment', 'aria-describedby': 'seg-name-hint' }),
          el('button', { type: 'button', class: 'btn btn-small', id: 'seg-split', title: 'Split the take (or the segment under the playhead) at the current frame', onclick: () => on.split() }, `Split at frame ${frame}`),
        )
      : null,
    canSegment ? el('div', { class: 'seg-name-hint muted', id: 'seg-name-hint' }) : null,
    el('div', { class: 'muted seg-status', id: 'seg-status', role: 'status', text: status }),
  );
}

/** Keeps "Split at frame N", the hint and the placeholder on the playhead. */
export function renderSplitHint(root, segments, frame, frameCount) {
  const split = root.querySelector('#seg-split');
  if (split) split.textContent = `Split at frame ${frame}`;
  const hint = root.querySelector('#seg-name-hint');
  const input = root.querySelector('#seg-name');
  if (!hint || !input) return;
  const h = splitHint(segments, frame, frameCount);
  if (hint.textContent !== h.text) hint.textContent = h.text;
  if (input.placeholder !== h.placeholder) input.placeholder = h.placeholder;
}
