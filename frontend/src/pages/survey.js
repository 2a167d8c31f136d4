import '../styles/survey.css';
import { getFrames, getMe, getSurvey, nextQuestion, postResponse } from '../api/index.js';
import { el } from '../ui/dom.js';
import { describeError } from '../ui/errors.js';
import { CLOSED_CODES, PREVIEW_NOTICE, answerOutcome, choiceForKey, createLru, createResponseTimer, isPreview, progressOf, promptText } from '../ui/survey.js';
import { MotionViewer } from '../viewer/MotionViewer.js';

/**
 * Survey player (/survey/<campaign>/): one MotionViewer with the question's two takes side
 * by side on one clock (same camera and scale, looping), labelled only "Left" and "Right",
 * mirrored about the centre and seen from straight ahead so both are framed identically:
 * no names, badges or legend that could reveal which motion is generated. The expert
 * answers with buttons or keys; the response time runs from when both motions started
 * playing. While a pair plays, the next question (?ahead=1) and its frames are prefetched,
 * so answering shows the next pair at once. The API resumes where the expert left off.
 * Researchers (and admins with ?preview=1) get a preview: the same pairs and sides an expert
 * would see, stepped through by position (GET next/?preview=1&position=N), with no answer sent
 * and a banner saying so.
 */

const FIGURE_COLOR = '#7fb6e8'; // one colour for both: colour must not hint at anything

const state = {
  id: null,
  survey: null,
  question: null,
  answered: 0,
  total: 0,
  ready: false,
  busy: false,
  done: false,
  closed: false,
  error: null,
  shownAt: null,
  prefetch: null, // Promise<question|null>
  lastResponseMs: null,
  preview: false,
  position: 0, // preview: the position of the pair on screen in the caller's order
};

const $ = (id) => document.getElementById(id);
const frameCache = createLru(6);
const timer = createResponseTimer(() => performance.now());
let viewer = null;


/** Frames of a take, fetched once (the promise is cached, so prefetch and show share it). */
function framesOf(takeId) {
  const key = String(takeId);
  let p = frameCache.get(key);
  if (!p) {
    p = getFrames(key);
    p.catch(() => frameCache.set(key, undefined));
    frameCache.set(key, p);
  }
  return p;
}

function showMessage(kind, title, lines = []) {
  const box = $('sv-message');
  box.replaceChildren(el('div', { class: 'viewer-message-title', text: title }), ...lines.map((l) => (l instanceof Node ? l : el('div', { text: l }))));
  box.className = `viewer-message viewer-message-${kind}`;
  box.hidden = false;
}

function renderProgress() {
  const { answered, total, fraction } = progressOf({ answered: state.answered, total: state.total });
  $('sv-progress-fill').style.width = `${(fraction * 100).toFixed(1)}%`;
  $('sv-progress').setAttribute('aria-valuenow', String(Math.round(fraction * 100)));
  $('sv-progress-text').textContent = total ? `${answered} / ${total} answered` : '–';
}

function setButtons(enabled) {
  for (const b of document.querySelectorAll('.sv-choice')) b.disabled = !enabled;
}

/** The pair after the one on screen (`offset` 1, for prefetching) or the next one (0). */
function fetchNext(offset = 0) {
  if (state.preview) return nextQuestion(state.id, { preview: true, position: state.position + offset });
  return nextQuestion(state.id, { ahead: offset > 0 });
}

function prefetchNext() {
  state.prefetch = fetchNext(1)
    .then((q) => {
      if (q) {
        framesOf(q.left).catch(() => {});
        framesOf(q.right).catch(() => {});
      }
      return q;
    })
    .catch(() => undefined); // undefined = unknown, ask /next/ again after answering
}

async function show(q) {
  state.ready = false;
  state.question = q;
  setButtons(false);
  state.total = Number(q.total) || state.total;
  state.answered = Math.max(Number(q.answered) || 0, state.answered);
  renderProgress();
  $('sv-prompt').textContent = promptText(q);
  let left;
  let right;
  try {
    [left, right] = await Promise.all([framesOf(q.left), framesOf(q.right)]);
  } catch (err) {
    showMessage('error', 'This pair could not be loaded', [describeError(err), 'Reload the page to try again; your answers so far are saved.']);
    return;
  }
  if (state.question !== q) return;
  viewer.clearTakes();
  viewer.addTake(left, { name: 'Left', color: FIGURE_COLOR });
  viewer.addTake(right, { name: 'Right', color: FIGURE_COLOR });
  viewer.frameCamera();
  viewer.setLoop(true);
  viewer.setTime(0);
  viewer.play();
  $('sv-message').hidden = true;
  timer.reset();
  // Start the clock once the pair is on screen and playing (the next animation frame).
  requestAnimationFrame(() => {
    if (state.question !== q) return;
    timer.start();
    state.shownAt = performance.now();
    state.ready = true;
    document.body.dataset.surveyReady = 'true';
    setButtons(true);
  });
  prefetchNext();
}

/** The campaign stopped taking answers while the expert was answering: say so and stop. */
function closed(err, lastSaved = false) {
  state.busy = false;
  state.ready = false;
  state.question = null;
  state.closed = true;
  document.body.dataset.surveyReady = 'false';
  document.body.dataset.surveyClosed = 'true';
  viewer.pause();
  setButtons(false);
  for (const b of document.querySelectorAll('.sv-choice')) b.classList.remove('is-chosen');
  $('sv-prompt').textContent = 'Survey closed';
  $('sv-status').textContent = lastSaved ? '' : 'Not saved: the campaign is closed.';
  const saved = `Your ${state.answered} earlier answer${state.answered === 1 ? ' is' : 's are'} saved.`;
  const closedNow = err?.code === 'campaign_closed';
  showMessage('error', closedNow ? 'This campaign was closed' : 'This campaign is not taking answers now', [
    closedNow ? 'The researcher closed it while you were answering, so it takes no more answers.' : describeError(err),
    lastSaved ? `Your last answer was saved. ${saved}` : `Your answer to this pair was not saved. ${saved}`,
  ]);
}

function finish() {
  state.done = true;
  state.ready = false;
  state.question = null;
  viewer.pause();
  viewer.clearTakes();
  setButtons(false);
  $('sv-message').hidden = true; // no "Loading…" left over the done card (a revisit)
  $('sv-prompt').textContent = 'Done';
  $('sv-done-text').textContent = state.preview
    ? `You stepped through all ${state.total} comparisons. ${PREVIEW_NOTICE}: nothing was stored.`
    : `You answered ${state.answered} of ${state.total} comparisons. Thank you — your answers are saved.`;
  $('sv-done').hidden = false;
  $('survey-page').classList.add('is-done');
  state.answered = Math.max(state.answered, state.total);
  renderProgress();
  document.body.dataset.surveyDone = 'true';
}

async function answer(choice) {
  const q = state.question;
  if (!q || !state.ready || state.busy || !['left', 'right', 'cannot_tell'].includes(choice)) return false;
  state.busy = true;
  state.ready = false;
  document.body.dataset.surveyReady = 'false';
  setButtons(false);
  const responseMs = timer.elapsed() ?? 0;
  const body = { question: q.id, choice, response_ms: responseMs, note: $('sv-note').value.trim(), new_quality: $('sv-new-quality').checked };
  const btn = document.querySelector(`.sv-choice[data-choice="${choice}"]`);
  btn?.classList.add('is-chosen');
  try {
    if (!state.preview) await postResponse(state.id, body);
  } catch (err) {
    const outcome = answerOutcome(err);
    if (outcome === 'closed') {
      closed(err);
      return false;
    }
    if (outcome === 'retry') {
      // Not saved: keep the pair so the expert can answer again.
      state.busy = false;
      state.ready = true;
      setButtons(true);
      btn?.classList.remove('is-chosen');
      $('sv-status').textContent = `Not saved: ${describeError(err)}`;
      return false;
    }
    // 'saved': this question was already answered (a double submission): its answer stands.
  }
  setTimeout(() => btn?.classList.remove('is-chosen'), 160);
  state.lastResponseMs = responseMs;
  state.answered += 1;
  if (state.preview) state.position += 1;
  $('sv-status').textContent = state.preview ? `Not recorded (preview) · ${(responseMs / 1000).toFixed(1)} s` : `Saved · ${(responseMs / 1000).toFixed(1)} s`;
  $('sv-note').value = '';
  $('sv-new-quality').checked = false;
  let next = state.prefetch ? await state.prefetch : undefined;
  state.prefetch = null;
  try {
    // A prefetched pair may be shown: if the campaign closes meanwhile, its answer is refused.
    if (next === undefined || (next && next.id === q.id)) next = await fetchNext();
    else if (next === null) next = await fetchNext(); // confirm the end
  } catch (err) {
    state.busy = false;
    if (CLOSED_CODES.includes(err?.code)) closed(err, true);
    else showMessage('error', 'The next question could not be loaded', [describeError(err)]);
    return true;
  }
  state.busy = false;
  if (!next) finish();
  else await show(next);
  return true;
}

function bindInput() {
  for (const b of document.querySelectorAll('.sv-choice')) b.addEventListener('click', () => answer(b.dataset.choice));
  window.addEventListener('keydown', (e) => {
    if (e.defaultPrevented || e.altKey || e.ctrlKey || e.metaKey) return;
    const t = e.target;
    const typing = t instanceof HTMLElement && (t.tagName === 'TEXTAREA' || (t.tagName === 'INPUT' && t.type === 'text'));
    if (typing) {
      if (e.key === 'Escape' || e.key === 'Enter') t.blur();
      return;
    }
    const choice = choiceForKey(e.key);
    if (choice) {
      e.preventDefault();
      answer(choice);
    } else if (e.key === ' ' && state.question) {
      e.preventDefault();
      viewer.toggle();
    } else if ((e.key === 'r' || e.key === 'R') && state.question) {
      viewer.setTime(0);
      viewer.play();
    } else if (e.key === 'n' || e.key === 'N') {
      e.preventDefault();
      $('sv-note').focus();
    }
  });
}

function exposeHooks() {
  window.__survey = {
    get ready() {
      return state.ready;
    },
    get question() {
      return state.question ? { ...state.question } : null;
    },
    get answered() {
      return state.answered;
    },
    get total() {
      return state.total;
    },
    get done() {
      return state.done;
    },
    get closed() {
      return Boolean(state.closed);
    },
    get preview() {
      return state.preview;
    },
    get lastResponseMs() {
      return state.lastResponseMs;
    },
    get prefetched() {
      return frameCache.size;
    },
    answer: (choice) => answer(choice),
    viewer: () => viewer,
    /** [{name: 'Left'|'Right', height, scale, centreX, distance}]: how each figure is framed (px). */
    framing: () => viewer?.framing() ?? [],
  };
}

async function main() {
  exposeHooks();
  const m = window.location.pathname.match(/\/survey\/(\d+)\/?/);
  if (!m) {
    showMessage('error', 'No survey', ['Open this page as /survey/<campaign id>/.']);
    return;
  }
  state.id = m[1];
  // Front view of a mirrored pair: both figures at the same distance and scale, each centred
  // in its half, so neither looks nearer (a bigger figure could bias the choice).
  viewer = new MotionViewer($('sv-stage'), { view: 'front', layout: 'pair' });
  bindInput();
  try {
    state.preview = isPreview((await getMe()).roles ?? [], window.location.search);
  } catch {
    state.preview = false; // the questions' own 403 explains a missing role below
  }
  if (state.preview) {
    $('sv-prompt').before(el('div', { class: 'notice sv-preview', id: 'sv-preview', role: 'status', text: `${PREVIEW_NOTICE}. You see the pairs exactly as an expert does; nothing you choose is stored or counted.` }));
    document.body.dataset.surveyPreview = 'true';
  }
  try {
    state.survey = await getSurvey(state.id);
    $('sv-name').textContent = state.survey.name || `Survey ${state.id}`;
    document.title = `${state.survey.name || 'Survey'} · Expressive Motion Studio`;
  } catch (err) {
    // Experts may not see the campaign record; the questions are what matters.
    $('sv-name').textContent = `Survey ${state.id}`;
  }
  let q;
  try {
    q = await fetchNext();
  } catch (err) {
    const lines = [describeError(err)];
    if (err?.code === 'campaign_closed') lines.push('The campaign is closed: it takes no more answers.');
    else if (err?.status === 409) lines.push('The campaign is not ready yet: its pairs are still being generated.');
    if (err?.status === 403) lines.push('Answering surveys needs the Laban expert role (researchers and admins may preview it: add ?preview=1).');
    $('sv-prompt').textContent = 'Survey unavailable';
    showMessage('error', 'The survey cannot be answered now', lines);
    state.error = describeError(err);
    return;
  }
  if (!q) {
    state.total = state.survey?.questions ?? 0;
    state.answered = state.total;
    finish();
    return;
  }
  await show(q);
}

main().catch((err) => {
  console.error(err);
  showMessage('error', 'The survey failed to start', [describeError(err)]);
});
