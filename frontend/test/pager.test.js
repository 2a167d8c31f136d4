import { describe, expect, it } from 'vitest';
import { applyPage, clearPage, mountPager, pageParam, pagerSummary, pushQuery, readPage, writePage } from '../src/ui/pager.js';

/** A stand-in for the template's #pager-info / #page-prev / #page-next. */
function fakePagerDom() {
  const make = () => ({ textContent: '', disabled: false, handlers: [], addEventListener(type, fn) { this.handlers.push(fn); }, click() { for (const fn of this.handlers) fn(); } });
  const els = { 'pager-info': make(), 'page-prev': make(), 'page-next': make() };
  return { els, byId: (id) => els[id] };
}

describe('pager', () => {
  it('reads and writes the page in the URL, the first page being implicit', () => {
    expect(readPage(new URLSearchParams('page=3'))).toBe(3);
    expect(readPage(new URLSearchParams('page=0'))).toBe(1);
    expect(readPage(new URLSearchParams('page=x'))).toBe(1);
    expect(readPage(new URLSearchParams(''))).toBe(1);
    expect(writePage(new URLSearchParams('state=failed'), 2).toString()).toBe('state=failed&page=2');
    expect(writePage(new URLSearchParams(), 1).toString()).toBe('');
    expect(pageParam(1)).toBeUndefined();
    expect(pageParam(4)).toBe(4);
  });
  it('pushes a history entry only when the address changes', () => {
    const pushed = [];
    const history = { pushState: (_s, _t, url) => pushed.push(url) };
    expect(pushQuery(new URLSearchParams('page=2'), { pathname: '/jobs/', search: '' }, history)).toBe('/jobs/?page=2');
    pushQuery(new URLSearchParams('page=2'), { pathname: '/jobs/', search: '?page=2' }, history);
    pushQuery(new URLSearchParams(), { pathname: '/jobs/', search: '?page=2' }, history);
    expect(pushed).toEqual(['/jobs/?page=2', '/jobs/']);
  });
  it('learns the page size from a full page only', () => {
    const s = { page: 1, pageSize: 0 };
    applyPage(s, { count: 45, next: '/api/jobs/?page=2', previous: null, results: new Array(20).fill({}) });
    expect(s).toMatchObject({ count: 45, pageSize: 20, previous: null });
    applyPage(s, { count: 45, next: null, previous: '/api/jobs/?page=2', results: new Array(5).fill({}) });
    expect(s.pageSize).toBe(20); // the last, short page does not shrink it
    clearPage(s);
    expect(s).toMatchObject({ count: 0, next: null, previous: null, results: [] });
  });
  it('summarises the rows on the page', () => {
    expect(pagerSummary({ page: 3, pageSize: 20, count: 45, results: new Array(5).fill({}) }, 'takes')).toBe('41–45 of 45 takes · page 3 of 3');
    expect(pagerSummary({ page: 1, pageSize: 0, count: 12345, results: new Array(50).fill({}) }, 'jobs')).toBe('1–50 of 12,345 jobs · page 1 of 247');
    expect(pagerSummary({ page: 1, count: 0, results: [] }, 'jobs')).toBe('');
  });
  it('moves between pages and disables the buttons at the ends and while loading', () => {
    const { els, byId } = fakePagerDom();
    const state = { page: 1, pageSize: 0, loading: false };
    const moves = [];
    const render = mountPager(state, { noun: 'takes', loadingText: 'Loading…', onPage: () => moves.push(state.page), byId });
    applyPage(state, { count: 30, next: 'n', previous: null, results: new Array(20).fill({}) });
    render();
    expect(els['pager-info'].textContent).toBe('1–20 of 30 takes · page 1 of 2');
    expect([els['page-prev'].disabled, els['page-next'].disabled]).toEqual([true, false]);
    els['page-next'].click();
    els['page-prev'].click();
    els['page-prev'].click();
    expect(moves).toEqual([2, 1, 1]);
    state.loading = true;
    render();
    expect(els['pager-info'].textContent).toBe('Loading…');
    expect(els['page-next'].disabled).toBe(true);
  });
});
