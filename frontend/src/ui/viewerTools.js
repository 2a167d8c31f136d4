// The viewer page's analysis row under the playback bar: overlay switches (trails of the
// last N seconds, local axes, foot contacts), the picked joint's speed and angle curves
// (TimeCharts synced to the playhead) and, with two takes or more, Compare: a time offset and
// a rate per take, typed or set by dragging a take's bar along the common clock. Offsets,
// rates and overlays are kept in the URL.
import { TimeChart } from '../charts/TimeChart.js';
import { jointCurves } from '../viewer/overlays.js';
import { formatTiming, globalTime, parseTiming, takeDuration, takeTime } from '../viewer/timing.js';
import { el } from './dom.js';

const OVERLAY_PARAMS = { trails: 'trails', axes: 'axes', contacts: 'contacts' };

/** Overlay switches from the URL: `trails=1.5` (seconds; 1 = on for 1 s), `axes=1`, `contacts=1`. */
export function overlaysFromParams(params) {
  const t = Number(params.get('trails'));
  return {
    trails: Number.isFinite(t) && t > 0,
    trailSeconds: Number.isFinite(t) && t > 0 ? t : 1,
    axes: params.get('axes') === '1',
    contacts: params.get('contacts') === '1',
  };
}

function writeUrl(viewer) {
  const q = new URLSearchParams(window.location.search);
  const o = viewer.overlays;
  const set = (k, v) => (v === null ? q.delete(k) : q.set(k, v));
  set(OVERLAY_PARAMS.trails, o.trails ? String(o.trailSeconds) : null);
  set(OVERLAY_PARAMS.axes, o.axes ? '1' : null);
  set(OVERLAY_PARAMS.contacts, o.contacts ? '1' : null);
  const { offsets, rates } = formatTiming(viewer.actors.map((a) => a.timing));
  set('offsets', offsets);
  set('rates', rates);
  window.history.replaceState(null, '', `${window.location.pathname}?${q.toString().replace(/%2C/g, ',').replace(/%3A/g, ':')}`);
}

/**
 * @param {import('../viewer/MotionViewer.js').MotionViewer} viewer with its takes loaded
 * @param {HTMLElement} parent where the row and the curves go (appended)
 * @param {{params: URLSearchParams, compare: boolean}} options compare: show the Compare row
 */
export function mountViewerTools(viewer, parent, { params, compare }) {
  viewer.setOverlays(overlaysFromParams(params));
  parseTiming(params.get('offsets'), params.get('rates'), viewer.actors.length).forEach((t, i) => viewer.setTiming(i, t));

  const check = (key, label, title) => {
    const input = el('input', { type: 'checkbox', id: `vt-${key}` });
    input.checked = Boolean(viewer.overlays[key]);
    input.addEventListener('change', () => {
      viewer.setOverlays({ [key]: input.checked });
      writeUrl(viewer);
    });
    return { input, label: el('label', { class: 'toggle', title }, input, ` ${label}`) };
  };
  const trails = check('trails', 'Trails', 'Fading trails of the picked joint (else hands and feet) over the last seconds');
  const seconds = el('input', { type: 'number', id: 'vt-trail-seconds', class: 'vt-number', min: '0.1', max: '10', step: '0.5', value: String(viewer.overlays.trailSeconds), 'aria-label': 'Trail length (s)' });
  seconds.addEventListener('change', () => {
    viewer.setOverlays({ trailSeconds: Number(seconds.value) });
    seconds.value = String(viewer.overlays.trailSeconds);
    writeUrl(viewer);
  });
  const axes = check('axes', 'Axes', 'Local axes of the picked joint (x red: hinge, y green: along the bone)');
  const contacts = check('contacts', 'Foot contacts', 'A ring under each planted foot (near the floor and nearly still)');

  const compareRow = compare ? el('div', { class: 'vt-compare', id: 'vt-compare' }) : null;
  const row = el(
    'div',
    { class: 'viewer-tools', id: 'viewer-tools', role: 'toolbar', 'aria-label': 'Overlays and compare' },
    el('span', { class: 'field-label', text: 'Overlays' }),
    trails.label,
    el('label', { class: 'field vt-seconds' }, seconds, el('span', { class: 'muted', text: 's' })),
    axes.label,
    contacts.label,
    el('span', { class: 'vt-keys muted', text: 'B body · A frame all · F follow body' }),
    compareRow,
  );
  const curves = el('div', { class: 'viewer-curves', id: 'viewer-curves', hidden: true });
  parent.append(row, curves);

  // ---- compare ---------------------------------------------------------------------
  const bars = [];
  const renderCompare = () => {
    if (!compareRow) return;
    const loop = Math.max(viewer.duration, 1e-6);
    viewer.actors.forEach((a, i) => {
      const b = bars[i];
      if (!b) return;
      const start = a.timing.offset;
      const length = takeDuration(a.frames, a.fps) / a.timing.rate;
      b.bar.style.left = `${(Math.max(start, 0) / loop) * 100}%`;
      b.bar.style.width = `${(Math.max(Math.min(start + length, loop) - Math.max(start, 0), 0) / loop) * 100}%`;
      if (document.activeElement !== b.offset) b.offset.value = String(Number(a.timing.offset.toFixed(3)));
      if (document.activeElement !== b.rate) b.rate.value = String(Number(a.timing.rate.toFixed(3)));
    });
  };
  if (compareRow) {
    compareRow.append(el('span', { class: 'field-label', text: 'Compare' }));
    viewer.actors.forEach((a, i) => {
      const offset = el('input', { type: 'number', class: 'vt-number', step: '0.05', id: `vt-offset-${i}`, 'aria-label': `Time offset of ${a.info.name ?? `take ${i + 1}`} (s)` });
      const rate = el('input', { type: 'number', class: 'vt-number', step: '0.05', min: '0.1', max: '10', id: `vt-rate-${i}`, 'aria-label': `Rate of ${a.info.name ?? `take ${i + 1}`}` });
      const apply = () => {
        viewer.setTiming(i, { offset: Number(offset.value), rate: Number(rate.value) });
        writeUrl(viewer);
        renderCompare();
      };
      offset.addEventListener('change', apply);
      rate.addEventListener('change', apply);
      const bar = el('div', { class: 'vt-bar', style: `background:${a.info.color}`, title: 'Drag to shift this take in time', dataset: { take: String(i) } });
      const track = el('div', { class: 'vt-track' }, bar);
      // Dragging the bar shifts the take's start: seconds per pixel from the loop at the start.
      bar.addEventListener('pointerdown', (e) => {
        e.preventDefault();
        bar.setPointerCapture?.(e.pointerId);
        const x0 = e.clientX;
        const o0 = a.timing.offset;
        const perPx = Math.max(viewer.duration, 1e-6) / Math.max(track.clientWidth, 1);
        const move = (ev) => {
          viewer.setTiming(i, { offset: Math.round((o0 + (ev.clientX - x0) * perPx) * 100) / 100 });
          renderCompare();
        };
        const up = () => {
          bar.removeEventListener('pointermove', move);
          bar.removeEventListener('pointerup', up);
          bar.removeEventListener('pointercancel', up);
          writeUrl(viewer);
        };
        bar.addEventListener('pointermove', move);
        bar.addEventListener('pointerup', up);
        bar.addEventListener('pointercancel', up);
      });
      bars.push({ bar, offset, rate });
      compareRow.append(
        el(
          'div',
          { class: 'vt-take' },
          el('span', { class: 'legend-swatch', style: `background:${a.info.color}` }),
          el('span', { class: 'vt-name', text: a.info.name ?? `take ${i + 1}` }),
          track,
          el('label', { class: 'field' }, el('span', { class: 'muted', text: 'offset' }), offset, el('span', { class: 'muted', text: 's' })),
          el('label', { class: 'field' }, el('span', { class: 'muted', text: 'rate' }), rate, el('span', { class: 'muted', text: '×' })),
        ),
      );
    });
    renderCompare();
  }

  // ---- curves of the picked joint ---------------------------------------------------
  let charts = null;
  let pickedKey = null;
  const seekTo = (t) => {
    const a = charts && viewer.actors[charts.take];
    if (a) viewer.setTime(globalTime(t, a.timing));
  };
  const localTime = () => {
    const a = charts && viewer.actors[charts.take];
    if (!a) return 0;
    return Math.min(Math.max(takeTime(viewer.time, a.timing), 0), takeDuration(a.frames, a.fps));
  };
  const showCurves = (picked) => {
    const key = picked ? `${picked.take}:${picked.point}` : null;
    if (key === pickedKey) return;
    pickedKey = key;
    charts?.speed.dispose();
    charts?.angle.dispose();
    charts = null;
    curves.hidden = !picked;
    if (!picked) return;
    const a = viewer.actors[picked.take];
    const child = a.bones.find(([q]) => q === picked.point)?.[1] ?? -1;
    const parent = a.bones.find(([, c]) => c === picked.point)?.[0] ?? -1;
    const { speed, angle } = jointCurves(a.positions, a.frames, a.points, a.fps, picked.point, parent, child, 1 / a.unitToWorld);
    const units = a.units && a.units !== 'unknown' ? a.units : 'units';
    const speedChart = new TimeChart({ title: `${picked.name}: speed`, unit: `${units}/s`, id: 'curve-speed', height: 110, onSeek: seekTo });
    const angleChart = new TimeChart({ title: `${picked.name}: angle between its bones`, unit: 'degrees', id: 'curve-angle', height: 110, onSeek: seekTo });
    curves.replaceChildren(speedChart.element, angleChart.element);
    const color = a.info.color;
    speedChart.setData([{ name: `${picked.takeName} · speed`, color, values: Array.from(speed) }], { frameTime: 1 / a.fps });
    if (parent >= 0 && child >= 0) angleChart.setData([{ name: `${picked.takeName} · ${a.names[parent]} – ${picked.name} – ${a.names[child]}`, color, values: Array.from(angle) }], { frameTime: 1 / a.fps });
    else angleChart.element.hidden = true;
    charts = { take: picked.take, point: picked.point, speed: speedChart, angle: angleChart };
    charts.speed.setTime(localTime());
    charts.angle.setTime(localTime());
  };
  const offPick = viewer.on('pick', showCurves);
  const offFrame = viewer.on('frame', () => {
    if (!charts) return;
    const t = localTime();
    charts.speed.setTime(t);
    charts.angle.setTime(t);
  });
  const offState = viewer.on('state', () => {
    renderCompare();
    trails.input.checked = viewer.overlays.trails;
    axes.input.checked = viewer.overlays.axes;
    contacts.input.checked = viewer.overlays.contacts;
  });
  writeUrl(viewer);

  return {
    row,
    curves,
    /** The charts of the picked joint (null when nothing is picked), for tests. */
    get charts() {
      return charts;
    },
    dispose() {
      offPick();
      offFrame();
      offState();
      charts?.speed.dispose();
      charts?.angle.dispose();
      row.remove();
      curves.remove();
    },
  };
}
