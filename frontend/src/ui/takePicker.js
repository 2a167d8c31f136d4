import { getTake, listTakes } from '../api/index.js';
import { badge, el } from './dom.js';
import { sourceBadge } from './format.js';

/**
 * Search-as-you-type take picker (GET /api/takes/?search=&page_size=20&ordering=source,-created_at): one take, or several
 * with `multiple`. Selected takes are chips; the keyboard works (arrows, Enter, Escape).
 * @returns {{element: HTMLElement, input: HTMLInputElement, getValue: () => string[], setValue: (ids: string[]) => void}}
 */
export function createTakePicker({ id, multiple = false, value = [], onChange = () => {}, label = 'Search takes' } = {}) {
  let selected = value.map(String);
  const names = new Map(); // id -> take
  let results = [];
  let active = -1;
  let open = false;
  let serial = 0;
  let debounce = null;

  const chips = el('div', { class: 'picker-chips' });
  const listId = `${id}-results`;
  const input = el('input', {
    type: 'search',
    id,
    class: 'picker-input',
    placeholder: multiple ? 'Search by name, content, style… (add several)' : 'Search by name, content, style…',
    autocomplete: 'off',
    role: 'combobox',
    'aria-expanded': 'false',
    'aria-controls': listId,
    'aria-autocomplete': 'list',
    'aria-label': label,
  });
  const list = el('ul', { class: 'picker-results', id: listId, role: 'listbox', hidden: true });
  const element = el('div', { class: `take-picker${multiple ? ' is-multiple' : ''}` }, chips, el('div', { class: 'picker-box' }, input, list));

  function renderChips() {
    chips.replaceChildren(
      ...selected.map((tid) => {
        const t = names.get(tid);
        return el(
          'span',
          { class: 'chip', dataset: { take: tid } },
          el('span', { class: 'chip-id', text: `#${tid}` }),
          el('span', { class: 'chip-text', text: t ? t.name || `Take ${tid}` : t === null ? 'not found' : '…' }),
          el('button', { type: 'button', 'aria-label': `Remove take ${tid}`, text: '×', onclick: () => remove(tid) }),
        );
      }),
    );
    chips.hidden = selected.length === 0;
    input.placeholder = !multiple && selected.length ? 'Search to replace…' : multiple ? 'Search by name, content, style… (add several)' : 'Search by name, content, style…';
  }

  function resolveNames() {
    for (const tid of selected) {
      if (names.has(tid)) continue;
      names.set(tid, undefined);
      getTake(tid).then(
        (t) => {
          names.set(tid, t);
          renderChips();
        },
        () => {
          names.set(tid, null);
          renderChips();
        },
      );
    }
  }

  function setValue(ids, notify = false) {
    selected = [...new Set(ids.map(String))];
    if (!multiple) selected = selected.slice(0, 1);
    resolveNames();
    renderChips();
    if (notify) onChange(selected.slice());
  }

  function remove(tid) {
    setValue(selected.filter((x) => x !== tid), true);
    input.focus();
  }

  function choose(t) {
    const tid = String(t.id);
    names.set(tid, t);
    if (multiple) setValue(selected.includes(tid) ? selected.filter((x) => x !== tid) : [...selected, tid], true);
    else {
      setValue([tid], true);
      close();
    }
    input.value = multiple ? input.value : '';
    renderResults();
  }

  function renderResults() {
    list.replaceChildren(
      ...(results.length
        ? results.map((t, i) => {
            const tid = String(t.id);
            const meta = [t.content, t.style, t.intensity].filter((v) => v !== null && v !== undefined && v !== '').join(' · ');
            return el(
              'li',
              {
                role: 'option',
                id: `${listId}-${i}`,
                class: `${i === active ? 'is-active' : ''}${selected.includes(tid) ? ' is-selected' : ''}`,
                'aria-selected': String(selected.includes(tid)),
                dataset: { take: tid },
                onmousedown: (e) => e.preventDefault(),
                onclick: () => choose(t),
              },
              el('span', { class: 'picker-check', 'aria-hidden': 'true', text: selected.includes(tid) ? '✓' : '' }),
              el('span', { class: 'picker-main' }, el('span', { class: 'picker-name', text: t.name || `Take ${tid}` }), ' ', badge(sourceBadge(t.source))),
              el('span', { class: 'picker-meta', text: meta }),
              el('span', { class: 'picker-id', text: `#${tid}` }),
            );
          })
        : [el('li', { class: 'picker-empty', text: input.dataset.state === 'loading' ? 'Searching…' : input.dataset.state === 'error' ? 'Search failed.' : 'No takes match.' })]),
    );
    input.setAttribute('aria-activedescendant', active >= 0 ? `${listId}-${active}` : '');
  }

  async function search() {
    const mine = ++serial;
    input.dataset.state = 'loading';
    if (!results.length) renderResults();
    try {
      // Captured takes first (the usual inputs; alphabetically captured, generated, synthetic), newest first within each.
      const data = await listTakes({ search: input.value.trim(), page_size: 20, ordering: 'source,-created_at' });
      if (mine !== serial) return;
      results = Array.isArray(data.results) ? data.results : [];
      for (const t of results) if (selected.includes(String(t.id))) names.set(String(t.id), t);
      input.dataset.state = '';
    } catch {
      if (mine !== serial) return;
      results = [];
      input.dataset.state = 'error';
    }
    active = results.length ? 0 : -1;
    renderResults();
  }

  function openList() {
    if (!open) {
      open = true;
      list.hidden = false;
      input.setAttribute('aria-expanded', 'true');
      search();
    }
  }

  function close() {
    open = false;
    list.hidden = true;
    active = -1;
    input.setAttribute('aria-expanded', 'false');
  }

  input.addEventListener('focus', openList);
  input.addEventListener('blur', () => setTimeout(close, 120));
  input.addEventListener('input', () => {
    openList();
    clearTimeout(debounce);
    debounce = setTimeout(search, 220);
  });
  input.addEventListener('keydown', (e) => {
    if (e.key === 'ArrowDown' || e.key === 'ArrowUp') {
      e.preventDefault();
      openList();
      if (results.length) active = (active + (e.key === 'ArrowDown' ? 1 : -1) + results.length) % results.length;
      renderResults();
      list.querySelector('.is-active')?.scrollIntoView({ block: 'nearest' });
    } else if (e.key === 'Enter') {
      if (open && active >= 0 && results[active]) {
        e.preventDefault();
        choose(results[active]);
      }
    } else if (e.key === 'Escape') {
      close();
    } else if (e.key === 'Backspace' && input.value === '' && selected.length) {
      remove(selected[selected.length - 1]);
    }
  });

  setValue(selected);
  return { element, input, getValue: () => selected.slice(), setValue: (ids) => setValue(ids) };
}
