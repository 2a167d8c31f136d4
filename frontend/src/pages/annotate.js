import '../styles/annotate.css';
import {
  createAnnotation,
  createSegment,
  deleteAnnotation,
  deleteSegment,
  getAgreement,
  getEffortSuggestions,
  getFrames,
  getMe,
  getTake,
  getTakeVideo,
  listAnnotations,
  listPanels,
  listSegments,
  updateAnnotation,
  updateSegment,
  updateTakeVideo,
  uploadTakeVideo,
} from '../api/index.js';
import { renderAgreement } from '../ui/annotate/agreementTable.js';
import { buildEditor, editorView, renderEditor, renderEditorFocus } from '../ui/annotate/form.js';
import { downloadExport, exportFileName, exportUrl, importFile, importSummary, isPlainClick } from '../ui/annotate/io.js';
import { isDeleteShortcut, keyCommand } from '../ui/annotate/keyboard.js';
import { liveModel, timelineModel } from '../ui/annotate/lanes.js';
import {
  EDITABLE_FIELDS,
  createBody,
  draftFromAnnotation,
  editable,
  initialState,
  isOwn,
  lockNotice,
  newDraft,
  patchFor,
  refreshLock,
  replaceById,
  rolesOf,
  segmentFor,
  selectedAnnotation,
  spanLabel,
  spanErrorFor,
} from '../ui/annotate/model.js';
import { markStatusBox, showMessage, undoToast } from '../ui/annotate/notices.js';
import { curveData, curvesLane } from '../ui/annotate/curves.js';
import { copyPlan, copySummary, newestSuggestion } from '../ui/annotate/suggestion.js';
import { renderSegments, renderSplitHint, splitNames } from '../ui/annotate/segments.js';
import { History, changedFields, stepAction } from '../ui/annotate/history.js';
import { bindTimeline, movePlayhead, renderTimeline } from '../ui/annotate/timeline.js';
import { CODEC_NAMES, VideoLink, hasFootage, nudgeSync, renderVideoPanel } from '../ui/annotate/video.js';
import { ZOOM_STEP, clampView, dragEdge, followFrame, fullView, loopJump, neighbourAnnotation, zoomView } from '../ui/annotate/view.js';
import { el } from '../ui/dom.js';
import { BODY_REGIONS, nudgeValue, regionLabel } from '../ui/effort.js';
import { describeError } from '../ui/errors.js';
import { formatClock, formatCount, formatFps } from '../ui/format.js';
import { IDLE, checkTypedSpan, markReducer } from '../ui/marking.js';
import { panelName } from '../ui/panels.js';
import { panelContext } from '../ui/work.js';
import { splitPlan } from '../ui/timeline.js';
import { bindTransport, guardSpaceKeyup, handleTransportKey, isTyping } from '../ui/transport.js';
import { mountViewControls } from '../ui/viewControls.js';
import { MotionViewer } from '../viewer/MotionViewer.js';

/**
 * Annotation page (/annotate/<take>/): the take in a MotionViewer, a timeline of Effort
 * annotation tiers (one row per body region, segments and disagreement spans as their own
 * tiers), real-time span marking with [ and ] while the take plays, an editor for the
 * four signed Effort factors, state/drive, confidence and comment, segment tools, the
 * agreement table and import/export. Editing needs the laban_expert (or admin) role.
 *
 * One controller: `state` is the page's plain state object (ui/annotate/model.js), the
 * ui/annotate modules draw it and report the user's input back here, and `onError` is where
 * a failure to start ends up. Pure helpers live in those modules, never in this file.
 */
class AnnotatePage {
  constructor(doc = document) {
    this.doc = doc;
    this.state = initialState();
    this.viewer = null;
    this.editor = null;
    this.agreementSerial = 0;
    this.status = markStatusBox(this.$('mark-status'), () => this.state.mark);
    this.undo = undoToast();
    this.history = new History();
    this.undoing = false;
    this.videoLink = null;
    this.videoSave = null;
  }

  $(id) {
    return this.doc.getElementById(id);
  }

  /** A failure that stops the page: said in the stage's message box. */
  onError(err, title = 'The annotation page failed to start') {
    console.error(err);
    showMessage(this.$('an-message'), 'error', title, [describeError(err)]);
  }

  // ---- start -----------------------------------------------------------------------------

  async start() {
    this.exposeHooks();
    const s = this.state;
    const m = window.location.pathname.match(/\/annotate\/(\d+)\/?/);
    if (!m) {
      showMessage(this.$('an-message'), 'error', 'No take', ['Open this page as /annotate/<take id>/.']);
      return;
    }
    s.takeId = m[1];
    const viewer = new MotionViewer(this.$('an-stage'), { labels: false });
    this.viewer = viewer;
    // The viewer's Follow root / Reset view, so the feet stay in view while the walker travels.
    const bar = this.doc.querySelector('.an-transport');
    mountViewControls(viewer, bar, { before: bar.querySelector('.spacer'), idPrefix: 'an-view' });
    this.bindControls();
    this.editor = buildEditor(this.$('editor'), this.editorHandlers());
    this.renderEditor();
    this.bindKeys();
    bindTimeline(this.$('timeline'), this.timelineHandlers());
    viewer.on('frame', ({ frame }) => {
      const jump = viewer.playing ? loopJump(this.state.loop, frame) : null;
      if (jump !== null) {
        viewer.setFrame(jump);
        return;
      }
      this.renderTransport();
      this.updatePlayhead();
      this.syncVideo();
    });
    viewer.on('state', () => {
      this.renderTransport();
      this.syncVideo();
    });

    let take;
    let frames;
    try {
      [take, frames] = await Promise.all([getTake(s.takeId), getFrames(s.takeId)]);
    } catch (err) {
      s.loadError = describeError(err);
      this.onError(err, `Take #${s.takeId} could not be loaded`);
      return;
    }
    this.showTake(take, frames);
    await Promise.all([this.loadAnnotations(), this.loadSuggestions(), this.loadVideo()]);
    this.renderVideo();
    this.renderAll();
    this.renderTransport();
    s.ready = true;
    this.doc.body.dataset.annotateReady = 'true';
    this.loadAgreement();
  }

  /**
   * The take's machine suggestions (newest first). A failure only hides the lane: the page is
   * about the experts' annotations, and a server without the Effort model has none.
   */
  async loadSuggestions() {
    const s = this.state;
    try {
      s.suggestions = await getEffortSuggestions(s.takeId);
      s.suggestionError = null;
    } catch (err) {
      s.suggestions = [];
      s.suggestionError = describeError(err);
    }
    this.doc.body.dataset.suggestion = newestSuggestion(s.suggestions) ? 'shown' : 'none';
  }

  /**
   * "Copy into my annotation": the mean suggested value per factor over the span (the draft's,
   * the selected annotation's, or the whole take), rounded to 0.1, into the editor. Nothing is
   * saved here: the expert corrects the values and saves through the normal path.
   */
  copySuggestion() {
    const s = this.state;
    const sug = newestSuggestion(s.suggestions);
    if (!sug || !s.canAnnotate) return null;
    if (s.lock.blocked) {
      this.status.flash(`${panelName(s.lock.blocked)} is closed: no new annotations on this take.`);
      return null;
    }
    const plan = copyPlan(s, sug);
    if (!(plan.end > plan.start)) {
      this.status.flash('The suggestion covers no frames of this take.');
      return null;
    }
    const selected = selectedAnnotation(s);
    if (!s.draft) {
      // A read-only selection (someone else's) or nothing: a new annotation over that span.
      s.mark = IDLE;
      s.selectedId = null;
      s.draft = newDraft(plan.start, plan.end, plan.source === 'selection' && selected ? selected.body_region : 'whole_body');
      s.region = s.draft.body_region;
    }
    for (const [key, value] of Object.entries(plan.values)) if (value !== null) s.draft[key] = value;
    s.error = null;
    const missing = plan.missing.length ? ` (no suggestion for ${plan.missing.join(', ')}: left as it was)` : '';
    this.status.flash(`Copied the model's mean over frames ${plan.start}–${plan.end}: ${copySummary(plan.values) || 'nothing'}${missing}. Correct it and save.`);
    this.renderEditing();
    return { start: plan.start, end: plan.end, source: plan.source, values: { ...plan.values } };
  }

  showTake(take, frames) {
    const s = this.state;
    s.take = take;
    s.frames = frames;
    s.frameCount = frames.frames;
    s.fps = frames.fps;
    const name = take.name || `Take ${s.takeId}`;
    this.doc.title = `Annotate ${take.name || `take ${s.takeId}`} · Expressive Motion Studio`;
    this.$('an-take-title').replaceChildren(
      el('div', { class: 'an-take-name', text: name }),
      el('div', { class: 'an-take-meta', text: [`#${s.takeId}`, `${formatCount(frames.frames)} frames`, `${formatFps(frames.fps)} fps`, formatClock(frames.frames / frames.fps), take.performer, take.content, take.style].filter(Boolean).join(' · ') }),
    );
    this.viewer.addTake(frames, { name });
    this.viewer.setFrame(0);
    this.chooseCurves(s.curveChoice, { render: false });
  }

  /** Roles, annotations, segments and panels; what fails is listed, the rest still shows. */
  async loadAnnotations() {
    const s = this.state;
    const [me, annotations, segments, panels] = await Promise.allSettled([getMe(), listAnnotations(s.takeId), listSegments(s.takeId), listPanels()]);
    s.me = me.status === 'fulfilled' ? me.value : { username: '', roles: [] };
    Object.assign(s, rolesOf(s.me));
    this.doc.body.dataset.annotateMode = s.canAnnotate ? 'edit' : 'readonly';
    const problems = [];
    if (me.status === 'rejected') problems.push(`Your roles could not be loaded (${describeError(me.reason)}); the page is read-only.`);
    if (annotations.status === 'fulfilled') s.annotations = annotations.value;
    else problems.push(`Annotations: ${describeError(annotations.reason)}`);
    if (segments.status === 'fulfilled') s.segments = segments.value;
    else problems.push(`Segments: ${describeError(segments.reason)}`);
    // Without the panels the page cannot tell frozen annotations; the server still refuses them.
    if (panels.status === 'fulfilled') s.panels = panels.value;
    refreshLock(s);
    this.renderPanelStrip();
    this.$('mark-buttons').hidden = !s.canAnnotate || Boolean(s.lock.blocked);
    this.bindIo();
    if (problems.length) showMessage(this.$('an-message'), 'error', 'Some data could not be loaded', problems);
    else this.$('an-message').hidden = true;
  }

  exposeHooks() {
    const page = this;
    window.__annotate = {
      get ready() {
        return page.state.ready;
      },
      get take() {
        return page.state.take;
      },
      get annotations() {
        return page.state.annotations.slice();
      },
      /** Open [start, end) (end exclusive) in the editor as a new annotation. */
      mark(start, end) {
        const s = page.state;
        s.selectedId = null;
        s.draft = null;
        page.dispatchMark({ type: 'set', start, end });
        return s.draft ? { start: s.draft.start_frame, end: s.draft.end_frame } : null;
      },
      save: () => page.save(),
      remove: () => page.removeSelected(),
      undo: () => page.undoLast(),
      redo: () => page.redoLast(),
      /** The timeline's window of frames {start, end} (the whole take when not zoomed). */
      get view() {
        const s = page.state;
        return s.view ?? fullView(s.frameCount);
      },
      setView: (start, end) => page.setView({ start, end }),
      get history() {
        return { undo: page.history.undoLabel, redo: page.history.redoLabel };
      },
      /** The newest whole-body machine suggestion shown in the lane (null when none). */
      get suggestion() {
        return newestSuggestion(page.state.suggestions);
      },
      /** "Copy into my annotation": the span and values put in the editor (null when refused). */
      copySuggestion: () => page.copySuggestion(),
      select: (id) => page.select(id),
      state: page.state,
      viewer: () => page.viewer,
      /** The reference video element (null when the take has none). */
      video: () => page.videoLink?.video ?? null,
    };
  }

  // ---- marking and selection ---------------------------------------------------------------

  /** Span marking transitions; a finished span opens in the editor. */
  dispatchMark(action) {
    const s = this.state;
    if (!s.canAnnotate) return;
    if (s.lock.blocked) {
      this.status.flash(`${panelName(s.lock.blocked)} is closed: no new annotations on this take.`);
      return;
    }
    const before = s.mark;
    s.mark = markReducer(s.mark, action, s.frameCount);
    if (s.mark.phase === 'span' && before !== s.mark) {
      const { start, end } = s.mark;
      if (s.draft && s.draft.id === null) {
        s.draft.start_frame = start;
        s.draft.end_frame = end;
      } else {
        s.selectedId = null;
        s.draft = newDraft(start, end, s.draft?.body_region ?? s.region);
      }
      s.error = null;
    }
    this.renderEditing();
  }

  cancelEditing() {
    const s = this.state;
    // A mark in progress is cancelled first; an open span / draft goes with the next Esc.
    if (s.mark.phase === 'started' || s.mark.phase === 'dragging') s.mark = IDLE;
    else if (s.draft || s.mark.phase === 'span') {
      s.mark = IDLE;
      s.draft = null;
      s.selectedId = null;
    } else s.selectedId = null;
    s.error = null;
    this.renderEditing();
  }

  select(id) {
    const s = this.state;
    s.selectedId = id;
    s.mark = IDLE;
    s.error = null;
    const a = selectedAnnotation(s);
    s.draft = editable(s, a) ? draftFromAnnotation(a) : null;
    if (a) s.region = a.body_region;
    this.renderEditing();
  }

  /** A saved or restored annotation becomes the selected one, open in the editor. */
  open(saved) {
    const s = this.state;
    s.mark = IDLE;
    s.selectedId = saved.id;
    s.draft = draftFromAnnotation(saved);
    s.region = saved.body_region;
  }

  // ---- saving --------------------------------------------------------------------------------

  async save() {
    const s = this.state;
    const d = s.draft;
    if (!d || s.saving || !s.canAnnotate) return null;
    if (spanErrorFor(s, d)) {
      s.error = null;
      this.renderEditor();
      this.editor.start.focus();
      return null;
    }
    if (!(d.end_frame > d.start_frame)) {
      s.error = 'The span is empty: its end must come after its start.';
      this.renderEditor();
      return null;
    }
    s.saving = true;
    s.error = null;
    this.renderEditor();
    try {
      let saved;
      if (d.id === null) {
        saved = await createAnnotation(createBody(s.takeId, d, segmentFor(s.segments, d.start_frame, d.end_frame)?.id));
        s.annotations.push(saved);
        this.history.push({ label: `create ${spanLabel(saved)}`, steps: [{ kind: 'annotation', before: null, after: saved }] });
      } else {
        const original = s.annotations.find((a) => a.id === d.id);
        const patch = patchFor(original, d);
        saved = Object.keys(patch).length ? await updateAnnotation(d.id, patch) : original;
        s.annotations = replaceById(s.annotations, saved);
        if (saved !== original) this.history.push({ label: `edit ${spanLabel(saved)}`, steps: [{ kind: 'annotation', before: original, after: saved }] });
      }
      s.saving = false;
      this.open(saved);
      this.status.flash(`Saved ${spanLabel(saved)}`);
      this.renderAll();
      this.loadAgreement();
      return saved;
    } catch (err) {
      this.writeFailed(err);
      return null;
    }
  }

  async removeSelected() {
    const s = this.state;
    const a = selectedAnnotation(s);
    if (!editable(s, a) || s.saving) return false;
    s.saving = true;
    this.renderEditor();
    try {
      await deleteAnnotation(a.id);
      s.annotations = s.annotations.filter((x) => x.id !== a.id);
      s.selectedId = null;
      s.draft = null;
      s.saving = false;
      this.renderAll();
      this.history.push({ label: `delete ${spanLabel(a)}`, steps: [{ kind: 'annotation', before: a, after: null }] });
      const entry = this.history.done.at(-1);
      this.undo.show(`Deleted ${spanLabel(a)}`, () => this.undoDelete(entry));
      this.loadAgreement();
      return true;
    } catch (err) {
      this.writeFailed(err);
      return false;
    }
  }

  /**
   * The toast's Undo: re-creates the deleted annotation with the same values, as Ctrl+Z does
   * while the deletion is the newest edit (after newer edits Ctrl+Z undoes those first).
   */
  async undoDelete(entry) {
    if (this.history.done.at(-1) !== entry) {
      this.status.flash('Newer edits came after the deletion: press Ctrl+Z to undo them in turn.');
      return false;
    }
    const ok = await this.undoLast();
    if (ok) this.status.flash('Annotation restored');
    return ok;
  }

  // ---- undo / redo ------------------------------------------------------------------------------

  /** Carries one history step out through the API and into the page's lists; the new record. */
  async applyStep(step) {
    const s = this.state;
    const action = stepAction(step);
    const list = step.kind === 'annotation' ? 'annotations' : 'segments';
    if (action === 'delete') {
      await (step.kind === 'annotation' ? deleteAnnotation(step.before.id) : deleteSegment(step.before.id));
      s[list] = s[list].filter((x) => x.id !== step.before.id);
      if (step.kind === 'annotation' && s.selectedId === step.before.id) {
        s.selectedId = null;
        s.draft = null;
      }
      if (step.kind === 'segment' && s.selectedSegment === step.before.id) s.selectedSegment = null;
      return null;
    }
    let saved;
    if (action === 'create') {
      const rec = step.after;
      saved =
        step.kind === 'annotation'
          ? await createAnnotation(createBody(s.takeId, rec, rec.segment && s.segments.some((x) => x.id === rec.segment) ? rec.segment : null))
          : await createSegment({ take: Number(s.takeId), name: rec.name, start_frame: rec.start_frame, end_frame: rec.end_frame, ...(rec.notes ? { notes: rec.notes } : {}) });
      s[list].push(saved);
      this.history.remap(step.kind, rec.id, saved.id);
    } else {
      const fields = step.kind === 'annotation' ? [...EDITABLE_FIELDS, 'segment'] : ['name', 'start_frame', 'end_frame'];
      const patch = changedFields(step, fields);
      saved = step.kind === 'annotation' ? await updateAnnotation(step.after.id, patch) : await updateSegment(step.after.id, patch);
      s[list] = replaceById(s[list], saved);
    }
    if (step.kind === 'annotation' && (s.selectedId === saved.id || action === 'create')) this.open(saved);
    return saved;
  }

  /** Ctrl+Z: the newest edit of the session undone (a refused step leaves it in place). */
  async undoLast() {
    return this.travel('undo');
  }

  async redoLast() {
    return this.travel('redo');
  }

  async travel(direction) {
    const s = this.state;
    if (this.undoing || (!s.canAnnotate && !s.canSegment)) return false;
    const plan = direction === 'undo' ? this.history.peekUndo() : this.history.peekRedo();
    if (!plan) {
      this.status.flash(direction === 'undo' ? 'Nothing to undo' : 'Nothing to redo');
      return false;
    }
    this.undoing = true;
    this.undo.hide();
    let applied = 0;
    try {
      for (let i = 0; i < plan.steps.length; i += 1) {
        // Read each step afresh: a step that re-creates a record remaps the ids the later
        // steps name (a segment deleted, then the annotations relinked to it).
        const steps = (direction === 'undo' ? this.history.peekUndo() : this.history.peekRedo()).steps;
        await this.applyStep(steps[i]);
        applied += 1;
      }
      if (direction === 'undo') this.history.commitUndo(plan.entry);
      else this.history.commitRedo(plan.entry);
      s.error = null;
      this.status.flash(`${direction === 'undo' ? 'Undone' : 'Redone'}: ${plan.entry.label}`);
      return true;
    } catch (err) {
      // What went through stays done; the history keeps only the rest (see commitPart).
      this.history.commitPart(plan.entry, applied, direction);
      const part = applied ? ` (${applied} of ${plan.steps.length} steps went through)` : '';
      this.writeFailed(err, `${direction === 'undo' ? 'Undo' : 'Redo'} failed${part}: `);
      return false;
    } finally {
      this.undoing = false;
      refreshLock(s);
      this.renderAll();
      this.loadAgreement();
    }
  }

  /** A save, delete or undo the server refused: said in the editor, which stays as it was. */
  writeFailed(err, prefix = '') {
    this.state.saving = false;
    this.state.error = `${prefix}${describeError(err)}`;
    this.renderEditor();
  }

  // ---- editor input ----------------------------------------------------------------------------

  editorHandlers() {
    const s = this.state;
    const withDraft = (fn) => (...args) => {
      if (s.draft) fn(...args);
    };
    return {
      factor: withDraft((key, value) => {
        s.draft[key] = value;
        s.activeFactor = key;
        this.renderEditor();
      }),
      factorFocus: (key) => {
        s.activeFactor = key;
        renderEditorFocus(this.editor, key);
      },
      region: withDraft((key) => {
        s.draft.body_region = key;
        s.region = key;
        this.renderTimeline();
      }),
      stateDrive: withDraft((value) => {
        s.draft.state_drive = value;
      }),
      confidence: withDraft((value) => {
        s.draft.confidence = value;
        this.renderEditor();
      }),
      comment: withDraft((text) => {
        s.draft.comment = text;
      }),
      span: withDraft((startText, endText) => {
        // A bad span is refused with a message (and Save stays refused) instead of being
        // clamped into a span nobody typed; the error belongs to this draft only.
        const span = checkTypedSpan(startText, endText, s.frameCount);
        if (span.error) {
          s.spanError = { draft: s.draft, message: span.error };
          this.renderEditor();
          return;
        }
        s.spanError = null;
        s.draft.start_frame = span.start;
        s.draft.end_frame = span.end;
        this.renderTimeline();
        this.renderEditor();
      }),
      save: () => this.save(),
      remove: () => this.removeSelected(),
      cancel: () => this.cancelEditing(),
      playSpan: () => {
        const d = s.draft ?? selectedAnnotation(s);
        if (!d) return;
        this.viewer.setFrame(d.start_frame);
        this.viewer.play();
      },
    };
  }

  // ---- timeline input ----------------------------------------------------------------------------

  timelineHandlers() {
    const s = this.state;
    return {
      frameCount: () => s.frameCount,
      canAnnotate: () => s.canAnnotate,
      ready: () => Boolean(s.frames),
      view: () => s.view ?? fullView(s.frameCount),
      setView: (view) => this.setView(view),
      edgeMove: (target, boundary) => this.edgeMove(target, boundary),
      edgeEnd: (target) => this.edgeEnd(target),
      selectAnnotation: (id) => this.select(id),
      selectSegment: (id) => this.goToSegment(s.segments.find((x) => x.id === id) ?? { id }),
      seek: (frame, { pause = false } = {}) => {
        if (pause) this.viewer.pause();
        this.viewer.setFrame(frame);
      },
      dragStart: (region, frame) => {
        s.region = region;
        if (s.draft && s.draft.id !== null) {
          s.draft = null;
          s.selectedId = null;
        }
        if (s.draft) s.draft.body_region = region;
        this.dispatchMark({ type: 'dragStart', frame });
      },
      dragMove: (frame) => this.dispatchMark({ type: 'dragMove', frame }),
      dragEnd: (region) => {
        if (s.draft && s.draft.id === null) s.draft.body_region = region;
        else s.draft = null;
        s.region = region;
        this.dispatchMark({ type: 'dragEnd' });
      },
    };
  }

  // ---- view, edges and loop -----------------------------------------------------------------------

  /** The timeline's window (clamped to the take); the whole take is stored as null. */
  setView(view) {
    const s = this.state;
    const v = clampView(view, s.frameCount);
    s.view = v.start <= 0 && v.end >= s.frameCount ? null : v;
    this.renderTimeline();
  }

  /** + / - / \\ and the zoom buttons: zoom about the playhead (when in view), or show all. */
  zoomStep(dir) {
    const s = this.state;
    const view = s.view ?? fullView(s.frameCount);
    if (dir === 0) return this.setView(fullView(s.frameCount));
    const f = this.viewer.frame + 0.5;
    const anchor = f >= view.start && f <= view.end ? f : (view.start + view.end) / 2;
    return this.setView(zoomView(view, s.frameCount, dir > 0 ? ZOOM_STEP : 1 / ZOOM_STEP, anchor));
  }

  /** The record an edge drag moves, if the signed-in user may change it. */
  edgeRecord(target) {
    const s = this.state;
    if (target.kind === 'annotation') {
      const a = s.annotations.find((x) => x.id === target.id);
      return editable(s, a) ? a : null;
    }
    return s.canSegment ? (s.segments.find((x) => x.id === target.id) ?? null) : null;
  }

  edgeMove(target, boundary) {
    const s = this.state;
    const rec = this.edgeRecord(target);
    if (!rec) return;
    const span = dragEdge(rec, target.edge, boundary, s.frameCount);
    s.edgeDrag = { kind: target.kind, id: rec.id, edge: target.edge, span };
    this.viewer.pause();
    this.viewer.setFrame(target.edge === 'start' ? span.start_frame : span.end_frame - 1);
    this.status.flash(`${target.kind === 'annotation' ? 'Annotation' : 'Segment'} ${span.start_frame}–${span.end_frame}`);
    this.renderTimeline();
  }

  /** The dragged edge lands: one PATCH, one history entry (Ctrl+Z puts it back). */
  async edgeEnd(target) {
    const s = this.state;
    const drag = s.edgeDrag;
    s.edgeDrag = null;
    const rec = this.edgeRecord(target);
    if (!drag || !rec || (drag.span.start_frame === rec.start_frame && drag.span.end_frame === rec.end_frame)) {
      this.renderTimeline();
      return null;
    }
    const patch = { start_frame: drag.span.start_frame, end_frame: drag.span.end_frame };
    try {
      let after;
      if (target.kind === 'annotation') {
        after = await updateAnnotation(rec.id, patch);
        s.annotations = replaceById(s.annotations, after);
        if (s.selectedId === rec.id || s.draft?.id === rec.id) this.open(after);
        this.history.push({ label: `move ${target.edge} of ${spanLabel(rec)}`, steps: [{ kind: 'annotation', before: rec, after }] });
      } else {
        after = await updateSegment(rec.id, patch);
        s.segments = replaceById(s.segments, after);
        this.history.push({ label: `move ${target.edge} of segment “${rec.name}”`, steps: [{ kind: 'segment', before: rec, after }] });
      }
      this.status.flash(`Moved the ${target.edge} to frame ${target.edge === 'start' ? after.start_frame : after.end_frame}`);
      this.renderAll();
      this.loadAgreement();
      return after;
    } catch (err) {
      this.renderTimeline();
      this.writeFailed(err, 'Moving the edge failed: ');
      return null;
    }
  }

  /** The span L loops: the draft's, the selected annotation's, else the selected segment's. */
  loopSpan() {
    const s = this.state;
    const a = s.draft ?? selectedAnnotation(s);
    if (a) return { start: a.start_frame, end: a.end_frame };
    const seg = s.segments.find((x) => x.id === s.selectedSegment);
    return seg ? { start: seg.start_frame, end: seg.end_frame } : null;
  }

  toggleLoop() {
    const s = this.state;
    if (s.loop) {
      s.loop = null;
      this.viewer.setLoop(false);
      this.status.flash('Loop off');
    } else {
      const span = this.loopSpan();
      if (!span) {
        this.status.flash('Select an annotation or a segment (or mark a span) to loop over it.');
        return null;
      }
      s.loop = span;
      // The viewer's own loop too, so a loop that ends with the take wraps instead of stopping.
      this.viewer.setLoop(true);
      this.viewer.setFrame(span.start);
      this.viewer.play();
    }
    this.renderTimeline();
    return s.loop;
  }

  /** , and . : the previous / next annotation's start, selected and brought into view. */
  goToNeighbour(dir) {
    const s = this.state;
    const a = neighbourAnnotation(s.annotations, this.viewer.frame, dir);
    if (!a) {
      this.status.flash(dir > 0 ? 'No annotation after this frame' : 'No annotation before this frame');
      return null;
    }
    this.viewer.pause();
    this.viewer.setFrame(a.start_frame);
    const view = s.view ?? fullView(s.frameCount);
    const span = view.end - view.start;
    if (a.start_frame < view.start || a.start_frame >= view.end) this.setView({ start: a.start_frame - 0.1 * span, end: a.start_frame + 0.9 * span });
    this.select(a.id);
    return a;
  }

  /** The curves lane's region or joint: its speed and acceleration, computed once a choice. */
  chooseCurves(choice, { render = true } = {}) {
    const s = this.state;
    if (!s.frames) return null;
    s.curveChoice = choice;
    s.curveData = curveData(s.frames, choice, regionLabel);
    if (render) this.renderTimeline();
    return s.curveData;
  }

  // ---- reference video ---------------------------------------------------------------------------

  /** The take's video metadata; a failure is said in the panel, the page works without it. */
  async loadVideo() {
    const s = this.state;
    try {
      s.video = await getTakeVideo(s.takeId);
    } catch (err) {
      s.video = null;
      s.videoStatus = `The video could not be loaded: ${describeError(err)}`;
    }
  }

  renderVideo() {
    const s = this.state;
    const root = this.$('video-panel');
    if (!root) return;
    const player = renderVideoPanel(root, { video: s.video, canUpload: s.canAnnotate || s.canSegment, status: s.videoStatus }, s.fps, {
      upload: (file) => this.uploadVideo(file),
      nudge: (step) => this.changeSync(nudgeSync(s.video, step, s.fps)),
      setRate: (rate) => this.changeSync(nudgeSync({ ...s.video, rate }, {}, s.fps)),
    });
    if (this.videoLink && this.videoLink.video !== player) {
      this.videoLink.dispose();
      this.videoLink = null;
    }
    if (player && !this.videoLink) {
      this.videoLink = new VideoLink(player, {
        fps: s.fps,
        frameCount: s.frameCount,
        sync: s.video,
        onScrub: (frame) => {
          this.viewer.pause();
          this.viewer.setFrame(frame);
        },
        onPlay: () => this.viewer.play(),
        onPause: () => this.viewer.pause(),
      });
      player.addEventListener('loadedmetadata', () => this.syncVideo());
    }
    this.videoLink?.setSync(s.video);
    this.syncVideo();
  }

  /** The video follows the 3D view's frame (the other way round is the link's onScrub). */
  syncVideo() {
    const link = this.videoLink;
    if (!link || !this.viewer) return;
    const inside = link.followViewer(this.viewer.frame, this.viewer.playing, this.viewer.speed ?? 1);
    const none = this.$('video-nofootage');
    if (none) none.hidden = inside && hasFootage(this.viewer.frame, this.state.fps, this.state.video, link.video.duration);
  }

  async uploadVideo(file) {
    const s = this.state;
    s.videoStatus = `Uploading ${file.name} (${(file.size / 1e6).toFixed(1)} MB)…`;
    this.renderVideo();
    try {
      s.video = await uploadTakeVideo(s.takeId, file);
      s.videoStatus = `Attached ${file.name}: ${CODEC_NAMES[s.video.codec] ?? s.video.codec}; offset ${s.video.offset_s} s, rate ${s.video.rate}.`;
    } catch (err) {
      s.videoStatus = `Upload refused: ${describeError(err)}`;
    }
    this.renderVideo();
  }

  /** A nudge shows at once and is saved shortly after (one PATCH for a run of clicks). */
  changeSync(sync) {
    const s = this.state;
    if (!s.video) return;
    s.video = { ...s.video, ...sync };
    s.videoStatus = 'Saving the sync…';
    this.renderVideo();
    clearTimeout(this.videoSave);
    this.videoSave = setTimeout(async () => {
      try {
        const saved = await updateTakeVideo(s.takeId, { offset_s: s.video.offset_s, rate: s.video.rate });
        s.video = { ...s.video, offset_s: saved.offset_s, rate: saved.rate };
        s.videoStatus = 'Sync saved.';
      } catch (err) {
        s.videoStatus = `The sync was not saved: ${describeError(err)}`;
      }
      const status = this.$('video-status');
      if (status) status.textContent = s.videoStatus;
    }, 350);
  }

  // ---- segments ----------------------------------------------------------------------------------

  goToSegment(seg) {
    this.state.selectedSegment = seg.id;
    if (seg.start_frame !== undefined) this.viewer.setFrame(seg.start_frame);
    this.renderTimeline();
    this.renderSegments();
  }

  segStatus(text) {
    this.$('seg-status').textContent = text;
  }

  /** After a segment change: redraw, and the agreement per segment changes with it. */
  segmentsChanged() {
    this.renderTimeline();
    this.renderSegments();
    this.renderSplitHint();
    this.loadAgreement();
  }

  async splitAtPlayhead() {
    const s = this.state;
    const frame = this.viewer.frame;
    const plan = splitPlan(s.segments, frame, s.frameCount);
    if (plan.error) {
      this.segStatus(plan.error);
      return;
    }
    const nameInput = this.$('seg-name');
    const steps = [];
    try {
      for (const p of plan.patch) {
        const before = s.segments.find((x) => x.id === p.id);
        const after = await updateSegment(p.id, { end_frame: p.end_frame });
        s.segments = replaceById(s.segments, after);
        steps.push({ kind: 'segment', before, after });
      }
      const names = splitNames(plan, s.segments, nameInput.value.trim());
      for (const [i, c] of plan.create.entries()) {
        const created = await createSegment({ take: Number(s.takeId), name: names[i], ...c });
        s.segments.push(created);
        s.selectedSegment = created.id;
        steps.push({ kind: 'segment', before: null, after: created });
      }
      nameInput.value = '';
      this.segStatus(`Split at frame ${frame}.`);
    } catch (err) {
      this.segStatus(describeError(err));
    }
    // What went through is one edit: Ctrl+Z undoes the whole split.
    this.history.push({ label: `split at frame ${frame}`, steps });
    this.segmentsChanged();
  }

  async renameSegment(seg, name) {
    const clean = name.trim();
    if (!clean || clean === seg.name) return;
    try {
      const after = await updateSegment(seg.id, { name: clean });
      this.state.segments = replaceById(this.state.segments, after);
      this.history.push({ label: `rename segment to “${clean}”`, steps: [{ kind: 'segment', before: seg, after }] });
      this.segStatus(`Renamed to “${clean}”.`);
    } catch (err) {
      this.segStatus(describeError(err));
    }
    this.segmentsChanged();
  }

  async removeSegment(seg) {
    const s = this.state;
    try {
      await deleteSegment(seg.id);
      s.segments = s.segments.filter((x) => x.id !== seg.id);
      // The server unlinks the segment's annotations; the user's own are relinked by an undo
      // (after the segment is re-created: undo runs the steps newest first).
      const unlinked = s.annotations.filter((a) => a.segment === seg.id && isOwn(s, a));
      s.annotations = s.annotations.map((a) => (a.segment === seg.id ? { ...a, segment: null } : a));
      const relinks = unlinked.map((a) => ({ kind: 'annotation', before: a, after: { ...a, segment: null } }));
      this.history.push({ label: `delete segment “${seg.name}”`, steps: [...relinks, { kind: 'segment', before: seg, after: null }] });
      if (s.selectedSegment === seg.id) s.selectedSegment = null;
      this.segStatus(`Deleted “${seg.name}”.`);
    } catch (err) {
      this.segStatus(describeError(err));
    }
    this.segmentsChanged();
  }

  // ---- agreement ------------------------------------------------------------------------------------

  /** Reloaded after every change to annotations or segments; only the latest answer is shown. */
  async loadAgreement() {
    const s = this.state;
    const mine = ++this.agreementSerial;
    const btn = this.$('agreement-refresh');
    btn.disabled = true;
    let agreement = null;
    let error = null;
    try {
      agreement = await getAgreement(s.takeId, { body_region: s.agreementRegion });
    } catch (err) {
      error = `Agreement unavailable: ${describeError(err)}`;
    }
    if (mine !== this.agreementSerial) return;
    s.agreement = agreement;
    s.agreementError = error;
    btn.disabled = false;
    renderAgreement(this.$('agreement-body'), this.$('agreement-info'), { agreement, error });
    this.renderTimeline();
  }

  // ---- import / export ------------------------------------------------------------------------------

  bindIo() {
    const s = this.state;
    const status = this.$('io-status');
    for (const format of ['csv', 'json', 'eaf']) {
      const link = this.$(`export-${format}`);
      link.href = exportUrl(s.takeId, format);
      link.download = exportFileName(s.takeId, format);
      link.addEventListener('click', async (e) => {
        if (!isPlainClick(e)) return;
        e.preventDefault();
        try {
          status.textContent = `Exported ${await downloadExport(s.takeId, format)}.`;
        } catch (err) {
          status.textContent = `Export failed: ${describeError(err)}`;
        }
      });
    }
    this.$('import-label').hidden = !s.canAnnotate || Boolean(s.lock.blocked);
    this.$('import-file').addEventListener('change', async (e) => {
      const file = e.target.files?.[0];
      if (!file) return;
      status.textContent = `Importing ${file.name}…`;
      try {
        const res = await importFile(s.takeId, file);
        status.textContent = importSummary(res, file.name);
        s.annotations = await listAnnotations(s.takeId);
        refreshLock(s);
        this.renderTimeline();
        this.loadAgreement();
      } catch (err) {
        status.textContent = `Import failed: ${describeError(err)}`;
      }
      e.target.value = '';
    });
  }

  // ---- playback and keys -----------------------------------------------------------------------------

  bindControls() {
    const s = this.state;
    bindTransport(this.viewer, { byId: (id) => this.$(id) });
    this.$('btn-mark-in').addEventListener('click', () => this.dispatchMark({ type: 'markStart', frame: this.viewer.frame }));
    this.$('btn-mark-out').addEventListener('click', () => this.dispatchMark({ type: 'markEnd', frame: this.viewer.frame }));
    const region = this.$('agreement-region');
    region.replaceChildren(...BODY_REGIONS.map((r) => el('option', { value: r.key, text: r.label })));
    region.addEventListener('change', () => {
      s.agreementRegion = region.value;
      this.loadAgreement();
    });
    this.$('agreement-refresh').addEventListener('click', () => this.loadAgreement());
  }

  /** Where a key landed, for keyCommand. */
  keyContext(e) {
    const s = this.state;
    const t = e.target;
    const factorSlider = t instanceof HTMLInputElement && t.classList.contains('effort-slider') ? t.dataset.factor : null;
    return {
      typing: isTyping(t),
      inEditor: t instanceof Node && this.$('editor').contains(t),
      hasDraft: Boolean(s.draft),
      canDelete: isDeleteShortcut(e) && editable(s, selectedAnnotation(s)),
      onButton: t instanceof HTMLButtonElement || t instanceof HTMLAnchorElement,
      factorSlider,
      otherRange: t instanceof HTMLInputElement && t.type === 'range' && !factorSlider,
      activeFactor: s.activeFactor,
    };
  }

  bindKeys() {
    const s = this.state;
    window.addEventListener('keydown', (e) => {
      if (e.defaultPrevented || !s.frames) return;
      const cmd = keyCommand(e, this.keyContext(e));
      if (!cmd) return;
      if (cmd.prevent) e.preventDefault();
      switch (cmd.type) {
        case 'cancel':
          if (cmd.blur) e.target.blur();
          this.cancelEditing();
          break;
        case 'save':
          this.save();
          break;
        case 'transport':
          handleTransportKey(this.viewer, e);
          break;
        case 'mark':
          this.dispatchMark({ type: cmd.action, frame: this.viewer.frame });
          break;
        case 'delete':
          this.removeSelected();
          break;
        case 'undo':
          this.undoLast();
          break;
        case 'redo':
          this.redoLast();
          break;
        case 'zoom':
          this.zoomStep(cmd.dir);
          break;
        case 'neighbour':
          this.goToNeighbour(cmd.dir);
          break;
        case 'loop':
          this.toggleLoop();
          break;
        case 'help':
          this.showKeys();
          break;
        case 'factor':
          s.activeFactor = cmd.factor;
          if (cmd.focus) this.editor[cmd.factor].input.focus();
          renderEditorFocus(this.editor, s.activeFactor);
          break;
        case 'zero':
          s.draft[cmd.factor] = 0;
          this.renderEditor();
          break;
        case 'nudge':
          s.activeFactor = cmd.factor;
          s.draft[cmd.factor] = nudgeValue(s.draft[cmd.factor], cmd.steps);
          this.renderEditor();
          break;
        default:
      }
    });
    guardSpaceKeyup();
  }

  // ---- drawing ---------------------------------------------------------------------------------------

  renderTransport() {
    const v = this.viewer;
    const playing = v.playing;
    const btn = this.$('btn-play');
    btn.querySelector('.label').textContent = playing ? 'Pause' : 'Play';
    btn.querySelector('.icon-play').toggleAttribute('hidden', playing);
    btn.querySelector('.icon-pause').toggleAttribute('hidden', !playing);
    btn.classList.toggle('is-playing', playing);
    btn.setAttribute('aria-pressed', String(playing));
    const last = Math.max(this.state.frameCount - 1, 0);
    const digits = String(last).length;
    this.$('frame-readout').textContent = `${String(v.frame).padStart(digits, '\u2007')} / ${last}`;
    this.$('time-readout').textContent = `${formatClock(v.time, 2)} / ${formatClock(v.duration, 2)}`;
    this.renderSplitHint();
  }

  renderTimeline() {
    const s = this.state;
    if (!s.frames) return;
    renderTimeline(this.$('timeline'), timelineModel(s, this.viewer?.frame ?? 0), {
      canAnnotate: s.canAnnotate,
      note: lockNotice(s),
      onZoom: (dir) => this.zoomStep(dir),
      onCurveChoice: (choice) => this.chooseCurves(choice),
      onLoop: () => this.toggleLoop(),
      onCopySuggestion: () => this.copySuggestion(),
      onMarkRegion: (region) => {
        s.region = region;
        if (s.draft) s.draft.body_region = region;
        this.renderTimeline();
        this.renderEditor();
      },
    });
    this.updatePlayhead();
  }

  updatePlayhead() {
    const s = this.state;
    if (!this.viewer) return;
    const frame = this.viewer.frame;
    // While it plays, the zoomed view pages along so the playhead never leaves the screen.
    if (s.view && this.viewer.playing && !s.edgeDrag) {
      const next = followFrame(s.view, s.frameCount, frame);
      if (next !== s.view) {
        s.view = next;
        this.renderTimeline();
        return;
      }
    }
    const now = this.$('tl-curves-now');
    if (now && s.curveData) {
      const c = curvesLane(s.curveData, s.view ?? fullView(s.frameCount), frame);
      now.textContent = `at the playhead: ${c.speed.now} · ${c.accel.now}`;
    }
    const live = s.mark.phase === 'started' ? liveModel(s, frame) : undefined;
    if (!movePlayhead(this.$('timeline'), frame, s.view ?? fullView(s.frameCount), live)) this.renderTimeline();
  }

  /** ? : the keyboard map, opened and brought into view. */
  showKeys() {
    const panel = this.$('keys-panel');
    if (!panel) return;
    panel.open = !panel.open || this.doc.activeElement !== panel.querySelector('summary');
    if (panel.open) {
      panel.scrollIntoView({ block: 'nearest' });
      panel.querySelector('summary')?.focus();
    }
  }

  renderEditor() {
    if (!this.editor) return;
    renderEditor(this.editor, editorView(this.state), { frameCount: this.state.frameCount, activeFactor: this.state.activeFactor });
  }

  renderSegments() {
    const s = this.state;
    renderSegments(
      this.$('segments-panel'),
      { segments: s.segments, selectedSegment: s.selectedSegment, me: s.me, canSegment: s.canSegment, frame: this.viewer?.frame ?? 0 },
      { rename: (seg, name) => this.renameSegment(seg, name), remove: (seg) => this.removeSegment(seg), go: (seg) => this.goToSegment(seg), split: () => this.splitAtPlayhead() },
    );
  }

  renderSplitHint() {
    if (this.viewer) renderSplitHint(this.$('segments-panel'), this.state.segments, this.viewer.frame, this.state.frameCount);
  }

  /** After marking, selecting or cancelling: the status line, timeline and editor. */
  renderEditing() {
    this.status.render();
    this.renderTimeline();
    this.renderEditor();
  }

  /** The expert's open panel on this take: their progress on it and the next take left. */
  renderPanelStrip() {
    const s = this.state;
    const strip = this.$('an-panel-strip');
    if (!strip) return;
    const ctx = s.me?.username ? panelContext({ panels: s.panels ?? [], takeId: s.takeId, username: s.me.username, annotations: s.annotations }) : null;
    strip.hidden = !ctx;
    if (!ctx) return;
    strip.replaceChildren(
      el('span', { text: `Panel “${ctx.panel.name}”: ${ctx.annotated} of ${ctx.total} take${ctx.total === 1 ? '' : 's'} annotated` }),
      ctx.next ? el('a', { href: `/annotate/${ctx.next.id}/`, dataset: { next: String(ctx.next.id) }, text: `Next: ${ctx.next.name} →` }) : el('span', { class: 'an-panel-done', text: 'All done ✓' }),
      el('a', { href: '/work/', text: 'My work' }),
    );
  }

  renderAll() {
    this.renderPanelStrip();
    this.renderTimeline();
    this.renderEditor();
    this.renderSegments();
    this.renderSplitHint();
    this.status.render();
  }
}

if (typeof document !== 'undefined' && document.getElementById('an-stage')) {
  const page = new AnnotatePage();
  page.start().catch((err) => page.onError(err));
}
