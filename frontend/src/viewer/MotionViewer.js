import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import { buildGrid, majorEveryFor } from './grid.js';
import { VIEW_DIRECTIONS, arrange, bodyBox, framingMode, framingPose, niceStep, placeLabels, sceneUnits, screenRight, unitFit } from './layout.js';
import { SkeletonActor } from './SkeletonActor.js';
import { TakeOverlays } from './TakeOverlays.js';
import { advance, compareDuration, frameAt, referenceTrack, takeDuration, takeTime, timeOfFrame } from './timing.js';

/**
 * MotionViewer owns the renderer, scene, camera, orbit controls, the playback clock and the
 * animation loop for any number of takes. It takes parsed frame data, never URLs: loading
 * is the page's job. Call dispose() to release the GPU resources and listeners.
 */

export const TAKE_COLORS = ['#4cc2ff', '#ffa94d', '#69db7c', '#f783ac', '#b197fc', '#ffe066', '#63e6be', '#ff8787'];

const BACKGROUND = '#16191f';
/** localStorage key of the body / stick figure choice (shared by every page with a viewer). */
export const DRAWING_KEY = 'ems.viewer.drawing';

/**
 * Whether WebGL runs on a software rasteriser (SwiftShader, llvmpipe: headless browsers, VMs
 * without a GPU). There multisampling doubles the cost of every frame, so it is left off.
 */
export function softwareRenderer() {
  try {
    const canvas = document.createElement('canvas');
    const gl = canvas.getContext('webgl2') || canvas.getContext('webgl');
    if (!gl) return false;
    const info = gl.getExtension('WEBGL_debug_renderer_info');
    const name = String(info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER));
    gl.getExtension('WEBGL_lose_context')?.loseContext();
    return /swiftshader|llvmpipe|softpipe|software/i.test(name);
  } catch {
    return false;
  }
}

function storedDrawing() {
  try {
    return globalThis.localStorage?.getItem(DRAWING_KEY) === 'stick' ? 'stick' : 'body';
  } catch {
    return 'body';
  }
}
const PICK_RADIUS_PX = 14;
const CLICK_SLOP_PX = 5;

export class MotionViewer {
  /**
   * @param {HTMLElement} container element the canvas fills (should be position: relative)
   * @param {{view?: 'three-quarter'|'front', layout?: 'side'|'overlay'|'pair'}} options `view`:
   *   the camera direction frameCamera uses; `layout`: see setLayout (the survey uses a
   *   front view of a mirrored pair, so Left and Right are framed identically)
   */
  constructor(container, { background = BACKGROUND, pixelRatio = globalThis.devicePixelRatio || 1, labels = true, view = 'three-quarter', layout = 'side', drawing = storedDrawing() } = {}) {
    this.container = container;
    // 'body' (shaded body) or 'stick' for every take; see setDrawing.
    this.drawing = drawing === 'stick' ? 'stick' : 'body';
    // The ground shadow is the floor darkened: an opaque colour, so overlaps never stack.
    this.shadowColor = new THREE.Color(background).lerp(new THREE.Color(0x000000), 0.5);
    // Pixels of the viewport covered by overlays (a legend, a panel): frameCamera centres
    // the takes in the rest. See setInsets().
    this.insets = { left: 0, right: 0, top: 0, bottom: 0 };
    this.showLabels = labels;
    this.actors = [];
    this.listeners = new Map();
    this.layout = MotionViewer.layoutMode(layout);
    this.viewDirection = VIEW_DIRECTIONS[view] ?? VIEW_DIRECTIONS['three-quarter'];
    this.time = 0;
    this.speed = 1;
    this.loop = true;
    this.playing = false;
    this.followRoot = false;
    this.picked = null;
    // Analysis overlays (see setOverlays); trails follow the picked joint, else hands and feet.
    this.overlays = { trails: false, trailSeconds: 1, axes: false, contacts: false };
    this.gridInfo = { cell: 1, units: 'm' };
    this.unitFit = { scales: [], fitted: [], reference: null };
    this._lastTick = null;
    this._lastFrame = -1;
    this._followLast = null;
    this._disposed = false;
    // Rendering is on demand: the loop draws while playing, while the orbit controls move
    // (damping included) or when something asked for it (invalidate); a paused viewer costs
    // no GPU time. Methods that change the picture call render() themselves.
    this._needsRender = true;
    this.renderCount = 0;

    // preserveDrawingBuffer keeps the last frame readable for screenshots and readPixels.
    this.software = softwareRenderer();
    this.renderer = new THREE.WebGLRenderer({ antialias: !this.software, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(Math.min(pixelRatio, 2));
    this.renderer.outputColorSpace = THREE.SRGBColorSpace;
    this.renderer.domElement.className = 'mv-canvas';
    this.renderer.domElement.tabIndex = 0;
    container.appendChild(this.renderer.domElement);

    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(background);
    this.background = new THREE.Color(background);
    this.camera = new THREE.PerspectiveCamera(40, 1, 0.01, 1000);
    this.camera.position.set(1.5, 1.6, 5);

    this.scene.add(new THREE.HemisphereLight(0xdfe8ff, 0x2a2420, 1.6));
    this.keyLight = new THREE.DirectionalLight(0xffffff, 2.2);
    this.keyLight.position.set(3, 6, 4);
    this.scene.add(this.keyLight);
    const rim = new THREE.DirectionalLight(0x9fb8ff, 0.8);
    rim.position.set(-4, 3, -5);
    this.scene.add(rim);

    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.enableDamping = true;
    this.controls.dampingFactor = 0.12;
    this.controls.screenSpacePanning = true;

    this.grid = null;

    const markerGeometry = new THREE.SphereGeometry(1, 20, 12);
    this.marker = new THREE.Mesh(
      markerGeometry,
      new THREE.MeshBasicMaterial({ color: 0xffffff, wireframe: true, transparent: true, opacity: 0.9 }),
    );
    this.marker.visible = false;
    this.scene.add(this.marker);

    this.labelLayer = document.createElement('div');
    this.labelLayer.className = 'mv-labels';
    container.appendChild(this.labelLayer);
    // Says which takes are drawn as stick figures although the body was asked for.
    this.noteLayer = document.createElement('div');
    this.noteLayer.className = 'mv-note';
    this.noteLayer.setAttribute('role', 'status');
    this.noteLayer.hidden = true;
    // Styled here: every page that mounts a viewer shows it, whatever its stylesheet.
    this.noteLayer.style.cssText = 'position:absolute;left:50%;bottom:10px;transform:translateX(-50%);max-width:80%;padding:4px 10px;border-radius:4px;background:rgba(120,53,15,0.88);color:#fff7ed;font:12px/1.35 system-ui,sans-serif;pointer-events:none;z-index:3';
    container.appendChild(this.noteLayer);

    this.raycaster = new THREE.Raycaster();
    this._pointerDown = null;
    this._onPointerDown = (e) => {
      this._pointerDown = { x: e.clientX, y: e.clientY, button: e.button };
    };
    this._onPointerUp = (e) => {
      const down = this._pointerDown;
      this._pointerDown = null;
      if (!down || down.button !== 0) return;
      if (Math.hypot(e.clientX - down.x, e.clientY - down.y) > CLICK_SLOP_PX) return;
      this.setPicked(this.pick(e.clientX, e.clientY));
    };
    this.renderer.domElement.addEventListener('pointerdown', this._onPointerDown);
    this.renderer.domElement.addEventListener('pointerup', this._onPointerUp);

    this._resizeObserver = new ResizeObserver(() => this.resize());
    this._resizeObserver.observe(container);
    this.resize();

    this.renderer.setAnimationLoop((now) => this._tick(now));
  }

  // ---- events -------------------------------------------------------------------------

  on(type, fn) {
    if (!this.listeners.has(type)) this.listeners.set(type, new Set());
    this.listeners.get(type).add(fn);
    return () => this.listeners.get(type)?.delete(fn);
  }

  _emit(type, payload) {
    for (const fn of this.listeners.get(type) ?? []) fn(payload);
  }

  // ---- content ------------------------------------------------------------------------

  /**
   * @param {object} frames parsed EMSF frames (names, parents, endSite, positions, ...)
   * @param {{name?: string, subtitle?: string, badge?: string, color?: string}} info
   * @returns {SkeletonActor}
   */
  addTake(frames, info = {}) {
    const color = info.color ?? TAKE_COLORS[this.actors.length % TAKE_COLORS.length];
    const actor = new SkeletonActor(frames, { color, info: { ...info, color }, drawing: this.drawing, shadowColor: this.shadowColor });
    actor.timing = { offset: 0, rate: 1 };
    actor.label = this._makeLabel(actor);
    this.actors.push(actor);
    this.scene.add(actor.group);
    this._relayout();
    this.frameCamera();
    this._applyTime(true);
    return actor;
  }

  _makeLabel(actor) {
    if (!this.showLabels) return null;
    const el = document.createElement('div');
    el.className = 'mv-label';
    el.style.setProperty('--take-color', actor.info.color);
    const title = document.createElement('div');
    title.className = 'mv-label-title';
    title.textContent = actor.info.name ?? 'take';
    if (actor.info.badge) {
      const badge = document.createElement('span');
      badge.className = `badge badge-${actor.info.badge}`;
      badge.textContent = actor.info.badge;
      title.append(' ', badge);
    }
    el.appendChild(title);
    if (actor.info.subtitle) {
      const sub = document.createElement('div');
      sub.className = 'mv-label-sub';
      sub.textContent = actor.info.subtitle;
      el.appendChild(sub);
    }
    this.labelLayer.appendChild(el);
    return el;
  }

  /** Unload one take (by index in `actors`); later indices shift down by one. */
  removeTake(index) {
    const a = this.actors[index];
    if (!a) return;
    if (this.picked) this.setPicked(null);
    a.label?.remove();
    a.dispose();
    this.actors.splice(index, 1);
    this._relayout();
    this._applyTime(true);
    this.render();
    this._emit('state', this.state());
  }

  /**
   * Swap the frames drawn in one slot (a live preview of an edit of that take, or the take
   * itself again): same index, colour and visibility, `info` merged over the old one (e.g. a
   * new subtitle). The clock keeps its time and the camera stays where the user left it; the
   * picked joint stays picked when the skeleton has the same points.
   * @returns {SkeletonActor|null}
   */
  replaceTake(index, frames, info = {}) {
    const old = this.actors[index];
    if (!old) return null;
    const merged = { ...old.info, ...info, color: old.info.color };
    const actor = new SkeletonActor(frames, { color: merged.color, info: merged, drawing: this.drawing, shadowColor: this.shadowColor });
    actor.hidden = Boolean(old.hidden);
    actor.group.visible = !actor.hidden;
    actor.timing = { ...(old.timing ?? { offset: 0, rate: 1 }) };
    if (this.picked?.take === index && actor.points !== old.points) this.setPicked(null);
    old.label?.remove();
    old.dispose();
    actor.label = this._makeLabel(actor);
    if (actor.label && actor.hidden) actor.label.style.display = 'none';
    this.actors[index] = actor;
    this.scene.add(actor.group);
    this._relayout();
    this._applyTime(true);
    this.render();
    this._emit('state', this.state());
    return actor;
  }

  /** Unload every take (e.g. before showing the next pair); the clock goes back to 0. */
  clearTakes() {
    if (this.picked) this.setPicked(null);
    for (const a of this.actors) {
      a.label?.remove();
      a.dispose();
    }
    this.actors = [];
    this.time = 0;
    this._relayout();
    this.render();
    this._emit('state', this.state());
  }

  /**
   * Keep takes clear of overlays: {left, right, top, bottom} in CSS pixels of the viewport.
   * The camera's projection is shifted (setViewOffset) so the framed area is the free
   * rectangle while the canvas still fills the container; picking and labels follow.
   */
  setInsets(insets = {}, { reframe = true } = {}) {
    const next = { left: 0, right: 0, top: 0, bottom: 0, ...insets };
    for (const k of Object.keys(next)) next[k] = Math.max(0, Math.round(Number(next[k]) || 0));
    const same = ['left', 'right', 'top', 'bottom'].every((k) => next[k] === this.insets[k]);
    this.insets = next;
    if (same) return;
    this.resize();
    if (reframe) this.frameCamera();
  }

  /** 'overlay', 'pair' (equal slots mirrored about the centre) or else 'side'. */
  static layoutMode(mode) {
    return mode === 'overlay' || mode === 'pair' ? mode : 'side';
  }

  /**
   * 'side': takes in a row by their widths; 'overlay': all on one spot; 'pair': equal
   * slots mirrored about the centre, framed symmetrically (the survey's Left / Right).
   */
  setLayout(mode) {
    this.layout = MotionViewer.layoutMode(mode);
    this._relayout();
    this.frameCamera();
    this._applyTime(true);
    this._emit('state', this.state());
  }

  /**
   * Give every loaded take its scale (unitFit): a take of unknown unit beside takes of known
   * units is drawn at their median height. All loaded takes count, hidden ones too, so
   * showing or hiding a take (family mode's α slider) never resizes another. Everything
   * downstream (bounds, layout, grid, framing, picking, labels) reads the rescaled actor.
   */
  _fitUnits() {
    const fit = unitFit(this.actors.map((a) => ({ units: a.units, height: a.fileHeight })));
    // (The picked marker follows on the next _applyTime, which every caller of _relayout runs.)
    this.actors.forEach((a, i) => a.setUnitToWorld(fit.scales[i], fit.fitted[i]));
    this.unitFit = fit;
  }

  /**
   * Draw every take as a shaded body ('body') or a stick figure ('stick'); remembered in
   * localStorage for the next page. A take whose rig has no body stays a stick figure and the
   * note over the stage names it.
   */
  setDrawing(mode) {
    this.drawing = mode === 'stick' ? 'stick' : 'body';
    try {
      globalThis.localStorage?.setItem(DRAWING_KEY, this.drawing);
    } catch {
      // Storage refused (private mode): the choice lasts for this page.
    }
    for (const a of this.actors) a.setDrawing(this.drawing);
    this._updateNote();
    this._applyTime(true);
    this.render();
    this._emit('state', this.state());
  }

  /**
   * Switch overlays on or off: {trails, trailSeconds (the last N s), axes (of the picked
   * joint), contacts (a ring under each planted foot)}.
   */
  setOverlays(options = {}) {
    const o = { ...this.overlays, ...options };
    o.trails = Boolean(o.trails);
    o.axes = Boolean(o.axes);
    o.contacts = Boolean(o.contacts);
    o.trailSeconds = Math.min(Math.max(Number(o.trailSeconds) || 1, 0.1), 10);
    this.overlays = o;
    this._updateOverlays();
    this.render();
    this._emit('state', this.state());
  }

  _updateOverlays() {
    const o = this.overlays;
    const any = o.trails || o.axes || o.contacts;
    this.actors.forEach((a, t) => {
      if (a.hidden || (!any && !a.overlays)) return;
      if (!a.overlays) a.overlays = new TakeOverlays(a, { background: this.background });
      const mine = this.picked && this.picked.take === t ? this.picked.point : null;
      const trailJoints = mine !== null ? [mine] : this.picked ? [] : TakeOverlays.effectors(a);
      a.overlays.update(o, trailJoints, mine);
    });
  }

  _updateNote() {
    const stick = this.drawing === 'body' ? this.visibleActors.filter((a) => a.drawn === 'stick' && a.bodyNote) : [];
    this.noteLayer.hidden = stick.length === 0;
    this.noteLayer.textContent = stick.map((a) => `${a.info.name ?? 'take'} — ${a.bodyNote}`).join(' · ');
  }

  _relayout() {
    this._fitUnits();
    this._updateNote();
    const shown = this.visibleActors;
    // Side by side, the gaps are kept on screen (the camera's right), so walkers coming towards
    // a three-quarter camera do not cross into the next lane.
    const offsets = arrange(shown.map((a) => a.bounds), this.layout, { right: screenRight(this.viewDirection) });
    shown.forEach((a, i) => a.setOffset(...offsets[i]));
    const floor = this.actors.length ? Math.min(...this.actors.map((a) => a.bounds.min[1])) : 0;
    this.actors.forEach((a) => a.setFloor(floor));
    if (this.actors.length === 0 && this.grid) {
      this.grid.removeFromParent();
      this.grid.geometry.dispose();
      this.grid.material.dispose();
      this.grid = null;
      return;
    }
    this._rebuildGrid(floor);
    this._followLast = null;
    this._needsRender = true;
  }

  /** World-space box around every take over its whole motion, with current offsets. */
  sceneBounds() {
    const box = new THREE.Box3();
    for (const a of this.visibleActors) {
      box.expandByPoint(new THREE.Vector3(...a.bounds.min).add(a.offset));
      box.expandByPoint(new THREE.Vector3(...a.bounds.max).add(a.offset));
    }
    return box;
  }

  _characterHeight() {
    return this.actors.length ? Math.max(...this.actors.map((a) => a.bounds.height)) : 1.7;
  }

  _rebuildGrid(floor) {
    if (this.grid) {
      this.grid.removeFromParent();
      this.grid.geometry.dispose();
      this.grid.material.dispose();
    }
    const height = this._characterHeight();
    const cell = niceStep(height / 4);
    const box = this.sceneBounds();
    const size = new THREE.Vector3();
    const centre = new THREE.Vector3();
    box.getSize(size);
    box.getCenter(centre);
    const span = Math.max(size.x, size.z, 0) + height * 6;
    const major = majorEveryFor(cell);
    // Even number of major blocks so the axes land on the centre line.
    const divisions = Math.min(300, Math.max(4 * major, 2 * major * Math.ceil(span / cell / (2 * major))));
    this.grid = buildGrid({ cell, divisions, majorEvery: major });
    // Snap to whole major blocks so the lines stay put when the layout changes.
    const snap = cell * major;
    this.grid.position.set(Math.round(centre.x / snap) * snap, floor, Math.round(centre.z / snap) * snap);
    this.scene.add(this.grid);
    // The world is in metres once one take's unit is known (a cm take next to a take of
    // unknown unit made this read "grid 5 cm" for a 5 m grid).
    // A take of unknown unit there is scaled to the others' height: the readout names it.
    const fitted = this.actors.filter((a) => a.fitted);
    this.gridInfo = {
      cell,
      ...sceneUnits(this.actors.map((a) => a.units)),
      fitted: fitted.length,
      fittedNames: fitted.map((a) => a.info.name ?? 'take'),
      reference: this.unitFit?.reference ?? null,
    };
    this.camera.near = height * 0.01;
    this.camera.far = Math.max(height * 2000, span * 10);
    this.camera.updateProjectionMatrix();
    this.controls.minDistance = height * 0.1;
    this.controls.maxDistance = Math.max(height * 200, span * 4);
  }

  /**
   * Point the camera at the takes from the view direction. `mode`: 'all' frames every take
   * over its whole motion (and stops following); 'body' frames the bodies as they stand now,
   * close, and follows their mean root, so a walk stays large on screen; 'auto' (the default)
   * is 'body' for takes that travel far (walks; see framingMode) and 'all' otherwise.
   * @returns {'all'|'body'} the framing used
   */
  frameCamera({ mode = this.framingChoice ?? 'auto' } = {}) {
    // An explicit choice (the A / F keys) stays until the next one: relayouts keep it.
    if (mode === 'all' || mode === 'body') this.framingChoice = mode;
    if (this.actors.length === 0) return 'all';
    const whole = this.sceneBounds();
    const height = this._characterHeight();
    const wholeBox = { min: whole.min.toArray(), max: whole.max.toArray() };
    const used = mode === 'body' || mode === 'all' ? mode : framingMode(wholeBox, height, this.layout);
    let box = wholeBox;
    if (used === 'body') {
      const now = bodyBox(
        this.visibleActors.map((a) => ({ positions: a.positions, frame: Math.max(a.frame, 0), points: a.points, skip: a.hiddenPoints, offset: a.offset.toArray() })),
        height,
      );
      if (now) box = now;
    }
    const pose = framingPose(box, { height, fov: this.camera.fov, aspect: this.camera.aspect, direction: this.viewDirection, symmetricX: this.layout === 'pair' });
    const target = new THREE.Vector3(...pose.target);
    this.controls.target.copy(target);
    this.camera.position.set(...pose.position);
    this.camera.lookAt(target);
    this.controls.update();
    this.framingUsed = used;
    const follow = used === 'body';
    if (follow !== this.followRoot) {
      this.followRoot = follow;
      this._emit('state', this.state());
    }
    this._followLast = null;
    if (follow) this._follow(false);
    this._needsRender = true;
    this._emit('camera', null);
    return used;
  }

  // ---- playback -----------------------------------------------------------------------

  get reference() {
    return referenceTrack(this.visibleActors);
  }

  /** Actors currently drawn (all of them unless some were hidden with setTakeVisible). */
  get visibleActors() {
    return this.actors.filter((a) => !a.hidden);
  }

  /**
   * Show or hide one take (by index in `actors`) without unloading it. Hidden takes leave
   * the layout, the clock's reference, picking and labels; the camera stays where it is.
   */
  setTakeVisible(index, visible) {
    const a = this.actors[index];
    if (!a || a.hidden === !visible) return;
    a.hidden = !visible;
    a.group.visible = Boolean(visible);
    if (a.label) a.label.style.display = visible ? '' : 'none';
    if (!visible && this.picked?.take === index) this.setPicked(null);
    this._relayout();
    a.frame = -1;
    this._applyTime(true);
    this.render();
    this._emit('state', this.state());
  }

  /**
   * Compare: take `index` starts `offset` seconds later on the common clock (negative:
   * earlier) and plays at `rate` times its speed; the loop grows to the latest end.
   */
  setTiming(index, { offset, rate } = {}) {
    const a = this.actors[index];
    if (!a) return;
    const next = { ...a.timing };
    if (offset !== undefined && Number.isFinite(Number(offset))) next.offset = Math.min(Math.max(Number(offset), -3600), 3600);
    if (rate !== undefined && Number(rate) > 0) next.rate = Math.min(Math.max(Number(rate), 0.1), 10);
    a.timing = next;
    a.frame = -1;
    this._applyTime(true);
    this.render();
    this._emit('state', this.state());
  }

  /** Whether some visible take is offset or rescaled in time. */
  get comparing() {
    return this.visibleActors.some((a) => a.timing && (a.timing.offset !== 0 || a.timing.rate !== 1));
  }

  /** Frame count and rate of the common clock: the reference take's, or for compare the
   *  reference's rate over the compare loop. */
  get _clock() {
    const ref = this.reference;
    if (!ref) return null;
    if (!this.comparing) return { frames: ref.frames, fps: ref.fps };
    const d = compareDuration(this.visibleActors.map((a) => ({ frames: a.frames, fps: a.fps, ...a.timing })));
    return { frames: Math.max(Math.round(d * ref.fps), 1), fps: ref.fps };
  }

  /** Loop length in seconds: the longest take (with compare offsets, the latest end). */
  get duration() {
    const c = this._clock;
    return c ? takeDuration(c.frames, c.fps) : 0;
  }

  get fps() {
    return this.reference?.fps ?? 30;
  }

  /** Number of frames of the reference (longest) take; the scrubber's range. */
  get frameCount() {
    return this._clock?.frames ?? 0;
  }

  /** Frame of the reference take at the current time. */
  get frame() {
    const c = this._clock;
    return c ? frameAt(this.time, c.frames, c.fps) : 0;
  }

  get _lastFrameTime() {
    const c = this._clock;
    return c ? timeOfFrame(Math.max(c.frames - 1, 0), c.fps) : 0;
  }

  /** Frame a take shows at the current time (its offset and rate applied). */
  frameOf(actor) {
    return frameAt(takeTime(this.time, actor.timing), actor.frames, actor.fps);
  }

  play() {
    if (this.actors.length === 0) return;
    // Pressing play at the end of a non-looping take starts it again, like any media player.
    if (!this.loop && this.time >= this._lastFrameTime) this.time = 0;
    this.playing = true;
    this._lastTick = null;
    this._emit('state', this.state());
  }

  pause() {
    this.playing = false;
    this._emit('state', this.state());
  }

  toggle() {
    if (this.playing) this.pause();
    else this.play();
  }

  setSpeed(speed) {
    this.speed = Math.min(Math.max(Number(speed) || 1, 0.1), 4);
    this._emit('state', this.state());
  }

  setLoop(loop) {
    this.loop = Boolean(loop);
    this._emit('state', this.state());
  }

  setTime(seconds) {
    const t = Number(seconds) || 0;
    this.time = Math.min(Math.max(t, 0), this.loop ? Math.max(this.duration - 1e-9, 0) : this._lastFrameTime);
    this._applyTime(true);
    this.render();
  }

  /** Jump to a frame of the reference take. */
  setFrame(n) {
    const ref = this._clock;
    if (!ref) return;
    const f = Math.min(Math.max(Math.round(Number(n) || 0), 0), ref.frames - 1);
    this.time = timeOfFrame(f, ref.fps);
    this._applyTime(true);
    this.render();
  }

  step(delta) {
    const ref = this._clock;
    if (!ref) return;
    this.pause();
    let f = this.frame + delta;
    if (this.loop) f = ((f % ref.frames) + ref.frames) % ref.frames;
    this.setFrame(f);
  }

  setFollowRoot(on) {
    this.followRoot = Boolean(on);
    this._followLast = null;
    if (this.followRoot) this._follow(true);
    this._needsRender = true;
    this._emit('state', this.state());
  }

  state() {
    return {
      playing: this.playing,
      time: this.time,
      duration: this.duration,
      frame: this.frame,
      frameCount: this.frameCount,
      fps: this.fps,
      speed: this.speed,
      loop: this.loop,
      layout: this.layout,
      followRoot: this.followRoot,
      drawing: this.drawing,
      overlays: { ...this.overlays },
      timing: this.actors.map((a) => ({ ...a.timing })),
    };
  }

  _applyTime(force = false) {
    let changed = false;
    for (const a of this.actors) {
      if (a.hidden) continue;
      if (a.showFrame(this.frameOf(a))) changed = true;
    }
    const frame = this.frame;
    if (changed || force || frame !== this._lastFrame) {
      this._lastFrame = frame;
      this._needsRender = true;
      if (this.followRoot) this._follow(false);
      this._updateMarker();
      this._updateOverlays();
      this._emit('frame', { frame, time: this.time, frames: this.actors.map((a) => a.frame) });
      return true;
    }
    return changed;
  }

  /** Mean root of all takes, on the floor plane (height is ignored to avoid bobbing). */
  _meanRoot() {
    const sum = new THREE.Vector3();
    const v = new THREE.Vector3();
    const shown = this.visibleActors;
    for (const a of shown) sum.add(a.rootWorld(v));
    return sum.divideScalar(Math.max(shown.length, 1));
  }

  _follow(snap) {
    if (this.actors.length === 0) return;
    const mean = this._meanRoot();
    if (snap || !this._followLast) {
      const dx = mean.x - this.controls.target.x;
      const dz = mean.z - this.controls.target.z;
      if (snap) {
        this.controls.target.x += dx;
        this.controls.target.z += dz;
        this.camera.position.x += dx;
        this.camera.position.z += dz;
      }
      this._followLast = mean;
      return;
    }
    const dx = mean.x - this._followLast.x;
    const dz = mean.z - this._followLast.z;
    this.controls.target.x += dx;
    this.controls.target.z += dz;
    this.camera.position.x += dx;
    this.camera.position.z += dz;
    this._followLast = mean;
  }

  _tick(now) {
    if (this._disposed) return;
    if (this.playing) {
      const last = this._lastTick ?? now;
      // Cap the step so a backgrounded tab does not jump ahead on return.
      const dt = Math.min((now - last) / 1000, 0.1);
      const { time, ended } = advance(this.time, dt * this.speed, this.duration, this._lastFrameTime, this.loop);
      this.time = time;
      if (ended) {
        this.playing = false;
        this._emit('state', this.state());
      }
    }
    this._lastTick = now;
    const moved = this._applyTime(false);
    const orbited = this.controls.update();
    if (this.playing || moved || orbited || this._needsRender) this.render();
  }

  /** Ask for a redraw on the next animation frame (after changing the scene from outside). */
  invalidate() {
    this._needsRender = true;
  }

  render() {
    this._needsRender = false;
    this.renderCount += 1;
    this.renderer.render(this.scene, this.camera);
    this._updateLabels();
  }

  // ---- picking ------------------------------------------------------------------------

  /**
   * The joint under a viewport point: a ray hit on a joint sphere, else the nearest
   * projected joint within a few pixels (joints are small on a zoomed-out view).
   * @returns {null | {take:number, point:number, name:string, takeName:string, endSite:boolean}}
   */
  pick(clientX, clientY) {
    const rect = this.renderer.domElement.getBoundingClientRect();
    if (rect.width === 0 || rect.height === 0) return null;
    const ndc = new THREE.Vector2(
      ((clientX - rect.left) / rect.width) * 2 - 1,
      -((clientY - rect.top) / rect.height) * 2 + 1,
    );
    this.camera.updateMatrixWorld();
    this.raycaster.setFromCamera(ndc, this.camera);
    // The joint spheres' matrices are current only while the stick figure is drawn.
    const hits = this.raycaster.intersectObjects(
      this.visibleActors.filter((a) => a.drawn === 'stick').map((a) => a.joints),
      false,
    );
    const hit = hits.find((h) => h.instanceId !== undefined);
    if (hit) return this._pickResult(this.actors.indexOf(hit.object.userData.actor), hit.instanceId);
    let best = null;
    const v = new THREE.Vector3();
    const px = clientX - rect.left;
    const py = clientY - rect.top;
    this.actors.forEach((a, t) => {
      if (a.hidden) return;
      for (let p = 0; p < a.points; p += 1) {
        if (a.hiddenPoints[p]) continue;
        a.worldPoint(p, v).project(this.camera);
        if (v.z < -1 || v.z > 1) continue;
        const sx = ((v.x + 1) / 2) * rect.width;
        const sy = ((1 - v.y) / 2) * rect.height;
        const d = Math.hypot(sx - px, sy - py);
        if (d <= PICK_RADIUS_PX && (!best || d < best.d)) best = { d, t, p };
      }
    });
    if (best) return this._pickResult(best.t, best.p);
    // Else a click on a body part picks the nearer joint of the bone under it.
    const bodies = this.visibleActors.filter((a) => a.drawn === 'body');
    const onBody = this.raycaster.intersectObjects(bodies.flatMap((a) => a.body.pickables()), false).find((h) => h.instanceId !== undefined);
    if (!onBody) return null;
    const a = bodies.find((b) => b.body.pickables().includes(onBody.object));
    const joint = a.body.jointAt(onBody.object, onBody.instanceId, onBody.point.clone().sub(a.offset), a.positions, a.frame, a.points);
    return joint === null ? null : this._pickResult(this.actors.indexOf(a), joint);
  }

  _pickResult(t, p) {
    const a = this.actors[t];
    const parent = a.parents[p];
    return {
      take: t,
      point: p,
      name: a.names[p],
      parent: parent >= 0 ? a.names[parent] : null,
      endSite: Boolean(a.endSite[p]),
      takeName: a.info.name ?? `take ${t + 1}`,
      color: a.info.color,
    };
  }

  /** Select a joint (or null); the marker follows it during playback. */
  setPicked(picked) {
    this.picked = picked;
    this._updateMarker();
    this._updateOverlays();
    this.render();
    this._emit('pick', picked ? this.describePicked() : null);
  }

  /** The picked joint with its current position in the take's own units. */
  describePicked() {
    if (!this.picked) return null;
    const a = this.actors[this.picked.take];
    if (!a) return null;
    const i = (a.frame * a.points + this.picked.point) * 3;
    const k = 1 / a.unitToWorld;
    const position = [a.positions[i] * k, a.positions[i + 1] * k, a.positions[i + 2] * k];
    return {
      ...this.picked,
      frame: a.frame,
      units: a.units,
      missing: !position.every(Number.isFinite),
      position,
    };
  }

  _updateMarker() {
    const a = this.picked ? this.actors[this.picked.take] : null;
    if (!a) {
      this.marker.visible = false;
      return;
    }
    a.worldPoint(this.picked.point, this.marker.position);
    this.marker.scale.setScalar(a.jointRadius * 2.2);
    const p = this.marker.position;
    this.marker.visible = Number.isFinite(p.x) && Number.isFinite(p.y) && Number.isFinite(p.z);
    this._emit('pickmove', this.describePicked());
  }

  // ---- labels & layout ----------------------------------------------------------------

  _updateLabels() {
    const w = this.container.clientWidth;
    const h = this.container.clientHeight;
    const v = new THREE.Vector3();
    const shown = [];
    const obstacles = [];
    this.camera.updateMatrixWorld();
    for (const a of this.actors) {
      if (a.hidden) continue;
      const box = a.screenBox(this.camera, w, h, v);
      if (box) obstacles.push(box);
      if (!a.label) continue;
      a.headWorld(v);
      v.project(this.camera);
      const visible = v.z > -1 && v.z < 1;
      a.label.style.display = visible ? '' : 'none';
      if (!visible) continue;
      // Anchored at the figure (its root, moving with it), just above its drawn top; sizes
      // measured; y is the label's bottom edge.
      const x = ((v.x + 1) / 2) * w;
      const top = box ? box.y0 - 4 : ((1 - v.y) / 2) * h - 8;
      shown.push({ a, x, y: top, w: a.label.offsetWidth || 160, h: a.label.offsetHeight || 34 });
    }
    // Overlaid takes share a head position and takes side by side can stand close: labels
    // are kept apart, off every figure, and wholly inside the stage.
    const spots = placeLabels(shown, { width: w, height: h, obstacles });
    shown.forEach(({ a }, i) => {
      a.label.style.transform = `translate(${spots[i].x.toFixed(1)}px, ${spots[i].y.toFixed(1)}px) translate(-50%, -100%)`;
    });
  }

  /**
   * How each visible take is framed on screen (CSS px of the container): the projected
   * height of its standing box (feet to the top of its whole-take bounds, at the box centre)
   * and the screen x of that centre; `scale` = px per world unit there (the height over the
   * take's own height, so takes of different heights compare). Tests compare Left and Right.
   * @returns {{name: string, height: number, scale: number, centreX: number, distance: number}[]}
   */
  framing() {
    const w = this.container.clientWidth;
    const h = this.container.clientHeight;
    this.camera.updateMatrixWorld();
    const foot = new THREE.Vector3();
    const head = new THREE.Vector3();
    return this.visibleActors.map((a) => {
      const cx = (a.bounds.min[0] + a.bounds.max[0]) / 2 + a.offset.x;
      const cz = (a.bounds.min[2] + a.bounds.max[2]) / 2 + a.offset.z;
      foot.set(cx, a.bounds.min[1] + a.offset.y, cz);
      head.set(cx, a.bounds.min[1] + a.bounds.height + a.offset.y, cz);
      const distance = foot.clone().lerp(head, 0.5).distanceTo(this.camera.position);
      foot.project(this.camera);
      head.project(this.camera);
      const px = ((head.y - foot.y) / 2) * h;
      return { name: a.info.name ?? '', height: px, scale: px / a.bounds.height, centreX: ((foot.x + 1) / 2) * w, distance };
    });
  }

  resize() {
    const w = Math.max(this.container.clientWidth, 1);
    const h = Math.max(this.container.clientHeight, 1);
    this.renderer.setSize(w, h, false);
    const { left, right, top, bottom } = this.insets;
    // Insets larger than the viewport would invert the frame: keep at least 40 % free.
    const fw = Math.max(w - left - right, w * 0.4);
    const fh = Math.max(h - top - bottom, h * 0.4);
    this.camera.aspect = fw / fh;
    if (fw < w || fh < h) this.camera.setViewOffset(fw, fh, -Math.min(left, w - fw), -Math.min(top, h - fh), w, h);
    else this.camera.clearViewOffset();
    this.camera.updateProjectionMatrix();
    if (!this._disposed) this.render();
  }

  dispose() {
    if (this._disposed) return;
    this._disposed = true;
    this.renderer.setAnimationLoop(null);
    this._resizeObserver.disconnect();
    this.renderer.domElement.removeEventListener('pointerdown', this._onPointerDown);
    this.renderer.domElement.removeEventListener('pointerup', this._onPointerUp);
    this.controls.dispose();
    for (const a of this.actors) a.dispose();
    this.actors = [];
    if (this.grid) {
      this.grid.geometry.dispose();
      this.grid.material.dispose();
    }
    this.marker.geometry.dispose();
    this.marker.material.dispose();
    this.labelLayer.remove();
    this.noteLayer.remove();
    this.renderer.dispose();
    this.renderer.domElement.remove();
    this.listeners.clear();
  }
}
