/**
 * The annotation timeline's elements (from lanes.js's timelineModel) and its pointer input:
 * click a block to select it, a segment to go to it, a track to seek; drag on a body-region
 * row to mark a span there (experts only).
 */
import { el, setChildren } from '../dom.js';
import { BODY_REGIONS } from '../effort.js';
import { playheadLeft } from './lanes.js';
import { ZOOM_STEP, centreView, scrollView, snapEdge, viewSpan, xToCoord, xToViewFrame, zoomView } from './view.js';

/** Drag handles on both ends of an editable block (annotation or segment). */
function edgeHandles(editable) {
  return editable
    ? [el('span', { class: 'tl-edge tl-edge-start', dataset: { edge: 'start' }, title: 'Drag to move the start (snaps to frames)' }), el('span', { class: 'tl-edge tl-edge-end', dataset: { edge: 'end' }, title: 'Drag to move the end (snaps to frames)' })]
    : [];
}

/** The whole take in one strip: every annotation and segment, and the view's box to drag. */
function minimapRow(mm) {
  return el(
    'div',
    { class: 'tl-row tl-minimap-row' },
    el('div', { class: 'tl-label' }, el('span', { class: 'tl-label-text', text: 'Whole take' })),
    el(
      'div',
      { class: 'tl-minimap', id: 'tl-minimap', title: 'The whole take: click or drag to move the view' },
      ...mm.segments.map((x) => el('div', { class: 'tl-mm-seg', style: x.style })),
      ...mm.marks.map((x) => el('div', { class: `tl-mm-mark${x.own ? ' is-own' : ''}`, style: x.style })),
      el('div', { class: 'tl-mm-window', id: 'tl-mm-window', style: mm.window }),
    ),
  );
}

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
 * A lane under the tiers that draws curves: its label, a caption line (`caption`: elements) and
 * the track holding the SVG. `attrs` are the row's own (id, class, aria-label, dataset).
 */
function curveLaneRow(attrs, [label, sub], caption, track) {
  return el(
    'div',
    { role: 'group', ...attrs, class: `tl-row ${attrs.class}` },
    el('div', { class: 'tl-label' }, el('span', { class: 'tl-label-text', text: label }), el('span', { class: 'tl-label-sub', text: sub })),
    el('div', { class: 'tl-sug-body' }, el('div', { class: 'tl-sug-caption' }, ...caption), track),
  );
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
  return curveLaneRow(
    { class: 'tl-suggestion', id: 'tl-suggestion', 'aria-label': sug.label, dataset: { suggestion: String(sug.id ?? '') } },
    ['Model', 'suggestion'],
    [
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
    ],
    el('div', { class: 'tl-track tl-sug-track', dataset: { kind: 'suggestion' }, title: sug.title }, svg),
  );
}

/**
 * The motion curves lane (curves.js curvesLane): speed and acceleration of the chosen region or
 * joint over the view, each scaled to its largest value on the take, with the values at the
 * playhead; the menu picks the region or joint.
 */
function curvesRow(c, onChoice) {
  const option = (o) => el('option', { value: o.value, text: o.label, selected: o.value === c.choice });
  const svg = svgEl(
    'svg',
    { class: 'tl-curves-svg', viewBox: c.viewBox, preserveAspectRatio: 'none', 'aria-hidden': 'true' },
    svgEl('path', { class: 'tl-curve tl-curve-speed', d: c.speed.d, 'vector-effect': 'non-scaling-stroke' }),
    svgEl('path', { class: 'tl-curve tl-curve-accel', d: c.accel.d, 'vector-effect': 'non-scaling-stroke' }),
  );
  return curveLaneRow(
    { class: 'tl-curves', id: 'tl-curves', 'aria-label': `Motion curves of ${c.label}` },
    ['Motion', 'curves'],
    [
      el(
        'select',
        { id: 'tl-curves-choice', 'aria-label': 'Region or joint of the motion curves', onchange: (e) => onChoice?.(e.target.value) },
        el('optgroup', { label: 'Body regions (mean of their joints)' }, c.choices.regions.map(option)),
        el('optgroup', { label: 'Joints' }, c.choices.joints.map(option)),
      ),
      el(
        'ul',
        { class: 'tl-sug-legend', 'aria-label': 'Curves' },
        el('li', {}, el('span', { class: 'tl-sug-swatch tl-swatch-speed' }), `speed (top ${c.speed.max})`),
        el('li', {}, el('span', { class: 'tl-sug-swatch tl-swatch-accel' }), `acceleration (top ${c.accel.max})`),
      ),
      el('span', { class: 'spacer' }),
      el('span', { class: 'tl-curves-now muted', id: 'tl-curves-now', text: `at the playhead: ${c.speed.now} · ${c.accel.now}` }),
    ],
    el('div', { class: 'tl-track tl-curves-track', dataset: { kind: 'curves' }, title: 'Speed and acceleration of the chosen region or joint, from the take\u2019s world positions' }, svg),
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
export function renderTimeline(root, m, { canAnnotate, note = null, onMarkRegion, onCopySuggestion = null, onZoom = null, onLoop = null, onCurveChoice = null, extraRows = [] }) {
  const ticks = m.ruler.map((t) => el('div', { class: t.end ? 'tl-tick tl-tick-end' : 'tl-tick', style: t.style }, el('span', { text: `${t.frame}` }), el('span', { class: 'tl-tick-s', text: t.seconds })));
  const loop = m.loop ? el('div', { class: 'tl-loop', id: 'tl-loop', style: m.loop.style, title: m.loop.label }) : null;
  const rows = [trackRow('ruler', 'Frame', [loop, ...ticks])];
  const segs = m.segments
    .filter((s) => s.visible !== false)
    .map((s) =>
      el(
        'button',
        { type: 'button', class: `tl-seg${s.selected ? ' is-selected' : ''}${s.looped ? ' is-looped' : ''}`, style: s.style, title: s.title, dataset: { segment: String(s.id) }, tabindex: '-1' },
        el('span', { text: s.name }),
        ...edgeHandles(s.editable),
      ),
    );
  rows.push(trackRow('segments', 'Segments', segs.length || m.segments.length ? segs : [el('span', { class: 'tl-empty', text: m.segmentsEmpty })]));
  const dis = m.disagreements;
  if (dis.items.length) {
    rows.push(trackRow('disagree', 'Disagreement', dis.items.map((d) => el('div', { class: 'tl-dis', style: d.style, title: d.title }, el('span', { text: d.label }))), { lanes: dis.lanes, sub: dis.sub }));
  }
  for (const r of m.regions) {
    const blocks = r.blocks
      .filter((b) => b.visible !== false)
      .map((b) =>
        el(
          'button',
          { type: 'button', tabindex: '-1', class: `tl-ann${b.own ? ' is-own' : ' is-other'}${b.selected ? ' is-selected' : ''}`, style: b.style, dataset: { annotation: String(b.id) }, title: b.title },
          el('span', { class: 'tl-ann-text', text: b.text }),
          ...edgeHandles(b.editable),
        ),
      );
    rows.push(trackRow('region', r.label, [...blocks, liveElement(r.live)], { region: r.region, active: r.active, lanes: r.lanes, sub: r.sub }));
  }
  if (m.regions.length === 0) {
    rows.push(el('div', { class: 'tl-row tl-placeholder' }, el('div', { class: 'tl-label' }), el('div', { class: 'tl-track tl-empty', text: m.empty })));
  }
  if (m.suggestion) rows.push(suggestionRow(m.suggestion, onCopySuggestion));
  if (m.curves) rows.push(curvesRow(m.curves, onCurveChoice));
  for (const row of extraRows) rows.push(row);
  const head = el(
    'div',
    { class: 'tl-head' },
    el('h2', { text: 'Annotations' }),
    el('span', { class: 'muted', text: m.summary }),
    el('ul', { class: 'tl-legend' }, m.legend.map((l) => el('li', {}, el('span', { class: 'tl-swatch', style: `--c:${l.color}` }), l.label))),
    el('span', { class: 'spacer' }),
    el(
      'div',
      { class: 'tl-zoom', role: 'group', 'aria-label': 'Timeline zoom' },
      el('button', { type: 'button', class: 'btn btn-small btn-icon', id: 'tl-zoom-out', title: 'Zoom out (−, or the wheel over the timeline)', 'aria-label': 'Zoom out', text: '−', onclick: () => onZoom?.(-1) }),
      el('span', { class: 'tl-zoom-label muted', id: 'tl-zoom-label', text: m.zoom?.label ?? '' }),
      el('button', { type: 'button', class: 'btn btn-small btn-icon', id: 'tl-zoom-in', title: 'Zoom in (+, or the wheel / pinch over the timeline)', 'aria-label': 'Zoom in', text: '+', onclick: () => onZoom?.(1) }),
      el('button', { type: 'button', class: 'btn btn-small', id: 'tl-zoom-fit', title: 'Show the whole take (\\)', text: 'Fit', disabled: !m.zoom?.zoomed, onclick: () => onZoom?.(0) }),
    ),
    el('button', {
      type: 'button',
      class: `btn btn-small${m.loop ? ' is-active' : ''}`,
      id: 'btn-loop',
      'aria-pressed': String(Boolean(m.loop)),
      title: 'Loop playback over the selected annotation, the draft span or the selected segment (L)',
      text: m.loop ? `⟲ ${m.loop.label}` : '⟲ Loop',
      onclick: () => onLoop?.(),
    }),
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
    m.minimap ? el('div', { class: 'tl-body tl-mm-body' }, minimapRow(m.minimap)) : null,
    m.othersHidden ? el('p', { class: 'tl-note muted', text: 'Only your own annotations are shown: nobody else has annotated this take yet, or a panel you sit on is open and keeps the others’ hidden (blind annotation).' }) : null,
    note ? el('p', { class: 'tl-note tl-locked', id: 'tl-locked', role: 'status', text: note.text }) : null,
  );
}

/** Moves the playhead; while a mark grows, the live span follows (false: redraw needed). */
export function movePlayhead(root, frame, view, live = undefined) {
  const head = root.querySelector('#tl-playhead');
  if (!head) return true;
  const left = playheadLeft(frame, view);
  head.hidden = left === null;
  if (left !== null) head.style.left = left;
  if (live === undefined) return true;
  const box = root.querySelector('#tl-live');
  if (!box || !live) return false;
  box.setAttribute('style', live.style);
  return true;
}

/**
 * Pointer input on the timeline. `page` answers: frameCount(), canAnnotate(), ready(),
 * view(), setView(view), selectAnnotation(id), selectSegment(id), seek(frame, {pause}),
 * dragStart(region, frame), dragMove(frame), dragEnd(region), and for a dragged edge
 * edgeMove({kind, id, edge}, boundary) and edgeEnd({kind, id, edge}). A click on a row
 * without a drag seeks and pauses. The wheel (and a trackpad pinch, which arrives as a wheel
 * with Ctrl) zooms about the pointer; Shift+wheel or a sideways swipe scrolls; two fingers on
 * a touch screen pinch; the minimap moves the view.
 */
export function bindTimeline(root, page) {
  let drag = null;
  // The timeline re-renders while dragging, so frames come from the rect taken at pointerdown.
  const frameAt = (rect, e) => xToViewFrame(e.clientX - rect.left, rect.width, drag?.view ?? page.view(), page.frameCount());
  const touches = new Map();
  let pinch = null;
  const onMove = (e) => {
    if (!drag) return;
    if (drag.kind === 'minimap') {
      page.setView(centreView(page.view(), page.frameCount(), ((e.clientX - drag.rect.left) / drag.rect.width) * page.frameCount()));
      return;
    }
    if (drag.kind === 'edge') {
      if (!drag.moved && Math.abs(e.clientX - drag.x) < 2) return;
      drag.moved = true;
      page.edgeMove(drag.target, snapEdge(e.clientX - drag.rect.left, drag.rect.width, drag.view, page.frameCount()));
      return;
    }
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
    if (d.kind === 'edge') {
      if (d.moved) page.edgeEnd(d.target);
      else if (d.target.kind === 'annotation') page.selectAnnotation(d.target.id);
      return;
    }
    if (d.kind !== 'region' || !page.canAnnotate()) return;
    if (d.moved) page.dragEnd(d.region);
    else page.seek(frameAt(d.rect, e), { pause: true });
  };
  const listen = () => {
    window.addEventListener('pointermove', onMove);
    window.addEventListener('pointerup', onUp);
    window.addEventListener('pointercancel', onUp);
  };
  root.addEventListener('pointerdown', (e) => {
    if (e.pointerType === 'touch') {
      touches.set(e.pointerId, e.clientX);
      if (touches.size === 2) {
        const track = e.target.closest('.tl-track');
        const xs = [...touches.values()];
        drag = null;
        if (track) pinch = { rect: track.getBoundingClientRect(), dist: Math.abs(xs[0] - xs[1]) || 1 };
        return;
      }
    }
    if (e.button !== 0 || !page.ready()) return;
    const mm = e.target.closest('#tl-minimap');
    if (mm) {
      e.preventDefault();
      drag = { kind: 'minimap', rect: mm.getBoundingClientRect() };
      onMove(e);
      listen();
      return;
    }
    const edge = e.target.closest('.tl-edge');
    if (edge) {
      const block = edge.closest('.tl-ann, .tl-seg');
      const track = edge.closest('.tl-track');
      if (block && track) {
        e.preventDefault();
        e.stopPropagation();
        const target = block.classList.contains('tl-ann') ? { kind: 'annotation', id: Number(block.dataset.annotation), edge: edge.dataset.edge } : { kind: 'segment', id: Number(block.dataset.segment), edge: edge.dataset.edge };
        drag = { kind: 'edge', target, rect: track.getBoundingClientRect(), view: page.view(), x: e.clientX, moved: false };
        listen();
        return;
      }
    }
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
    drag = { rect, view: page.view(), x: e.clientX, frame: 0, region: track.dataset.region, kind: track.dataset.kind, moved: false };
    const frame = frameAt(rect, e);
    drag.frame = frame;
    listen();
    if (drag.kind !== 'region' || !page.canAnnotate()) page.seek(frame, { pause: true });
  });
  const dropTouch = (e) => {
    touches.delete(e.pointerId);
    if (touches.size < 2) pinch = null;
  };
  root.addEventListener('pointerup', dropTouch);
  root.addEventListener('pointercancel', dropTouch);
  root.addEventListener('pointermove', (e) => {
    if (!touches.has(e.pointerId)) return;
    touches.set(e.pointerId, e.clientX);
    if (!pinch || touches.size !== 2) return;
    const xs = [...touches.values()];
    const dist = Math.abs(xs[0] - xs[1]) || 1;
    const view = page.view();
    const anchor = xToCoord((xs[0] + xs[1]) / 2 - pinch.rect.left, pinch.rect.width, view);
    page.setView(zoomView(view, page.frameCount(), dist / pinch.dist, anchor));
    pinch.dist = dist;
  });
  root.addEventListener(
    'wheel',
    (e) => {
      const track = e.target.closest('.tl-track, #tl-minimap');
      if (!track || !page.ready()) return;
      e.preventDefault();
      const view = page.view();
      const rect = track.getBoundingClientRect();
      const sideways = e.shiftKey || Math.abs(e.deltaX) > Math.abs(e.deltaY);
      if (sideways) {
        const px = e.shiftKey && !e.deltaX ? e.deltaY : e.deltaX;
        page.setView(scrollView(view, page.frameCount(), (px / Math.max(rect.width, 1)) * viewSpan(view)));
        return;
      }
      // A notch (about 100 px of deltaY) zooms by one step; a trackpad's small deltas by less.
      const unit = e.deltaMode === 1 ? 33 : 1;
      const factor = ZOOM_STEP ** (-(e.deltaY * unit) / 100);
      const anchor = track.id === 'tl-minimap' ? ((e.clientX - rect.left) / rect.width) * page.frameCount() : xToCoord(e.clientX - rect.left, rect.width, view);
      page.setView(zoomView(view, page.frameCount(), factor, anchor));
    },
    { passive: false },
  );
}
