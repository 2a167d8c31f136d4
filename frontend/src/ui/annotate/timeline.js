/**
 * The annotation timeline's elements (from lanes.js's timelineModel) and its pointer input:
 * click a block to select it, a segment to go to it, a track to seek; drag on a body-region
 * row to mark a span there (experts only).
 */
import { el, setChildren } from '../dom.js';
import { BODY_REGIONS } from '../effort.js';
import { xToFrame } from '../timeline.js';
import { playheadLeft } from './lanes.js';

function trackRow(kind, label, children, { region = null, active = false, lanes = 1, sub = '' } = {}) {
  return el(
    'div',
    { class: `tl-row tl-${kind}${active ? ' is-active' : ''}`, dataset: region ? { region } : {}, style: `--lanes:${lanes}` },
    el('div', { class: 'tl-label' }, el('span', { class: 'tl-label-text', text: label }), sub ? el('span', { class: 'tl-label-sub', text: sub }) : null),
    el('div', { class: 'tl-track', dataset: { kind, ...(region ? { region } : {}) } }, ...children),
  );
}

const SVG_NS = 'http://www.w3.org/2000/svg';

function svgEl(tag, attrs = {}, ...children) {
  const node = document.createElementNS(SVG_NS, tag);
  for (const [k, v] of Object.entries(attrs)) if (v !== undefined && v !== null) node.setAttribute(k, String(v));
  node.append(...children);
  return node;
}

/**
 * The machine suggestion's lane (lanes.js suggestionLane): a caption that says whose it is and
 * that it is not an expert annotation, the four factor curves over a dashed, hatched track
 * (click seeks, as on the ruler; no marking here), and "Copy into my annotation".
 */
function suggestionRow(sug, onCopy) {
  const svg = svgEl(
    'svg',
    { class: 'tl-sug-svg', viewBox: sug.viewBox, preserveAspectRatio: 'none', 'aria-hidden': 'true' },
    svgEl('line', { class: 'tl-sug-zero', x1: 0, x2: 1000, y1: sug.zeroY, y2: sug.zeroY, 'vector-effect': 'non-scaling-stroke' }),
    ...sug.curves.map((c) => svgEl('path', { class: 'tl-sug-curve', d: c.d, stroke: c.color, 'data-factor': c.key, 'vector-effect': 'non-scaling-stroke' })),
  );
  return el(
    'div',
    { class: 'tl-row tl-suggestion', id: 'tl-suggestion', role: 'group', 'aria-label': sug.label, dataset: { suggestion: String(sug.id ?? '') } },
    el('div', { class: 'tl-label' }, el('span', { class: 'tl-label-text', text: 'Model' }), el('span', { class: 'tl-label-sub', text: 'suggestion' })),
    el(
      'div',
      { class: 'tl-sug-body' },
      el(
        'div',
        { class: 'tl-sug-caption' },
        el('span', { class: 'tl-sug-title', id: 'tl-suggestion-label', text: sug.label }),
        el('ul', { class: 'tl-sug-legend', 'aria-label': 'Factor colours' }, sug.legend.map((l) => el('li', {}, el('span', { class: 'tl-sug-swatch', style: `--c:${l.color}` }), l.label))),
        sug.summary ? el('span', { class: 'tl-sug-summary muted', text: sug.summary }) : null,
        el('span', { class: 'spacer' }),
        sug.canCopy
          ? el('button', {
              type: 'button',
              class: 'btn btn-small tl-sug-copy',
              id: 'btn-copy-suggestion',
              title: 'Pre-fill the editor with the mean suggested value per factor over the selected span (or the whole take), rounded to 0.1; nothing is saved until you save',
              text: 'Copy into my annotation',
              onclick: () => onCopy?.(),
            })
          : null,
      ),
      el('div', { class: 'tl-track tl-sug-track', dataset: { kind: 'suggestion' }, title: sug.title }, svg),
    ),
  );
}

function liveElement(live) {
  return live ? el('div', { class: `tl-live${live.open ? ' is-open' : ''}`, id: 'tl-live', style: live.style }) : null;
}

/**
 * Draws the timeline into `root`.
 * @param {HTMLElement} root
 * @param {object} m timelineModel(...)
 * @param {{canAnnotate: boolean, note: {text: string}|null, onMarkRegion: (region: string) => void,
 *          onCopySuggestion?: () => void}} opts
 */
export function renderTimeline(root, m, { canAnnotate, note = null, onMarkRegion, onCopySuggestion = null }) {
  const ticks = m.ruler.map((t) => el('div', { class: t.end ? 'tl-tick tl-tick-end' : 'tl-tick', style: t.style }, el('span', { text: `${t.frame}` }), el('span', { class: 'tl-tick-s', text: t.seconds })));
  const rows = [trackRow('ruler', 'Frame', ticks)];
  const segs = m.segments.map((s) =>
    el('button', { type: 'button', class: `tl-seg${s.selected ? ' is-selected' : ''}`, style: s.style, title: s.title, dataset: { segment: String(s.id) }, tabindex: '-1' }, el('span', { text: s.name })),
  );
  rows.push(trackRow('segments', 'Segments', segs.length ? segs : [el('span', { class: 'tl-empty', text: m.segmentsEmpty })]));
  const dis = m.disagreements;
  if (dis.items.length) {
    rows.push(trackRow('disagree', 'Disagreement', dis.items.map((d) => el('div', { class: 'tl-dis', style: d.style, title: d.title }, el('span', { text: d.label }))), { lanes: dis.lanes, sub: dis.sub }));
  }
  for (const r of m.regions) {
    const blocks = r.blocks.map((b) =>
      el(
        'button',
        { type: 'button', tabindex: '-1', class: `tl-ann${b.own ? ' is-own' : ' is-other'}${b.selected ? ' is-selected' : ''}`, style: b.style, dataset: { annotation: String(b.id) }, title: b.title },
        el('span', { class: 'tl-ann-text', text: b.text }),
      ),
    );
    rows.push(trackRow('region', r.label, [...blocks, liveElement(r.live)], { region: r.region, active: r.active, lanes: r.lanes, sub: r.sub }));
  }
  if (m.regions.length === 0) {
    rows.push(el('div', { class: 'tl-row tl-placeholder' }, el('div', { class: 'tl-label' }), el('div', { class: 'tl-track tl-empty', text: m.empty })));
  }
  if (m.suggestion) rows.push(suggestionRow(m.suggestion, onCopySuggestion));
  const head = el(
    'div',
    { class: 'tl-head' },
    el('h2', { text: 'Annotations' }),
    el('span', { class: 'muted', text: m.summary }),
    el('ul', { class: 'tl-legend' }, m.legend.map((l) => el('li', {}, el('span', { class: 'tl-swatch', style: `--c:${l.color}` }), l.label))),
    el('span', { class: 'spacer' }),
    canAnnotate
      ? el(
          'label',
          { class: 'field' },
          el('span', { class: 'field-label', text: 'Mark on' }),
          el(
            'select',
            { id: 'mark-region', 'aria-label': 'Body region for new marks', onchange: (e) => onMarkRegion(e.target.value) },
            BODY_REGIONS.map((r) => el('option', { value: r.key, text: r.label, selected: r.key === m.markRegion })),
          ),
        )
      : null,
  );
  setChildren(
    root,
    head,
    el('div', { class: 'tl-body', id: 'tl-body' }, ...rows, el('div', { class: 'tl-playhead', id: 'tl-playhead' })),
    m.othersHidden ? el('p', { class: 'tl-note muted', text: 'Only your own annotations are shown: nobody else has annotated this take yet, or a panel you sit on is open and keeps the others’ hidden (blind annotation).' }) : null,
    note ? el('p', { class: 'tl-note tl-locked', id: 'tl-locked', role: 'status', text: note.text }) : null,
  );
}

/** Moves the playhead; while a mark grows, the live span follows (false: redraw needed). */
export function movePlayhead(root, frame, frameCount, live = undefined) {
  const head = root.querySelector('#tl-playhead');
  if (!head) return true;
  head.style.left = playheadLeft(frame, frameCount);
  if (live === undefined) return true;
  const box = root.querySelector('#tl-live');
  if (!box || !live) return false;
  box.setAttribute('style', live.style);
  return true;
}

/**
 * Pointer input on the timeline. `page` answers: frameCount(), canAnnotate(), ready(),
 * selectAnnotation(id), selectSegment(id), seek(frame, {pause}), dragStart(region, frame),
 * dragMove(frame) and dragEnd(region). A click on a row without a drag seeks and pauses.
 */
export function bindTimeline(root, page) {
  let drag = null;
  // The timeline re-renders while dragging, so frames come from the rect taken at pointerdown.
  const frameAt = (rect, e) => xToFrame(e.clientX - rect.left, rect.width, page.frameCount());
  const onMove = (e) => {
    if (!drag) return;
    const frame = frameAt(drag.rect, e);
    if (drag.kind === 'region' && page.canAnnotate()) {
      if (!drag.moved && Math.abs(e.clientX - drag.x) < 4) return;
      if (!drag.moved) {
        drag.moved = true;
        page.dragStart(drag.region, drag.frame);
      }
      page.dragMove(frame);
    } else {
      page.seek(frame);
    }
  };
  const onUp = (e) => {
    window.removeEventListener('pointermove', onMove);
    window.removeEventListener('pointerup', onUp);
    window.removeEventListener('pointercancel', onUp);
    if (!drag) return;
    const d = drag;
    drag = null;
    if (d.kind !== 'region' || !page.canAnnotate()) return;
    if (d.moved) page.dragEnd(d.region);
    else page.seek(frameAt(d.rect, e), { pause: true });
  };
  root.addEventListener('pointerdown', (e) => {
    if (e.button !== 0 || !page.ready()) return;
    const ann = e.target.closest('.tl-ann');
    if (ann) {
      page.selectAnnotation(Number(ann.dataset.annotation));
      return;
    }
    const seg = e.target.closest('.tl-seg');
    if (seg) {
      page.selectSegment(Number(seg.dataset.segment));
      return;
    }
    const track = e.target.closest('.tl-track');
    if (!track || !track.dataset.kind) return;
    e.preventDefault();
    const rect = track.getBoundingClientRect();
    const frame = frameAt(rect, e);
    drag = { rect, x: e.clientX, frame, region: track.dataset.region, kind: track.dataset.kind, moved: false };
    window.addEventListener('pointermove', onMove);
    window.addEventListener('pointerup', onUp);
    window.addEventListener('pointercancel', onUp);
    if (drag.kind !== 'region' || !page.canAnnotate()) page.seek(frame, { pause: true });
  });
}
