/**
 * The pager of the paged list pages (takes, jobs): the page number in the URL, a DRF page
 * ({count, next, previous, results}) copied into the page's state, the "1–20 of 45 takes ·
 * page 1 of 3" line and the Previous / Next buttons (#pager-info, #page-prev, #page-next in
 * the templates). The page size is learnt from the first full page the server sends.
 */
import { formatCount } from './format.js';

/** The ?page= of a query (URLSearchParams), at least 1. */
export function readPage(query) {
  return Math.max(1, Number.parseInt(query.get('page') ?? '1', 10) || 1);
}

/** Puts a page beyond the first into a query (URLSearchParams) being written. */
export function writePage(query, page) {
  if (page > 1) query.set('page', String(page));
  return query;
}

/** The ?page= parameter of a list request: none on the first page. */
export function pageParam(page) {
  return page > 1 ? page : undefined;
}

/** Pushes a history entry for `query` unless the address already shows it. */
export function pushQuery(query, loc = window.location, history = window.history) {
  const s = query.toString();
  const url = `${loc.pathname}${s ? `?${s}` : ''}`;
  if (url !== `${loc.pathname}${loc.search}`) history.pushState(null, '', url);
  return url;
}

/** A DRF page into the list state: count, next, previous, results, and the page size. */
export function applyPage(state, data) {
  state.results = Array.isArray(data?.results) ? data.results : [];
  state.count = data?.count ?? state.results.length;
  state.next = data?.next ?? null;
  state.previous = data?.previous ?? null;
  if (state.next && state.results.length) state.pageSize = state.results.length;
  return state;
}

/** An empty list after a failed load. */
export function clearPage(state) {
  return applyPage(state, { count: 0, results: [] });
}

/** "1–20 of 45 takes · page 1 of 3", or '' for an empty list. */
export function pagerSummary({ page = 1, pageSize = 0, count = 0, results = [] }, noun) {
  if (!count) return '';
  const size = pageSize || results.length || 1;
  const pages = Math.max(1, Math.ceil(count / size));
  const first = results.length ? (page - 1) * size + 1 : 0;
  const last = results.length ? first + results.length - 1 : 0;
  return `${formatCount(first)}–${formatCount(last)} of ${formatCount(count)} ${noun} · page ${page} of ${pages}`;
}

/**
 * Binds Previous / Next to `state.page` and calls `onPage()` after each move (the page writes
 * its URL and loads). Returns `render()`, which updates the line and the buttons; with
 * `loadingText` the line says so while `state.loading`.
 */
export function mountPager(state, { noun, onPage, loadingText = null, byId = (id) => document.getElementById(id) }) {
  const prev = byId('page-prev');
  const next = byId('page-next');
  prev.addEventListener('click', () => {
    state.page = Math.max(1, state.page - 1);
    onPage();
  });
  next.addEventListener('click', () => {
    state.page += 1;
    onPage();
  });
  return function render() {
    byId('pager-info').textContent = state.loading && loadingText ? loadingText : pagerSummary(state, noun);
    prev.disabled = state.loading || !state.previous;
    next.disabled = state.loading || !state.next;
  };
}
