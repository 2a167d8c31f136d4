/**
 * Survey player helpers without the DOM: answer keys, the response timer and the
 * progress numbers. The timer starts when both motions of a pair are drawn and playing,
 * not when the question arrived, so the response time excludes loading.
 */

/** Key -> choice ("1"/← left, "2"/→ right, "0"/↓/c cannot tell), or null. */
export function choiceForKey(key) {
  switch (key) {
    case 'ArrowLeft':
    case '1':
      return 'left';
    case 'ArrowRight':
    case '2':
      return 'right';
    case 'ArrowDown':
    case '0':
    case 'c':
    case 'C':
      return 'cannot_tell';
    default:
      return null;
  }
}

/** Error codes of a campaign that takes no answers now (the API's 409s other than "already answered"). */
export const CLOSED_CODES = ['campaign_closed', 'campaign_not_ready'];

/**
 * What a failed POST of an answer means for the sitting:
 * - 'saved': a 409 "already answered" (a double submission, or another tab answered it first);
 *   the answer on record stands, so move on;
 * - 'closed': the campaign was closed (or is being regenerated) while the pair was on screen;
 *   the answer was NOT saved and no more will be;
 * - 'retry': anything else (network, 5xx, 400): not saved, keep the pair so the expert can
 *   answer again.
 */
export function answerOutcome(err) {
  if (CLOSED_CODES.includes(err?.code)) return 'closed';
  if (err?.status === 409) return 'saved';
  return 'retry';
}

/**
 * @param {() => number} now clock in milliseconds (performance.now in the page)
 */
export function createResponseTimer(now = () => performance.now()) {
  let started = null;
  return {
    /** Both motions are playing: start counting (once per question). */
    start() {
      if (started === null) started = now();
    },
    reset() {
      started = null;
    },
    get started() {
      return started !== null;
    },
    /** Whole milliseconds since start, or null if it never started. */
    elapsed() {
      return started === null ? null : Math.max(0, Math.round(now() - started));
    },
  };
}

/** Progress fraction from the API's counts (answered of total), clamped to [0, 1]. */
export function progressOf(question) {
  const total = Number(question?.total) || 0;
  const answered = Number(question?.answered) || 0;
  return { answered, total, fraction: total > 0 ? Math.min(Math.max(answered / total, 0), 1) : 0 };
}

/** "Which motion is more Strong?"-style fallback when the API sends no prompt. */
export function promptText(q) {
  if (q?.prompt) return String(q.prompt);
  const pole = String(q?.pole || '').toLowerCase();
  return pole ? `Which motion shows more ${pole} ${String(q?.factor || '')} Effort?`.replace(/\s+/g, ' ') : 'Which motion shows more of the quality?';
}

/** A small LRU for prefetched frames: keeps the current and the next pair. */
export function createLru(limit = 6) {
  const map = new Map();
  return {
    get(key) {
      if (!map.has(key)) return undefined;
      const v = map.get(key);
      map.delete(key);
      map.set(key, v);
      return v;
    },
    set(key, value) {
      map.delete(key);
      map.set(key, value);
      while (map.size > limit) map.delete(map.keys().next().value);
    },
    has: (key) => map.has(key),
    get size() {
      return map.size;
    },
  };
}

/** The banner a previewing researcher sees: nothing they answer is stored. */
export const PREVIEW_NOTICE = 'Preview — answers are not recorded';

/**
 * Whether the player runs as a preview: asked for (`?preview=1`), or the user cannot answer
 * (a researcher who is not a Laban expert; admins answer unless they ask for a preview).
 * @param {string[]} roles the user's roles (GET /api/me/)
 * @param {string} search window.location.search
 */
export function isPreview(roles = [], search = '') {
  const asked = ['1', 'true'].includes(new URLSearchParams(search).get('preview') ?? '');
  const set = new Set(roles);
  if (set.has('researcher') || set.has('admin')) return asked || !(set.has('laban_expert') || set.has('admin'));
  return false;
}

/**
 * What the surveys list tells a Laban expert about a campaign, from its `my_progress`:
 * `{ text, action }` where action is 'start' | 'continue' | null (nothing to answer).
 * - ready, part answered: "10 / 34 answered" + Continue; none answered: "0 / 34 answered" + Start;
 * - finished: "Finished · 34 / 34", no action (also once closed);
 * - closed: "Closed" (with the answers given, if any), no action;
 * - generating / failed: the state, no action.
 */
export function expertRowStatus(survey) {
  const p = survey?.my_progress;
  const answered = Number(p?.answered) || 0;
  const total = Number(p?.total) || Number(survey?.questions) || 0;
  const counts = `${answered} / ${total}`;
  if (p?.finished) return { text: `Finished · ${counts}`, action: null, finished: true };
  if (survey?.state === 'closed') return { text: answered ? `Closed · ${counts} answered` : 'Closed', action: null, finished: false };
  if (survey?.state !== 'ready') return { text: survey?.state === 'failed' ? 'Failed' : 'Not ready yet', action: null, finished: false };
  return { text: `${counts} answered`, action: answered > 0 ? 'continue' : 'start', finished: false };
}
