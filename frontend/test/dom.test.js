import { afterEach, describe, expect, it, vi } from 'vitest';
import { el, flattenChildren, setChildren } from '../src/ui/dom.js';

// A few lines of DOM stand-in (vitest runs in node): enough to see what el() appends.
class FakeNode {
  constructor(tag) {
    this.tag = tag;
    this.children = [];
    this.dataset = {};
    this.style = {};
    this.attrs = {};
  }
  append(...c) {
    this.children.push(...c);
  }
  replaceChildren(...c) {
    this.children = c;
  }
  setAttribute(k, v) {
    this.attrs[k] = v;
  }
  addEventListener() {}
  get textContent() {
    return this.children.map((c) => (c instanceof FakeNode ? c.textContent : String(c))).join('');
  }
  set textContent(v) {
    this.children = [String(v)];
  }
}

function withFakeDom() {
  vi.stubGlobal('Node', FakeNode);
  vi.stubGlobal('document', { createElement: (tag) => new FakeNode(tag) });
}

afterEach(() => vi.unstubAllGlobals());

describe('el() children', () => {
  it('flattens nested arrays to any depth and drops null / undefined / false', () => {
    expect(flattenChildren([1, [2, [3, [null, 4]], undefined], false, 'x', 0, ''])).toEqual([1, 2, 3, 4, 'x', 0, '']);
  });

  it('appends cells from a map returning arrays (the agreement table) as cells, not text', () => {
    withFakeDom();
    const factors = ['space', 'weight'];
    const row = el('tr', {}, el('th', { text: 'Whole take' }), factors.map((f) => [el('td', { text: `${f} mean` }), el('td', { text: `${f} α` })]), null, false);
    expect(row.children.map((c) => c.tag)).toEqual(['th', 'td', 'td', 'td', 'td']);
    expect(row.textContent).not.toMatch(/object|null|false/);
  });

  it('setChildren never turns a missing child into the text "null"', () => {
    withFakeDom();
    const root = new FakeNode('div');
    setChildren(root, el('p', { text: 'head' }), null, [undefined, [el('p', { text: 'body' })]], false);
    expect(root.children.map((c) => c.tag)).toEqual(['p', 'p']);
    expect(root.textContent).toBe('headbody');
  });
});
