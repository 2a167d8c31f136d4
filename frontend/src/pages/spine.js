import '../styles/spine.css';
import { createJob, getFrames, getJob, getMe, getSpine, getTake, listTakes } from '../api/index.js';
import { TimeChart } from '../charts/TimeChart.js';
import { badge, el } from '../ui/dom.js';
import { describeError } from '../ui/errors.js';
import { bindTransport, guardSpaceKeyup, handleTransportKey, isTyping } from '../ui/transport.js';
import { formatClock, formatCount, formatFps, sourceBadge, viewerUrl } from '../ui/format.js';
import { jobPageUrl, jobResultTake, splitError, takeExportUrl, waitForJob } from '../ui/jobs.js';
import {
  chartSeries,
  clampKnob,
  debounce,
  deformableVersions,
  isNeutral,
  KNOB,
  knobDirection,
  knobLabel,
  knobPct,
  latestOnly,
  spineFrameAt,
  noSpineAdvice,
  spinePositionsToViewer,
  takesWithSpine,
  validateSpine,
  valueDomain,
  VARIANTS,
} from '../ui/spine.js';
import { gridLabel, unitNote } from '../viewer/layout.js';
import { MotionViewer } from '../viewer/MotionViewer.js';
import { handleViewKey, mountBodyToggle } from '../ui/viewControls.js';
import { SpineOverlay } from '../viewer/SpineOverlay.js';

/**
 * Spine view (/spine/<take>/): the rigid take and its deformable version (the take whose
 * spine GET /api/takes/{id}/spine/ serves) in one MotionViewer on one clock, overlaid or
 * side by side; the spine's control points and curve over the deformable body; charts of
 * the length ratios and spine angles with a playhead; and the squash-and-stretch knob c
 * with a live preview (debounced ?c=&variant= fetch: the preview spine and the charts
 * update while the takes keep playing) and "Create exaggerated take" (spine_exaggerate).
 */

const COLORS = { rigid: '#8fa3bf', deformable: '#ffa94d', spine: '#ffe066', preview: '#f472b6' };
const PREVIEW_DEBOUNCE_MS = 220;
const CREATE_ROLES = ['researcher', 'admin'];

const ui = {
  takeId: null,
  state: 'loading', // loading | ready | no-spine | error
  error: null,
  spine: null, // neutral payload (validated)
  preview: null, // payload at ui.c (validated) or null when neutral
  previewFor: null, // {c, variant} of `preview`
  previewError: null,
  c: KNOB.neutral,
  variant: 'stable',
  fetches: [], // preview requests made: {c, variant}
  deformable: null, // {id, take, frames, actor}
  rigid: null,
  roles: null,
  creating: false,
  createdJob: null,
  createdJobState: null, // the created job's latest {state, progress, error}
  createdTake: null, // the take it made, once it succeeded
  createError: null,
  derived: null, // deformable takes made from a take without spine data (no-spine state)
  showSpine: true,
  knob: { ...KNOB }, // widened to include the take's own c when it lies outside
};

const $ = (id) => document.getElementById(id);
let viewer = null;
let overlays = { neutral: null, preview: null };
let charts = { ratios: null, angles: null };
const guard = latestOnly();
let inflight = null;


function setState(state) {
  ui.state = state;
  document.body.dataset.spineState = state;
  document.body.dataset.spineReady = String(state === 'ready');
}

function showMessage(kind, title, lines = []) {
  const box = $('viewer-message');
  box.replaceChildren(
    el('div', { class: 'viewer-message-title', text: title }),
    ...lines.map((line) => (line instanceof Node ? line : el('div', { text: line }))),
  );
  box.className = `viewer-message viewer-message-${kind}${viewer?.actors.length ? ' has-content' : ''}`;
  box.hidden = false;
}

function hideMessage() {
  $('viewer-message').hidden = true;
}

const newJobUrl = (type, take) => `/jobs/new/?type=${encodeURIComponent(type)}&take=${encodeURIComponent(take)}`;

// ---- legend, controls, HUD ------------------------------------------------------------

function legendItem(slot, role, extra = []) {
  const { id, take, frames } = slot;
  const duration = frames.frames / frames.fps;
  return el(
    'li',
    { class: 'legend-item', dataset: { take: id, role } },
    el('span', { class: 'legend-swatch', style: `background:${slot.color}` }),
    el(
      'div',
      { class: 'legend-body' },
      el('div', { class: 'legend-role', text: role }),
      el('div', { class: 'legend-name' }, el('a', { class: 'legend-link', href: viewerUrl([String(id)]), title: 'Open in the take viewer', text: take.name || `Take ${id}` }), ' ', badge(sourceBadge(frames.source || take.source))),
      el('div', { class: 'legend-meta', text: `#${id} · ${formatFps(frames.fps)} fps · ${formatCount(frames.frames)} frames · ${formatClock(duration)} · ${frames.points} points` }),
      unitNote(slot.actor) ? el('div', { class: 'legend-meta legend-units', text: unitNote(slot.actor) }) : null,
      ...extra,
    ),
  );
}

function renderLegend() {
  const items = [];
  if (ui.rigid) items.push(legendItem(ui.rigid, 'rigid'));
  if (ui.deformable) {
    const s = ui.spine;
    const extra = s
      ? [
          el('div', { class: 'legend-meta' }, el('span', { class: 'legend-swatch legend-swatch-inline', style: `background:${COLORS.spine}` }), ` spine: ${s.K} control points · ${s.S} segments${s.model !== null && s.model !== undefined ? ` · model #${s.model}` : ''}`),
          ui.preview ? el('div', { class: 'legend-meta' }, el('span', { class: 'legend-swatch legend-swatch-inline', style: `background:${COLORS.preview}` }), ` preview: ${knobLabel(ui.previewFor.c, s.neutral_c)} (${ui.previewFor.variant})`) : null,
        ]
      : [];
    extra.push(el('div', { class: 'legend-meta legend-export' }, exportLinks(ui.deformable.id, ui.deformable.take, 'legend-export')));
    items.push(legendItem(ui.deformable, ui.spine ? 'deformable' : 'take', extra));
  }
  $('take-legend').replaceChildren(...items);
  $('take-legend').hidden = items.length === 0;
}

function fitLegend() {
  const legend = $('take-legend');
  const stage = $('viewer-stage');
  if (legend.hidden || stage.clientWidth < 700) {
    viewer.setInsets({ left: 0 });
    return;
  }
  viewer.setInsets({ left: legend.getBoundingClientRect().right - stage.getBoundingClientRect().left + 8 });
}

function renderControls() {
  const s = viewer.state();
  const playBtn = $('btn-play');
  playBtn.querySelector('.label').textContent = s.playing ? 'Pause' : 'Play';
  playBtn.querySelector('.icon-play').toggleAttribute('hidden', s.playing);
  playBtn.querySelector('.icon-pause').toggleAttribute('hidden', !s.playing);
  playBtn.setAttribute('aria-pressed', String(s.playing));
  playBtn.classList.toggle('is-playing', s.playing);
  const scrub = $('scrubber');
  scrub.max = String(Math.max(s.frameCount - 1, 0));
  if (!scrub.dataset.dragging) scrub.value = String(s.frame);
  scrub.style.setProperty('--progress', `${s.frameCount > 1 ? (s.frame / (s.frameCount - 1)) * 100 : 0}%`);
  const digits = String(Math.max(s.frameCount - 1, 0)).length;
  $('frame-readout').textContent = `${String(s.frame).padStart(digits, '\u2007')} / ${Math.max(s.frameCount - 1, 0)}`;
  $('time-readout').textContent = `${formatClock(s.time, 2)} / ${formatClock(s.duration, 2)}`;
  $('speed').value = String(s.speed);
  $('loop').checked = s.loop;
  $('overlay').checked = s.layout === 'overlay';
  const none = viewer.actors.length === 0;
  for (const id of ['btn-play', 'btn-back', 'btn-fwd', 'scrubber', 'speed', 'loop', 'overlay', 'btn-camera']) $(id).disabled = none;
  $('show-rigid').disabled = !ui.rigid;
  $('show-spine').disabled = !ui.spine;
}

function updateHud() {
  const g = viewer.gridInfo;
  $('viewer-hud').textContent = viewer.actors.length
    ? `${gridLabel(g)} · ${viewer.layout === 'overlay' ? 'overlaid' : 'side by side'} · drag to orbit, right-drag to pan`
    : '';
}

// ---- spine drawing --------------------------------------------------------------------

function syncSpine() {
  if (!ui.spine) return;
  const f = spineFrameAt(viewer.time, ui.spine.frame_time, ui.spine.T);
  overlays.neutral?.showFrame(f);
  overlays.preview?.showFrame(f);
  charts.ratios?.setTime(viewer.time);
  charts.angles?.setTime(viewer.time);
}

function toViewer(payload) {
  const { frames, actor } = ui.deformable;
  // The actor's scale, not the unit's: every take is added before the overlays are built, so
  // it is final (a take of unknown unit beside a known one is drawn at the other's height).
  return spinePositionsToViewer(payload.positions, { units: frames.units, up: frames.up, scale: actor?.unitToWorld });
}

function buildOverlays() {
  const actor = ui.deformable.actor;
  const radius = actor.jointRadius * 1.1;
  overlays.neutral = new SpineOverlay({ parents: ui.spine.points.parents, radius, color: COLORS.spine });
  overlays.neutral.setData(toViewer(ui.spine), ui.spine.T);
  actor.group.add(overlays.neutral.group);
  overlays.preview = new SpineOverlay({ parents: ui.spine.points.parents, radius: radius * 1.05, color: COLORS.preview, renderOrder: 12 });
  overlays.preview.setVisible(false);
  actor.group.add(overlays.preview.group);
}

function applySpineVisibility() {
  const previewOn = Boolean(ui.preview);
  overlays.neutral?.setVisible(ui.showSpine);
  overlays.preview?.setVisible(ui.showSpine && previewOn);
  // With a preview on top, the neutral spine stays as a faint reference.
  if (overlays.neutral) {
    overlays.neutral.pointMaterial.opacity = previewOn ? 0.4 : 1;
    overlays.neutral.tubeMaterial.opacity = previewOn ? 0.4 : 1;
  }
  viewer.render();
}

function buildCharts() {
  const box = $('spine-charts');
  const onSeek = (t) => viewer.setTime(t);
  charts.ratios = new TimeChart({ id: 'chart-length-ratios', title: 'Length ratios per segment', unit: 'ratio to rest length', onSeek });
  charts.angles = new TimeChart({ id: 'chart-angles', title: 'Spine angles per segment', unit: 'degrees', onSeek });
  box.replaceChildren(charts.ratios.element, charts.angles.element);
  renderCharts();
}

function renderCharts() {
  const neutral = ui.spine;
  const shown = ui.preview ?? neutral;
  for (const [chart, key] of [
    [charts.ratios, 'length_ratios'],
    [charts.angles, 'angles'],
  ]) {
    const series = chartSeries(shown, key);
    const reference = ui.preview ? chartSeries(neutral, key).map((s) => ({ ...s, color: '#98a2b3' })) : [];
    chart.setData(series, { frameTime: neutral.frame_time, reference, yDomain: valueDomain(series, reference) });
    chart.setTime(viewer.time);
  }
}

// ---- the knob -------------------------------------------------------------------------

function renderKnob() {
  const neutral = ui.spine?.neutral_c ?? KNOB.neutral;
  const slider = $('knob-slider');
  if (!slider.dataset.dragging) slider.value = String(ui.c);
  slider.style.setProperty('--knob-pos', `${knobPct(ui.c, ui.knob)}%`);
  slider.style.setProperty('--neutral-pos', `${knobPct(neutral, ui.knob)}%`);
  slider.setAttribute('aria-valuetext', knobLabel(ui.c, neutral));
  const value = $('knob-value');
  value.textContent = knobLabel(ui.c, neutral);
  value.dataset.direction = knobDirection(ui.c, neutral);
  $('variant').value = ui.variant;
  $('btn-neutral').disabled = isNeutral(ui.c, neutral);
  const status = $('knob-status');
  const parts = [];
  if (inflight) parts.push(el('span', { class: 'muted', text: `Loading preview c = ${ui.c}…` }));
  else if (ui.previewError) parts.push(el('span', { class: 'is-error', text: `Preview failed: ${ui.previewError}` }));
  if (ui.createdJob) parts.push(createdJobStatus());
  if (ui.createError) parts.push(el('span', { class: 'is-error', text: ui.createError }));
  status.replaceChildren(...parts);
  const btn = $('btn-create');
  const allowed = ui.roles === null || ui.roles.some((r) => CREATE_ROLES.includes(r));
  btn.disabled = ui.creating || !allowed || !ui.spine;
  btn.title = allowed ? `Run spine_exaggerate on take #${ui.takeId} with c = ${ui.c} (${ui.variant})` : 'Creating takes needs the researcher or admin role';
}

function exportLinks(id, take, prefix = 'export') {
  const links = [];
  if (take?.kind !== 'markers') links.push(el('a', { class: 'export-link', id: `${prefix}-bvh`, href: takeExportUrl(id, 'bvh'), download: '', text: 'BVH' }));
  if (take?.kind !== 'markers') links.push(el('a', { class: 'export-link', id: `${prefix}-glb`, href: takeExportUrl(id, 'glb'), download: '', title: 'glTF (.glb) with a body mesh', text: 'glTF' }));
  links.push(el('a', { class: 'export-link', id: `${prefix}-csv`, href: takeExportUrl(id, 'csv'), download: '', text: 'CSV' }));
  return el('span', { class: 'export-links' }, 'Export ', links);
}

function createdJobStatus() {
  const job = ui.createdJobState;
  const state = job?.state ?? 'queued';
  const link = el('a', { id: 'created-job-link', href: jobPageUrl(ui.createdJob), text: `Job #${ui.createdJob}` });
  if (state === 'succeeded' && ui.createdTake) {
    const id = ui.createdTake;
    return el(
      'span',
      { class: 'created-done', id: 'created-done' },
      link,
      ' done → take ',
      el('a', { id: 'created-take-viewer', href: viewerUrl([id]), title: 'Open the new take in the viewer', text: `#${id}` }),
      ' · ',
      el('a', { id: 'created-take-spine', href: `/spine/${encodeURIComponent(id)}/`, text: 'spine view' }),
      ' · ',
      exportLinks(id, null, 'created-export'),
    );
  }
  if (state === 'failed' || state === 'cancelled') {
    const first = splitError(job?.error || job?.message || '').headline;
    return el('span', { class: 'is-error' }, link, ` ${state}${first ? `: ${first}` : ''}`);
  }
  const pct = Number.isFinite(Number(job?.progress)) && state === 'running' ? ` ${Math.round(Number(job.progress) * 100)}%` : '';
  return el('span', {}, link, ` ${state}${pct}: spine_exaggerate…`);
}

function buildKnob() {
  const slider = $('knob-slider');
  slider.min = String(ui.knob.min);
  slider.max = String(ui.knob.max);
  slider.step = String(ui.knob.step);
  const neutral = ui.spine?.neutral_c ?? KNOB.neutral;
  const marks = [
    el('div', { class: 'knob-end knob-end-low', text: '◀ diminish' }),
    el('div', { class: 'knob-mark', style: `left:${knobPct(neutral, ui.knob)}%`, title: `c = ${neutral} reproduces the input` }, el('span', { text: `neutral ${neutral}` })),
    el('div', { class: 'knob-end knob-end-high', text: 'exaggerate ▶' }),
    ...[...new Set([ui.knob.min, 1, 1.5, 2, ui.knob.max])].map((v) => el('div', { class: 'knob-tick', style: `left:${knobPct(v, ui.knob)}%` }, el('span', { text: String(v) }))),
  ];
  $('knob-scale').replaceChildren(...marks);
  $('variant').replaceChildren(...VARIANTS.map((v) => el('option', { value: v.value, text: v.label })));
  if (ui.spine?.variant && VARIANTS.some((v) => v.value === ui.spine.variant)) ui.variant = ui.spine.variant;

  const schedule = debounce(() => refreshPreview(), PREVIEW_DEBOUNCE_MS);
  ui.schedulePreview = schedule;
  slider.addEventListener('input', () => {
    ui.c = clampKnob(slider.value, ui.knob);
    renderKnob();
    schedule();
  });
  slider.addEventListener('pointerdown', () => {
    slider.dataset.dragging = '1';
  });
  const endDrag = () => {
    delete slider.dataset.dragging;
    renderKnob();
  };
  slider.addEventListener('pointerup', endDrag);
  slider.addEventListener('pointercancel', endDrag);
  slider.addEventListener('change', () => schedule.flush());
  $('variant').addEventListener('change', (e) => {
    ui.variant = e.target.value;
    renderKnob();
    schedule();
    schedule.flush();
  });
  $('btn-neutral').addEventListener('click', () => setC(neutral, { now: true }));
  $('btn-create').addEventListener('click', () => createExaggerated());
  $('spine-panel').hidden = false;
  renderKnob();
}

function setC(c, { now = false } = {}) {
  ui.c = clampKnob(c, ui.knob);
  renderKnob();
  ui.schedulePreview?.();
  if (now) ui.schedulePreview?.flush();
  return ui.c;
}

/** Fetch the spine at the current c (or drop the preview at neutral) and apply it. */
async function refreshPreview() {
  const neutral = ui.spine.neutral_c ?? KNOB.neutral;
  inflight?.abort();
  inflight = null;
  const ticket = guard.next();
  ui.previewError = null;
  if (isNeutral(ui.c, neutral)) {
    ui.preview = null;
    ui.previewFor = null;
    applyPreview();
    return;
  }
  const want = { c: ui.c, variant: ui.variant };
  const controller = new AbortController();
  inflight = controller;
  ui.fetches.push(want);
  renderKnob();
  try {
    const data = validateSpine(await getSpine(ui.takeId, { ...want, signal: controller.signal }));
    if (!guard.isCurrent(ticket)) return;
    if (data.T !== ui.spine.T || data.K !== ui.spine.K || data.S !== ui.spine.S) throw new Error(`the preview has ${data.T} x ${data.K} points and ${data.S} segments; the spine has ${ui.spine.T} x ${ui.spine.K} and ${ui.spine.S}`);
    ui.preview = data;
    ui.previewFor = want;
  } catch (err) {
    if (err?.name === 'AbortError' || !guard.isCurrent(ticket)) return;
    ui.previewError = describeError(err);
  } finally {
    if (inflight === controller) inflight = null;
  }
  if (guard.isCurrent(ticket)) applyPreview();
}

function applyPreview() {
  if (ui.preview) overlays.preview.setData(toViewer(ui.preview), ui.preview.T);
  applySpineVisibility();
  syncSpine();
  renderCharts();
  renderLegend();
  renderKnob();
  viewer.render();
}

async function createExaggerated() {
  if (ui.creating) return null;
  ui.creating = true;
  ui.createError = null;
  renderKnob();
  ui.createdJobState = null;
  ui.createdTake = null;
  try {
    // The live preview is the spine's; limbs and the rig apply to the created take.
    const limbs = $('limbs').checked;
    const rig = $('rig').value;
    const res = await createJob('spine_exaggerate', { take: Number(ui.takeId), c: ui.c, variant: ui.variant, limbs, rig });
    ui.createdJob = res?.job ?? res?.id ?? null;
    ui.createdJobState = res && typeof res === 'object' && res.state ? res : null;
  } catch (err) {
    ui.createError = `Could not create the job: ${describeError(err)}`;
  }
  ui.creating = false;
  renderKnob();
  // The job usually takes about a second: follow it to the take it makes.
  if (ui.createdJob !== null) followCreatedJob(ui.createdJob);
  return ui.createdJob;
}

let following = null;

async function followCreatedJob(id) {
  following?.abort(); // a newer job replaces the one followed so far
  const controller = new AbortController();
  following = controller;
  try {
    return await waitForJob(id, {
      getJob,
      signal: controller.signal,
      onUpdate: (j) => {
        if (ui.createdJob !== id) return;
        ui.createdJobState = j;
        if (j?.state === 'succeeded') ui.createdTake = jobResultTake(j.result);
        renderKnob();
      },
    });
  } catch (err) {
    if (ui.createdJob === id) {
      ui.createError = `Could not follow job #${id}: ${describeError(err)}`;
      renderKnob();
    }
    return null;
  }
}

// ---- wiring ---------------------------------------------------------------------------

function bindControls() {
  bindTransport(viewer);
  $('overlay').addEventListener('change', (e) => {
    viewer.setLayout(e.target.checked ? 'overlay' : 'side');
    updateHud();
  });
  $('show-rigid').addEventListener('change', (e) => {
    if (!ui.rigid) return;
    viewer.setTakeVisible(viewer.actors.indexOf(ui.rigid.actor), e.target.checked);
    viewer.frameCamera();
  });
  $('show-spine').addEventListener('change', (e) => {
    ui.showSpine = e.target.checked;
    applySpineVisibility();
  });
  window.addEventListener('keydown', (e) => {
    if (e.defaultPrevented || e.altKey || e.ctrlKey || e.metaKey) return;
    const t = e.target;
    const typing = isTyping(t);
    // Arrow keys on the knob move the knob, not the timeline.
    if (typing || viewer.actors.length === 0 || (t instanceof HTMLInputElement && t.id === 'knob-slider' && e.key.startsWith('Arrow'))) return;
    if (!handleViewKey(viewer, e)) handleTransportKey(viewer, e); // B: body / stick figure
  });
  // The body toggle, as on the viewer page, before the camera button.
  mountBodyToggle(viewer, $('btn-camera').parentElement, { before: $('btn-camera'), idPrefix: 'spine' });
  guardSpaceKeyup();
}

function exposeHooks() {
  const chartInfo = (c) => (c ? { lines: c.lineCount, signature: c.signature } : null);
  window.__spine = {
    get ready() {
      return ui.state === 'ready';
    },
    get state() {
      return ui.state;
    },
    get error() {
      return ui.error;
    },
    get take() {
      return ui.takeId;
    },
    get drawing() {
      return viewer?.drawing ?? null;
    },
    get rigidTake() {
      return ui.rigid?.id ?? null;
    },
    get segments() {
      return ui.spine?.segments ?? [];
    },
    get points() {
      return ui.spine?.points.names ?? [];
    },
    get c() {
      return ui.c;
    },
    get variant() {
      return ui.variant;
    },
    /** c and variant of the preview drawn, or null at neutral. */
    get preview() {
      return ui.previewFor ? { ...ui.previewFor } : null;
    },
    get previewError() {
      return ui.previewError;
    },
    get fetches() {
      return ui.fetches.map((f) => ({ ...f }));
    },
    get charts() {
      return { length_ratios: chartInfo(charts.ratios), angles: chartInfo(charts.angles) };
    },
    get curves() {
      return { neutral: overlays.neutral?.curves.length ?? 0, preview: overlays.preview?.group.visible ? overlays.preview.curves.length : 0 };
    },
    get frame() {
      return viewer.frame;
    },
    get playing() {
      return viewer.playing;
    },
    get layout() {
      return viewer.layout;
    },
    get job() {
      return ui.createdJob;
    },
    setC: (c, opts) => setC(c, opts),
    setVariant: (v) => {
      ui.variant = v;
      renderKnob();
      ui.schedulePreview?.();
      ui.schedulePreview?.flush();
    },
    setLayout: (mode) => {
      viewer.setLayout(mode);
      renderControls();
      updateHud();
    },
    setFrame: (n) => viewer.setFrame(n),
    play: () => viewer.play(),
    pause: () => viewer.pause(),
    createExaggerated: () => createExaggerated(),
    viewer,
  };
}

async function loadSlot(id, known = null) {
  const [take, frames] = await Promise.all([known ?? getTake(id), getFrames(id)]);
  return { id: String(id), take, frames };
}

/** The 404 the spine endpoint would give a take without spine data (not asked for). */
const NO_SPINE_DATA = Object.assign(new Error('no spine data'), { status: 404 });

function addSlot(slot, role) {
  slot.color = role === 'rigid' ? COLORS.rigid : COLORS.deformable;
  slot.actor = viewer.addTake(slot.frames, {
    name: role === 'rigid' ? 'rigid' : ui.spine ? 'deformable' : slot.take.name || `Take ${slot.id}`,
    subtitle: slot.take.name || `Take ${slot.id}`,
    color: slot.color,
  });
}

function derivedList(list) {
  return el(
    'div',
    { class: 'derived-takes', id: 'derived-takes' },
    el('div', {}, `Its deformable version${list.length === 1 ? '' : 's'} (made from this take):`),
    el(
      'ul',
      {},
      list.map((t) =>
        el(
          'li',
          {},
          el('a', { class: 'derived-spine', href: `/spine/${encodeURIComponent(t.id)}/`, text: `${t.name || `Take ${t.id}`} (#${t.id})` }),
          el('span', { class: 'muted', text: ` · ${t.provenance?.type ?? ''}` }),
        ),
      ),
    ),
  );
}

/**
 * A take without spine data: the page says so across its whole width, below the drawn take
 * (not in a box over the stage with the panel's space left empty): what a spine needs, the
 * jobs that can make one from this take, its deformable versions, and takes that have one.
 */
function explain(title, lines) {
  const box = $('spine-explain');
  box.replaceChildren(
    el('h2', { class: 'spine-explain-title', text: title }),
    ...lines.filter(Boolean).map((line) => (line instanceof Node ? line : el('p', { text: line }))),
  );
  box.hidden = false;
  $('viewer-message').hidden = true;
  $('spine-page').classList.add('is-explaining');
}

function spineLinks(takes) {
  return el(
    'ul',
    { class: 'spine-explain-list' },
    takes.map((t) => el('li', {}, el('a', { class: 'spine-with-data', href: `/spine/${encodeURIComponent(t.id)}/`, text: `${t.name || `Take ${t.id}`} (#${t.id})` }))),
  );
}

async function noSpine(take) {
  setState('no-spine');
  const name = take ? `${take.name || `Take ${ui.takeId}`} (#${ui.takeId})` : `Take #${ui.takeId}`;
  // A take whose reconstruction exists has no spine itself, but its deformable takes do.
  const [derived, others] = await Promise.allSettled([
    listTakes({ derived_from: ui.takeId, page_size: 50 }),
    listTakes({ page_size: 100, ordering: '-created_at' }),
  ]);
  ui.derived = derived.status === 'fulfilled' ? deformableVersions(derived.value?.results, ui.takeId) : [];
  const withSpine = others.status === 'fulfilled' ? takesWithSpine(others.value?.results, ui.takeId).slice(0, 8) : [];
  if (ui.derived.length) {
    explain('The spine is on its deformable version', [
      el('p', {}, `${name} is the rigid take; its spine data lives on the take a spine job made from it.`),
      derivedList(ui.derived),
      el(
        'div',
        { class: 'message-actions' },
        el('a', { class: 'btn btn-primary', id: 'link-derived', href: `/spine/${encodeURIComponent(ui.derived[0].id)}/`, text: `Open the spine view of #${ui.derived[0].id}` }),
        ' ',
        el('a', { class: 'btn', id: 'link-reconstruct', href: newJobUrl('spine_reconstruct', ui.takeId), text: 'Reconstruct again…' }),
      ),
    ]);
    return;
  }
  const advice = noSpineAdvice(take);
  explain(advice.title, [
    el('p', {}, `${name} has no spine data: the spine view draws a spine that `, el('code', { text: 'spine_reconstruct' }), ' or ', el('code', { text: 'spine_exaggerate' }), ' stored with a take.'),
    ...advice.lines,
    el(
      'div',
      { class: 'message-actions' },
      advice.reconstruct ? el('a', { class: 'btn btn-primary', id: 'link-reconstruct', href: newJobUrl('spine_reconstruct', ui.takeId), text: 'Run spine_reconstruct…' }) : null,
      advice.captured ? el('a', { class: 'btn', id: 'link-captured', href: `${newJobUrl('spine_exaggerate', ui.takeId)}&c=0.5`, text: 'Use its captured spine…' }) : null,
      advice.reconstruct || advice.captured ? null : el('a', { class: 'btn', id: 'link-takes', href: '/takes/', text: 'Browse the takes' }),
      el('a', { class: 'btn', href: viewerUrl([ui.takeId]), text: 'Open in the take viewer' }),
    ),
    withSpine.length ? el('div', { class: 'spine-explain-others' }, el('p', { text: 'Takes that have a spine to show:' }), spineLinks(withSpine)) : el('p', { class: 'muted', text: 'No take has spine data yet.' }),
  ]);
}

async function main() {
  const m = window.location.pathname.match(/\/spine\/(\d+)\/?$/);
  viewer = new MotionViewer($('viewer-stage'));
  exposeHooks();
  bindControls();
  viewer.on('state', () => {
    // Overlaid, both floating labels land on one head: the legend's colours say which is which.
    $('viewer-stage').classList.toggle('is-overlay', viewer.layout === 'overlay');
    renderControls();
    updateHud();
  });
  viewer.on('frame', () => {
    syncSpine();
    renderControls();
  });
  renderControls();
  if (!m) {
    ui.error = `no take id in ${window.location.pathname}`;
    setState('error');
    showMessage('error', 'No take', ['Open the spine view as /spine/<take id>/.']);
    return;
  }
  ui.takeId = m[1];
  document.title = `Spine · take #${ui.takeId} · Expressive Motion Studio`;
  showMessage('loading', `Loading the spine of take #${ui.takeId}…`);
  getMe().then(
    (me) => {
      ui.roles = Array.isArray(me?.roles) ? me.roles : [];
      renderKnob();
    },
    () => {},
  );
  // The take first: its capabilities say whether it has spine data, so a take without one
  // is explained without asking the spine endpoint for a 404.
  const record = await getTake(ui.takeId).catch(() => null);
  const hasSpine = !Array.isArray(record?.capabilities) || record.capabilities.includes('spine_data');
  const [spine, own] = await Promise.allSettled([hasSpine ? getSpine(ui.takeId) : Promise.reject(NO_SPINE_DATA), loadSlot(ui.takeId, record)]);
  if (own.status === 'fulfilled') ui.deformable = own.value;

  if (spine.status === 'rejected') {
    const err = spine.reason;
    if (ui.deformable) {
      addSlot(ui.deformable, 'take');
      renderLegend();
      fitLegend();
      viewer.frameCamera();
      viewer.setFrame(0);
    }
    if (err?.status === 404 && ui.deformable) {
      noSpine(ui.deformable.take);
    } else {
      ui.error = describeError(err);
      setState('error');
      const title = err?.status === 404 ? `Take #${ui.takeId} not found` : 'The spine could not be loaded';
      showMessage('error', title, [ui.error]);
    }
    renderControls();
    updateHud();
    return;
  }
  if (!ui.deformable) {
    ui.error = describeError(own.reason);
    setState('error');
    showMessage('error', `Take #${ui.takeId} could not be loaded`, [ui.error]);
    return;
  }
  try {
    ui.spine = validateSpine(spine.value);
  } catch (err) {
    ui.error = `The spine data is malformed: ${describeError(err)}`;
    setState('error');
    showMessage('error', 'The spine could not be shown', [ui.error]);
    return;
  }
  // Without ?c the API answers at the take's own c (an exaggerated take's job c). The
  // charts and the faint reference need the neutral spine, so fetch it too in that case and
  // show the take's own data as the preview at its c.
  const ownC = Number(ui.spine.c);
  const neutralC = Number(ui.spine.neutral_c ?? KNOB.neutral);
  if (Number.isFinite(ownC) && !isNeutral(ownC, neutralC)) {
    ui.knob = { ...KNOB, min: Math.min(KNOB.min, ownC), max: Math.max(KNOB.max, ownC) };
    const own = ui.spine;
    try {
      ui.spine = validateSpine(await getSpine(ui.takeId, { c: neutralC, variant: own.variant }));
    } catch (err) {
      ui.error = `The neutral spine (c = ${neutralC}) could not be loaded: ${describeError(err)}`;
      setState('error');
      showMessage('error', 'The spine could not be shown', [ui.error]);
      return;
    }
    ui.c = ownC;
    ui.variant = VARIANTS.some((v) => v.value === own.variant) ? own.variant : ui.variant;
    ui.preview = own;
    ui.previewFor = { c: ownC, variant: ui.variant };
  }

  const rigidId = ui.spine.rigid_take;
  let rigidError = null;
  if (rigidId !== null && rigidId !== undefined && String(rigidId) !== ui.takeId) {
    try {
      ui.rigid = await loadSlot(rigidId);
    } catch (err) {
      rigidError = `Rigid take #${rigidId}: ${describeError(err)}`;
    }
  }
  // Rigid on the left, deformable on the right (side by side), one clock for both.
  if (ui.rigid) addSlot(ui.rigid, 'rigid');
  addSlot(ui.deformable, 'deformable');
  buildOverlays();
  if (ui.preview) {
    overlays.preview.setData(toViewer(ui.preview), ui.preview.T);
    applySpineVisibility();
  }
  buildKnob();
  buildCharts();
  renderLegend();
  fitLegend();
  viewer.frameCamera();
  viewer.setFrame(0);
  syncSpine();
  renderControls();
  updateHud();
  if (rigidError) showMessage('error', 'The rigid take failed to load', [rigidError, 'The deformable take and its spine are shown alone.']);
  else if (!ui.rigid) showMessage('info', 'No rigid take recorded', ['The spine data names no rigid source take; the deformable take is shown alone.']);
  else hideMessage();
  if (!rigidError && !ui.rigid) setTimeout(hideMessage, 4000);
  viewer.render();
  setState('ready');
  viewer.play();
}

main().catch((err) => {
  console.error(err);
  ui.error = describeError(err);
  setState('error');
  showMessage('error', 'The spine view failed to start', [ui.error]);
});
