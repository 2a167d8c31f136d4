import '../styles/viewer.css';
import '../styles/plots.css';
import { createJob, getEffortPreview, getFrames, getJob, getTake, getTakeGaps } from '../api/index.js';
import { gapStrip, gapSummary, stripRowHeight } from '../ui/gapStrip.js';
import { badge, el } from '../ui/dom.js';
import { describeError } from '../ui/errors.js';
import { bindTransport, guardSpaceKeyup, handleTransportKey, isTyping } from '../ui/transport.js';
import { alphaScale, familyFromJob, nearestIndex, slotLabel, takeFacts } from '../ui/family.js';
import { formatClock, formatCount, formatFps, parseIdList, sourceBadge } from '../ui/format.js';
import { alphaLabel, formatAlpha, jobPageUrl, jobResultTake, waitForJob } from '../ui/jobs.js';
import { buildEffortPanel, renderEffortPanel } from '../ui/effortPanel.js';
import {
  clampKnobValue,
  editJobParams,
  effortJobView,
  effortPanelView,
  initialEffortState,
  knobsFromParam,
  knobsToParam,
  isNeutralKnobs,
  previewLoop,
  previewQuery,
  previewTag,
} from '../ui/effortKnobs.js';
import { gridLabel, unitNote } from '../viewer/layout.js';
import { MotionViewer } from '../viewer/MotionViewer.js';
import { canAnnotate, canRunJobs, pageRoles } from '../ui/roles.js';
import { spineViewUseful } from '../ui/spine.js';
import { handleViewKey, mountBodyToggle } from '../ui/viewControls.js';
import { mountViewerTools } from '../ui/viewerTools.js';
import { mountViewerVideo } from '../ui/viewerVideo.js';

/**
 * Viewer page controller: reads ?takes=1,2 (and optional &layout=overlay), loads each
 * take's metadata and binary frames, hands them to MotionViewer and wires the controls.
 * Family mode (?family=<interpolate job id>[&alpha=a]) loads the low take, every generated
 * take and the high take once, shows low | generated at α | high in sync, and switches the
 * middle slot with the α slider.
 */

const FAMILY_COLORS = { low: '#4cc2ff', generated: '#b197fc', high: '#ffa94d' };


const ui = {
  ids: [],
  takes: [], // {id, take, frames, color}
  errors: [], // {id, message}
  loading: true,
  ready: false,
  playing: false,
  frame: 0,
  frameCount: 0,
  time: 0,
  duration: 0,
  speed: 1,
  loop: true,
  layout: 'side',
  followRoot: false,
  picked: null,
  // family mode: {jobId, low, high, members: [{id, alpha, actor}], lowActor, highActor, index}
  family: null,
  // Effort knobs on the first take (researchers and admins): initialEffortState(), or null.
  effort: null,
};

// The knobs' preview loop and panel elements (not state: the state is ui.effort).
const knobs = { loop: null, refs: null, slot: null, original: null, following: null };

const $ = (id) => document.getElementById(id);

// Gap reports of the marker takes shown, by take id (fetched once, drawn in the legend).
const gapReports = new Map();

async function loadGaps() {
  const markerTakes = ui.takes.filter((t) => t.take?.kind === 'markers' && !gapReports.has(t.id));
  await Promise.allSettled(
    markerTakes.map(async (t) => {
      try {
        gapReports.set(t.id, await getTakeGaps(t.id));
      } catch (err) {
        gapReports.set(t.id, { error: describeError(err) });
      }
    }),
  );
  if (markerTakes.length) renderLegend();
}

function gapsEntry(id) {
  const report = gapReports.get(id);
  if (!report) return null;
  if (report.error) return el('div', { class: 'legend-meta legend-gaps', text: `Gaps: ${report.error}` });
  return el(
    'div',
    { class: 'legend-gaps', dataset: { gapsOf: id } },
    el('div', { class: 'legend-meta', text: `Gaps: ${gapSummary(report)}` }),
    report.markers.some((m) => m.gap_count > 0)
      ? [
          gapStrip(report, { width: 300, rowHeight: stripRowHeight(report.markers.length) }),
          el('div', { class: 'gap-strip-axis' }, el('span', { text: '0 s' }), el('span', { text: `${formatClock(report.frame_count / report.rate, 1)} · one row per marker` })),
        ]
      : null,
  );
}

async function loadTake(id) {
  const [take, frames] = await Promise.all([getTake(id), getFrames(id)]);
  return { id, take, frames };
}

function showMessage(kind, title, lines = []) {
  const box = $('viewer-message');
  box.replaceChildren(
    el('div', { class: 'viewer-message-title', text: title }),
    ...lines.map((line) => (line instanceof Node ? line : el('div', { text: line }))),
  );
  box.className = `viewer-message viewer-message-${kind}${ui.takes.length ? ' has-content' : ''}`;
  box.hidden = false;
}

function hideMessage() {
  $('viewer-message').hidden = true;
}

function legendEntries() {
  if (!ui.family) return ui.takes;
  const f = ui.family;
  const current = f.members[f.index];
  return [f.lowSlot, current?.slot, f.highSlot].filter(Boolean);
}

function renderLegend() {
  const legend = $('take-legend');
  legend.replaceChildren(
    ...legendEntries().map(({ id, take, frames, color, role, actor, preview }) => {
      const drawn = preview ?? frames;
      const duration = drawn.frames / drawn.fps;
      const meta = takeFacts(take);
      // A take of unknown unit beside takes of known units is drawn at their height: say so.
      const scaled = unitNote(actor);
      return el(
        'li',
        { class: 'legend-item', dataset: { take: id } },
        el('span', { class: 'legend-swatch', style: `background:${color}` }),
        el(
          'div',
          { class: 'legend-body' },
          role ? el('div', { class: 'legend-role', text: role }) : null,
          el(
            'div',
            { class: 'legend-name' },
            el('span', { text: take.name || `Take ${id}` }),
            ' ',
            badge(sourceBadge(frames.source || take.source)),
            knobs.slot && knobs.slot.id === id && ui.effort?.shown ? [' ', el('span', { class: 'badge badge-preview', title: 'Drawn with the Effort knobs’ edit (not saved)', text: 'preview' })] : null,
          ),
          el('div', {
            class: 'legend-meta',
            text: `${formatFps(drawn.fps)} fps · ${formatCount(drawn.frames)} frames · ${formatClock(duration)} · ${drawn.points} points`,
          }),
          meta ? el('div', { class: 'legend-meta', text: meta }) : null,
          scaled ? el('div', { class: 'legend-meta legend-units', text: scaled }) : null,
          take.kind === 'markers' ? gapsEntry(id) : null,
          // Only for a take a spine job can use (its capabilities, as the job form checks).
          spineViewUseful(take) ? el('a', { class: 'legend-spine', href: `/spine/${encodeURIComponent(id)}/`, title: 'Rigid vs deformable spine, length ratios, exaggeration knob (or how to reconstruct one)', text: 'Spine view →' }) : null,
          canAnnotate(pageRoles() ?? []) ? [spineViewUseful(take) ? ' · ' : null, el('a', { class: 'legend-spine legend-annotate', href: `/annotate/${encodeURIComponent(id)}/`, title: 'Annotate Effort on this take', text: 'Annotate →' })] : null,
        ),
      );
    }),
  );
  legend.hidden = ui.takes.length === 0;
}

/**
 * Keep the figures clear of the legend: the camera frames the part of the viewport to the
 * right of it (MotionViewer.setInsets). Done at load; switching α keeps the camera.
 */
function fitLegend(viewer) {
  const legend = $('take-legend');
  const stage = $('viewer-stage');
  if (legend.hidden || stage.clientWidth < 700) {
    viewer.setInsets({ left: 0 });
    return;
  }
  const left = legend.getBoundingClientRect().right - stage.getBoundingClientRect().left + 8;
  viewer.setInsets({ left });
}

function renderControls() {
  const playBtn = $('btn-play');
  playBtn.querySelector('.label').textContent = ui.playing ? 'Pause' : 'Play';
  // SVG elements have no .hidden property; toggle the attribute.
  playBtn.querySelector('.icon-play').toggleAttribute('hidden', ui.playing);
  playBtn.querySelector('.icon-pause').toggleAttribute('hidden', !ui.playing);
  playBtn.setAttribute('aria-pressed', String(ui.playing));
  playBtn.classList.toggle('is-playing', ui.playing);
  const scrub = $('scrubber');
  scrub.max = String(Math.max(ui.frameCount - 1, 0));
  if (document.activeElement !== scrub || !scrub.dataset.dragging) scrub.value = String(ui.frame);
  const pct = ui.frameCount > 1 ? (ui.frame / (ui.frameCount - 1)) * 100 : 0;
  scrub.style.setProperty('--progress', `${pct}%`);
  const digits = String(Math.max(ui.frameCount - 1, 0)).length;
  $('frame-readout').textContent = `${String(ui.frame).padStart(digits, '\u2007')} / ${Math.max(ui.frameCount - 1, 0)}`;
  $('time-readout').textContent = `${formatClock(ui.time, 2)} / ${formatClock(ui.duration, 2)}`;
  $('speed').value = String(ui.speed);
  $('loop').checked = ui.loop;
  $('overlay').checked = ui.layout === 'overlay';
  $('follow').checked = ui.followRoot;
  for (const id of ['btn-play', 'btn-back', 'btn-fwd', 'scrubber', 'speed', 'loop', 'overlay', 'follow', 'btn-camera']) {
    $(id).disabled = ui.takes.length === 0;
  }
}

function renderPick(viewer) {
  const panel = $('pick-panel');
  const p = ui.picked;
  if (!p) {
    panel.hidden = true;
    return;
  }
  const units = p.units ? ` ${p.units}` : '';
  const fmt = (v) => (Math.abs(v) >= 100 ? v.toFixed(1) : v.toFixed(3));
  panel.replaceChildren(
    el('button', { class: 'pick-close', type: 'button', 'aria-label': 'Clear selection', text: '×', onclick: () => viewer.setPicked(null) }),
    el('div', { class: 'pick-joint' }, el('span', { class: 'legend-swatch', style: `background:${p.color}` }), p.name),
    el('div', { class: 'pick-row', text: `Take: ${p.takeName}` }),
    el('div', { class: 'pick-row', text: `${p.endSite ? 'End site' : 'Joint'} #${p.point}${p.parent ? ` · parent ${p.parent}` : ' · root'}` }),
    el('div', {
      class: 'pick-row pick-pos',
      text: p.missing ? `frame ${p.frame}: missing` : `frame ${p.frame}: (${p.position.map(fmt).join(', ')})${units}`,
    }),
  );
  panel.hidden = false;
}

function fitPageHeight() {
  const page = $('viewer-page');
  const top = page.getBoundingClientRect().top + window.scrollY;
  page.style.height = `${Math.max(window.innerHeight - top, 420)}px`;
}

function exposeTestHooks(viewer) {
  // Stable surface for e2e tests; getters so values are always current.
  window.__viewer = {
    get ready() {
      return ui.ready;
    },
    get frame() {
      return viewer.frame;
    },
    get playing() {
      return viewer.playing;
    },
    get time() {
      return viewer.time;
    },
    get frameCount() {
      return viewer.frameCount;
    },
    get takes() {
      return ui.takes.map(({ id, frames }) => ({ id, frames: frames.frames, fps: frames.fps, points: frames.points }));
    },
    get errors() {
      return ui.errors.slice();
    },
    get layout() {
      return viewer.layout;
    },
    get renders() {
      return viewer.renderCount;
    },
    setFrame: (n) => viewer.setFrame(n),
    play: () => viewer.play(),
    pause: () => viewer.pause(),
    setLayout: (mode) => viewer.setLayout(mode),
    pickAt: (x, y) => {
      viewer.setPicked(viewer.pick(x, y));
      return ui.picked;
    },
    get picked() {
      return ui.picked;
    },
    viewer,
    /** Family mode: the α of the generated take in the middle slot (null otherwise). */
    get alpha() {
      return ui.family ? (ui.family.members[ui.family.index]?.alpha ?? null) : null;
    },
    get alphas() {
      return ui.family ? ui.family.members.map((m) => m.alpha) : [];
    },
    /** Switch the middle slot to the generated take nearest to α; returns the α shown. */
    setAlpha: (a) => setAlpha(viewer, a),
    /** Effort knobs: the state (copy), or null when the panel is not shown. */
    get effort() {
      return ui.effort ? { ...ui.effort, values: { ...ui.effort.values } } : null;
    },
    /** Turn one knob (as the slider would); `now` skips the debounce. Returns the value set. */
    setKnob: (factor, v, { now = false } = {}) => setKnob(viewer, factor, v, { commit: now }),
    resetKnobs: () => resetKnobs(viewer),
    /** Submit effort_edit with the knobs' values; resolves the job id (null when refused). */
    createEffortTake: () => createEffortTake(viewer),
    get family() {
      if (!ui.family) return null;
      const f = ui.family;
      return { job: f.jobId, low: f.low, high: f.high, visible: f.members[f.index]?.id ?? null, members: f.members.map((m) => ({ id: m.id, alpha: m.alpha })) };
    },
  };
}

// ---- family mode ----------------------------------------------------------------------

function setAlpha(viewer, a, { updateUrl = true } = {}) {
  const f = ui.family;
  if (!f) return null;
  const loaded = f.members.filter((m) => m.actor !== null);
  if (loaded.length === 0) return null;
  const target = loaded[nearestIndex(loaded.map((m) => m.alpha), a)];
  f.index = f.members.indexOf(target);
  for (const m of f.members) if (m.actor !== null && m !== target) viewer.setTakeVisible(m.actor, false);
  viewer.setTakeVisible(target.actor, true);
  renderAlpha();
  renderLegend();
  if (updateUrl) {
    const q = new URLSearchParams(window.location.search);
    q.set('alpha', formatAlpha(target.alpha));
    window.history.replaceState(null, '', `${window.location.pathname}?${q.toString()}`);
  }
  return target.alpha;
}

function renderAlpha() {
  const f = ui.family;
  const current = f.members[f.index];
  const slider = $('alpha-slider');
  // While dragging, the thumb follows the pointer; otherwise it sits on the shown stop.
  if (current && !slider.dataset.dragging) slider.value = String(current.alpha);
  if (current) {
    const scale = alphaScale(f.members.map((m) => m.alpha));
    slider.style.setProperty('--alpha-pos', `${scale.pct(current.alpha)}%`);
  }
  $('alpha-value').textContent = current ? alphaLabel(current.alpha) : 'α = —';
  for (const stop of document.querySelectorAll('#alpha-scale .alpha-stop')) {
    stop.classList.toggle('is-current', current !== undefined && Number(stop.dataset.alpha) === current.alpha);
  }
}

function buildAlphaControl(viewer) {
  const f = ui.family;
  const alphas = f.members.map((m) => m.alpha);
  const scale = alphaScale(alphas);
  const slider = $('alpha-slider');
  slider.min = String(scale.min);
  slider.max = String(scale.max);
  const marks = [
    el('div', { class: 'alpha-mark alpha-mark-low', style: `left:${scale.low}%`, title: 'the low take (α = 0)' }, el('span', { text: 'low' })),
    el('div', { class: 'alpha-mark alpha-mark-high', style: `left:${scale.high}%`, title: 'the high take (α = 1)' }, el('span', { text: 'high' })),
    ...scale.stops.map((s, i) =>
      el(
        'button',
        {
          type: 'button',
          tabindex: '-1',
          class: `alpha-stop${f.members[i].actor === null ? ' is-missing' : ''}`,
          style: `left:${s.pct}%`,
          dataset: { alpha: String(s.alpha) },
          title: `${alphaLabel(s.alpha)}${f.members[i].actor === null ? ' (failed to load)' : ''}`,
          onclick: () => setAlpha(viewer, s.alpha),
        },
        el('span', { class: 'alpha-tick' }),
        el('span', { class: 'alpha-stop-label', text: s.label }),
      ),
    ),
  ];
  $('alpha-scale').replaceChildren(...marks);
  $('alpha-scale').removeAttribute('aria-hidden');
  slider.setAttribute('aria-valuetext', '');
  slider.addEventListener('input', () => {
    const shown = setAlpha(viewer, Number(slider.value));
    slider.setAttribute('aria-valuetext', shown === null ? '' : alphaLabel(shown));
  });
  slider.addEventListener('pointerdown', () => {
    slider.dataset.dragging = '1';
  });
  const endDrag = () => {
    delete slider.dataset.dragging;
    renderAlpha();
  };
  slider.addEventListener('pointerup', endDrag);
  slider.addEventListener('pointercancel', endDrag);
  slider.addEventListener('change', () => renderAlpha());
  slider.addEventListener('blur', () => renderAlpha());
  // Arrow keys walk the discrete stops (a free range input would crawl in tiny steps).
  slider.addEventListener('keydown', (e) => {
    const loaded = f.members.filter((m) => m.actor !== null);
    const pos = loaded.indexOf(f.members[f.index]);
    let next = null;
    if (e.key === 'ArrowRight' || e.key === 'ArrowUp') next = Math.min(pos + 1, loaded.length - 1);
    else if (e.key === 'ArrowLeft' || e.key === 'ArrowDown') next = Math.max(pos - 1, 0);
    else if (e.key === 'Home') next = 0;
    else if (e.key === 'End') next = loaded.length - 1;
    if (next === null) return;
    e.preventDefault();
    setAlpha(viewer, loaded[next].alpha);
    slider.value = String(loaded[next].alpha);
  });
  $('alpha-job').textContent = `job #${f.jobId}`;
  $('alpha-job').href = jobPageUrl(f.jobId);
  $('alpha-control').hidden = false;
  $('control-bar').classList.add('has-family');
}

async function runFamily(viewer, jobId, params) {
  showMessage('loading', `Loading the interpolation family of job #${jobId}…`);
  let job;
  try {
    job = await getJob(jobId);
  } catch (err) {
    ui.loading = false;
    ui.errors.push({ id: `job ${jobId}`, message: describeError(err) });
    showMessage('error', `Job #${jobId} could not be loaded`, [describeError(err)]);
    return;
  }
  const { family, error } = familyFromJob(job);
  if (!family) {
    ui.loading = false;
    ui.errors.push({ id: `job ${jobId}`, message: error });
    showMessage('error', 'No interpolation family to show', [
      el('div', {}, `${error.charAt(0).toUpperCase()}${error.slice(1)}. `, el('a', { href: jobPageUrl(jobId), text: `Open job #${jobId}` }), '.'),
    ]);
    return;
  }
  const ids = [...new Set([family.low, ...family.members.map((m) => m.id), family.high])];
  showMessage('loading', `Loading ${ids.length} takes of job #${jobId}…`, [`low #${family.low} · ${family.members.length} generated · high #${family.high}`]);
  const results = await Promise.allSettled(ids.map(loadTake));
  const byId = new Map();
  results.forEach((r, i) => {
    if (r.status === 'fulfilled') byId.set(ids[i], r.value);
    else ui.errors.push({ id: ids[i], message: describeError(r.reason) });
  });
  ui.loading = false;

  // Actor order = slot order: low, every generated take (only one visible), high.
  const add = (loaded, role, alpha) => {
    const actor = viewer.addTake(loaded.frames, {
      name: slotLabel(role, alpha),
      subtitle: loaded.take.name || `Take ${loaded.id}`,
      badge: sourceBadge(loaded.frames.source || loaded.take.source),
      color: FAMILY_COLORS[role],
    });
    const slot = { ...loaded, color: actor.info.color, role: slotLabel(role, alpha), actor };
    ui.takes.push(slot);
    return { index: viewer.actors.length - 1, slot };
  };
  const f = { ...family, index: 0, lowSlot: null, highSlot: null };
  ui.family = f;
  const low = byId.get(family.low);
  if (low) {
    const r = add(low, 'low', 0);
    f.lowSlot = r.slot;
  }
  f.members = family.members.map((m) => {
    const loaded = byId.get(m.id);
    if (!loaded) return { ...m, actor: null, slot: null };
    const r = add(loaded, 'generated', m.alpha);
    viewer.setTakeVisible(r.index, false);
    return { ...m, actor: r.index, slot: r.slot };
  });
  const high = byId.get(family.high);
  if (high) {
    const r = add(high, 'high', 1);
    f.highSlot = r.slot;
  }

  buildAlphaControl(viewer);
  const requested = params.get('alpha');
  const initial = requested !== null && Number.isFinite(Number(requested)) ? Number(requested) : f.members[Math.floor((f.members.length - 1) / 2)].alpha;
  setAlpha(viewer, initial, { updateUrl: false });
  renderLegend();
  fitLegend(viewer);
  viewer.frameCamera();
  syncFromViewer(viewer);
  updateHud(viewer);

  if (ui.errors.length) {
    showMessage('error', ui.errors.length === 1 ? 'A take of the family failed to load' : `${ui.errors.length} takes of the family failed to load`, ui.errors.map((e) => `Take #${e.id}: ${e.message}`));
  } else {
    hideMessage();
  }
  window.__viewerTools = mountViewerTools(viewer, $('viewer-page'), { params, compare: false });
  viewer.setFrame(0);
  viewer.render();
  ui.ready = ui.errors.length === 0 && ui.takes.length > 0;
  document.body.dataset.viewerReady = String(ui.ready);
}

// ---- Effort knobs ---------------------------------------------------------------------

/**
 * The "Effort knobs" panel for the first take: moving a knob previews the edit in the same
 * slot (debounced, the stale request aborted, playback time kept); Create take runs
 * effort_edit and adds the take it makes beside the others. URL: &knobs=space:0.5,time:-1
 * keeps the values, &model=<id> picks the Effort model (else the server's default).
 */
function mountEffortKnobs(viewer, params) {
  const first = ui.takes[0];
  knobs.slot = first;
  knobs.original = first.frames;
  ui.effort = initialEffortState({
    takeId: first.id,
    values: knobsFromParam(params.get('knobs')),
    model: (params.get('model') ?? '').trim() || null,
    region: params.get('region') ?? 'whole_body',
  });
  const s = ui.effort;
  knobs.loop = previewLoop({
    load: (values, { signal }) => getEffortPreview(s.takeId, previewQuery(values, { model: s.model, region: s.region }), { signal }),
    apply: (result, values) => swapPreview(viewer, result, values),
    onChange: (ls) => {
      s.phase = ls.phase;
      s.shown = ls.shown;
      s.requests = ls.requests;
      s.aborted = ls.aborted;
      s.previewError = ls.error ? describeError(ls.error) : null;
      renderEffort();
    },
  });
  const name = first.take.name || `Take ${first.id}`;
  knobs.refs = buildEffortPanel(
    $('effort-panel'),
    {
      knob: (factor, value, { commit }) => setKnob(viewer, factor, value, { commit }),
      reset: () => resetKnobs(viewer),
      create: () => createEffortTake(viewer),
      region: (key) => {
        s.region = key;
        updateKnobUrl();
        if (!isNeutralKnobs(s.values)) {
          knobs.loop.request(s.values, { force: true });
          knobs.loop.flush();
        }
      },
      feet: (mode) => {
        s.feet = mode;
      },
    },
    { takeLabel: `Edits “${name}” (#${first.id}), the first take, in place.` },
  );
  renderEffort();
  // The stage narrowed: frame the takes again in what is left of it.
  fitLegend(viewer);
  viewer.frameCamera();
  if (!isNeutralKnobs(s.values)) {
    knobs.loop.request(s.values);
    knobs.loop.flush();
  }
}

function renderEffort() {
  if (!ui.effort || !knobs.refs) return;
  renderEffortPanel(knobs.refs, effortPanelView(ui.effort), effortJobView(ui.effort), { region: ui.effort.region, feet: ui.effort.feet });
}

function updateKnobUrl() {
  const s = ui.effort;
  const q = new URLSearchParams(window.location.search);
  const text = knobsToParam(s.values);
  if (text) q.set('knobs', text);
  else q.delete('knobs');
  if (s.region && s.region !== 'whole_body') q.set('region', s.region);
  else q.delete('region');
  window.history.replaceState(null, '', `${window.location.pathname}?${q.toString().replace(/%2C/g, ',').replace(/%3A/g, ':')}`);
}

function setKnob(viewer, factor, value, { commit = false } = {}) {
  const s = ui.effort;
  if (!s || !(factor in s.values)) return null;
  s.values[factor] = clampKnobValue(value);
  updateKnobUrl();
  knobs.loop.request(s.values);
  if (commit) knobs.loop.flush();
  renderEffort();
  return s.values[factor];
}

function resetKnobs(viewer) {
  const s = ui.effort;
  if (!s) return;
  for (const k of Object.keys(s.values)) s.values[k] = 0;
  updateKnobUrl();
  knobs.loop.request(s.values);
  renderEffort();
}

/** Draw the preview's frames (or the take itself when `result` is null) in the first slot. */
function swapPreview(viewer, result, values) {
  const slot = knobs.slot;
  const index = viewer.actors.indexOf(slot.actor);
  if (index < 0) return;
  const frames = result ? result.frames : knobs.original;
  const actor = viewer.replaceTake(index, frames, { subtitle: result ? previewTag(values) : undefined });
  if (!actor) return;
  slot.actor = actor;
  // The legend's counts describe what is drawn (a time warp changes the frame count).
  slot.preview = result ? frames : null;
  ui.effort.effort = result ? result.effort : null;
  ui.effort.shown = result ? { ...values } : null;
  renderLegend();
}

async function createEffortTake(viewer) {
  const s = ui.effort;
  if (!s || !effortPanelView(s).canCreate) return null;
  s.createError = null;
  s.job = null;
  s.jobId = null;
  s.createdTake = null;
  let params;
  try {
    params = editJobParams(s.takeId, s.values, { model: s.model, region: s.region, feet: s.feet });
  } catch (err) {
    s.createError = describeError(err);
    renderEffort();
    return null;
  }
  s.creating = true;
  renderEffort();
  try {
    const res = await createJob('effort_edit', params);
    s.jobId = res?.job ?? res?.id ?? null;
    if (s.jobId === null) s.createError = 'The server accepted the job but named no job id.';
  } catch (err) {
    s.createError = `Could not create the take: ${describeError(err)}`;
  }
  s.creating = false;
  renderEffort();
  if (s.jobId !== null) followEffortJob(viewer, s.jobId);
  return s.jobId;
}

async function followEffortJob(viewer, id) {
  const s = ui.effort;
  knobs.following?.abort(); // a newer job replaces the one followed so far
  const controller = new AbortController();
  knobs.following = controller;
  let job;
  try {
    job = await waitForJob(id, {
      getJob,
      signal: controller.signal,
      onUpdate: (j) => {
        if (s.jobId !== id) return;
        s.job = j;
        renderEffort();
      },
    });
  } catch (err) {
    if (s.jobId === id) {
      s.createError = `Could not follow job #${id}: ${describeError(err)}`;
      renderEffort();
    }
    return;
  }
  if (s.jobId !== id || job?.state !== 'succeeded') return;
  const takeId = jobResultTake(job.result);
  if (takeId === null) {
    renderEffort();
    return;
  }
  try {
    await addCreatedTake(viewer, String(takeId));
    s.createdTake = String(takeId);
  } catch (err) {
    s.createError = `Take #${takeId} was created but could not be loaded: ${describeError(err)}`;
  }
  renderEffort();
}

/** The created take joins the view beside the others (and the URL's ?takes=), and plays. */
async function addCreatedTake(viewer, id) {
  if (!ui.takes.some((t) => String(t.id) === id)) {
    const loaded = await loadTake(id);
    const actor = viewer.addTake(loaded.frames, {
      name: loaded.take.name || `Take ${id}`,
      badge: sourceBadge(loaded.frames.source || loaded.take.source),
    });
    loaded.color = actor.info.color;
    loaded.actor = actor;
    ui.takes.push(loaded);
    ui.ids.push(id);
    const q = new URLSearchParams(window.location.search);
    q.set('takes', ui.ids.join(','));
    window.history.replaceState(null, '', `${window.location.pathname}?${q.toString().replace(/%2C/g, ',').replace(/%3A/g, ':')}`);
  }
  renderLegend();
  fitLegend(viewer);
  viewer.frameCamera();
  syncFromViewer(viewer);
  updateHud(viewer);
  if (!viewer.playing) viewer.play();
}

function bindControls(viewer) {
  bindTransport(viewer);
  $('overlay').addEventListener('change', (e) => viewer.setLayout(e.target.checked ? 'overlay' : 'side'));
  $('follow').addEventListener('change', (e) => viewer.setFollowRoot(e.target.checked));
  mountBodyToggle(viewer, $('btn-camera').parentElement, { before: $('btn-camera') });
  $('btn-camera').title = 'Frame the takes (A: frame all, F: follow the body)';

  window.addEventListener('keydown', (e) => {
    if (e.defaultPrevented || e.altKey || e.ctrlKey || e.metaKey) return;
    if (isTyping(e.target) || ui.takes.length === 0) return;
    // Arrow keys (and Home/End) on a focused Effort knob move the knob, not the clock.
    if (e.target instanceof HTMLInputElement && e.target.classList.contains('effort-knob') && /^(Arrow|Home|End|Page)/.test(e.key)) return;
    if (handleTransportKey(viewer, e)) return;
    if (handleViewKey(viewer, e)) return;
    if (e.key === 'Escape') viewer.setPicked(null);
  });
  guardSpaceKeyup();
}

function syncFromViewer(viewer) {
  const s = viewer.state();
  Object.assign(ui, {
    playing: s.playing,
    frame: s.frame,
    frameCount: s.frameCount,
    time: s.time,
    duration: s.duration,
    speed: s.speed,
    loop: s.loop,
    layout: s.layout,
    followRoot: s.followRoot,
  });
  renderControls();
}

function updateHud(viewer) {
  const g = viewer.gridInfo;
  $('viewer-hud').textContent = ui.takes.length
    ? `${gridLabel(g)} · ${ui.layout === 'overlay' ? 'overlaid' : 'side by side'} · drag to orbit, right-drag to pan, click a joint`
    : '';
}

async function main() {
  fitPageHeight();
  window.addEventListener('resize', fitPageHeight);
  const params = new URLSearchParams(window.location.search);
  ui.ids = parseIdList(params.get('takes') ?? params.get('take') ?? '');
  ui.layout = params.get('layout') === 'overlay' ? 'overlay' : 'side';

  const viewer = new MotionViewer($('viewer-stage'));
  // The viewer is the source of truth for playback state; seed it before listening.
  viewer.setLayout(ui.layout);
  exposeTestHooks(viewer);
  bindControls(viewer);
  viewer.on('state', () => {
    syncFromViewer(viewer);
    updateHud(viewer);
  });
  viewer.on('frame', () => syncFromViewer(viewer));
  viewer.on('pick', (p) => {
    ui.picked = p;
    renderPick(viewer);
  });
  viewer.on('pickmove', (p) => {
    ui.picked = p;
    renderPick(viewer);
  });
  renderControls();

  const familyId = (params.get('family') ?? '').trim();
  if (familyId) {
    if (!/^\d+$/.test(familyId)) {
      ui.loading = false;
      showMessage('error', 'Invalid family', [`"${familyId}" is not a job id.`]);
      return;
    }
    await runFamily(viewer, familyId, params);
    return;
  }

  if (ui.ids.length === 0) {
    ui.loading = false;
    showMessage('info', 'No takes selected', [
      el('div', {}, 'Open the viewer with ', el('code', { text: '?takes=1,2' }), ' or pick takes in the ', el('a', { href: '/takes/', text: 'take list' }), '.'),
    ]);
    return;
  }

  showMessage('loading', `Loading ${ui.ids.length === 1 ? 'take' : `${ui.ids.length} takes`}…`, [ui.ids.map((id) => `#${id}`).join(', ')]);
  const results = await Promise.allSettled(ui.ids.map(loadTake));
  results.forEach((r, i) => {
    if (r.status === 'fulfilled') ui.takes.push(r.value);
    else ui.errors.push({ id: ui.ids[i], message: describeError(r.reason) });
  });
  ui.loading = false;

  for (const t of ui.takes) {
    // The floating tag only identifies the figure; the legend carries the details.
    const actor = viewer.addTake(t.frames, {
      name: t.take.name || `Take ${t.id}`,
      badge: sourceBadge(t.frames.source || t.take.source),
    });
    t.color = actor.info.color;
    t.actor = actor;
  }
  renderLegend();
  fitLegend(viewer);
  viewer.frameCamera();
  syncFromViewer(viewer);
  updateHud(viewer);
  loadGaps();

  if (ui.errors.length) {
    showMessage(
      'error',
      ui.errors.length === 1 ? 'A take failed to load' : `${ui.errors.length} takes failed to load`,
      ui.errors.map((e) => `Take #${e.id}: ${e.message}`),
    );
  } else {
    hideMessage();
  }

  if (ui.takes.length) window.__viewerTools = mountViewerTools(viewer, $('viewer-page'), { params, compare: ui.takes.length > 1 });
  // The reference video of the first take that has one, beside the 3D view (issue 21).
  if (ui.takes.length) ui.video = mountViewerVideo(viewer, $('viewer-video'), ui.takes);
  viewer.setFrame(0);
  viewer.render();
  // Ready means every requested take is loaded and drawn; a failure leaves it false.
  ui.ready = ui.errors.length === 0 && ui.takes.length > 0;
  document.body.dataset.viewerReady = String(ui.ready);
  // The knobs act on the first take; the API refuses them to other roles, so they stay hidden.
  if (ui.takes.length > 0 && ui.takes[0].id === ui.ids[0] && canRunJobs(pageRoles() ?? [])) mountEffortKnobs(viewer, params);
}

main().catch((err) => {
  console.error(err);
  showMessage('error', 'The viewer failed to start', [describeError(err)]);
});
