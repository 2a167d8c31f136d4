import { getTake, listTakes } from '../api/index.js';
import { badge, el } from './dom.js';
import { sourceBadge } from './format.js';
import { describeNeeds, rankTakes, takeEligibility } from './eligibility.js';

/**
 * Search-as-you-type take picker (GET /api/takes/?search=&page_size=50), ranked by
 * `rankTakes` (exact names, prefixes, source takes before generated ones): one take, or several
 * with `multiple`. Selected takes are chips; the keyboard works (arrows, Enter, Escape). With
 * `needs` (a job type's `inputs` entry) takes the input cannot use are listed last, greyed,
 * with the reason, and cannot be chosen.
 * @returns {{element: HTMLElement, input: HTMLInputElement, getValue: () => string[], setValue: (ids: string[]) => void}}
 */
export function createTakePicker({ id, multiple = false, value = [], onChange = () => {}, label = 'Search takes', needs = null } = {}) {
  let selected = value.map(String);
  const names = new Map(); // id -> take
  let results = [];
  let active = -1;
  let open = false;
  let serial = 0;
  let debounce = null;
  // Escape dismisses the list until the user types or asks for it again (ArrowDown): a
  // search input clears itself on Escape, and that input event must not reopen it.
  let dismissed = false;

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
  const needsText = describeNeeds(needs);
  const element = el(
    'div',
    { class: `take-picker${multiple ? ' is-multiple' : ''}` },
    chips,
    el('div', { class: 'picker-box' }, input, list),
    needsText ? el('div', { class: 'picker-needs', text: `Eligible takes: ${needsText}.` }) : null,
  );
  const usable = (t) => takeEligibility(t, needs).ok;
  const firstUsable = () => results.findIndex(usable);

  function renderChips() {
    chips.replaceChildren(
      ...selected.map((tid) => {
        const t = names.get(tid);
        // A take put here by the URL (a "Run again…" or a link) that this input cannot use
        // says so before the submit refuses it.
        const fit = t ? takeEligibility(t, needs) : { ok: true };
        return el(
          'span',
          { class: `chip${fit.ok ? '' : ' is-ineligible'}`, dataset: { take: tid }, title: fit.ok ? null : `Take #${tid} ${fit.reason}` },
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
    if (!usable(t)) return;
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
            const fit = takeEligibility(t, needs);
            const meta = fit.ok ? [t.content, t.style, t.intensity].filter((v) => v !== null && v !== undefined && v !== '').join(' · ') : `Not usable here: ${fit.reason}`;
            return el(
              'li',
              {
                role: 'option',
                id: `${listId}-${i}`,
                class: `${i === active ? 'is-active' : ''}${selected.includes(tid) ? ' is-selected' : ''}${fit.ok ? '' : ' is-ineligible'}`,
                'aria-selected': String(selected.includes(tid)),
                'aria-disabled': fit.ok ? null : 'true',
                title: fit.ok ? null : `Take #${tid} ${fit.reason}`,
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
      // Newest first from the server; rankTakes puts exact and source takes first.
      const query = input.value.trim();
      const data = await listTakes({ search: query, page_size: 50, ordering: '-created_at' });
      if (mine !== serial) return;
      results = rankTakes(Array.isArray(data.results) ? data.results : [], query, needs);
      list.dataset.query = query; // what the shown results answer (tests wait on it)
      for (const t of results) if (selected.includes(String(t.id))) names.set(String(t.id), t);
      input.dataset.state = '';
    } catch {
      if (mine !== serial) return;
      results = [];
      input.dataset.state = 'error';
    }
    active = firstUsable();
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

  input.addEventListener('focus', () => {
    if (!dismissed) openList();
  });
  input.addEventListener('blur', () => {
    dismissed = false;
    clearTimeout(debounce);
    setTimeout(close, 120);
  });
  input.addEventListener('input', () => {
    dismissed = false;
    openList();
    clearTimeout(debounce);
    debounce = setTimeout(search, 220);
  });
  input.addEventListener('keydown', (e) => {
    if (e.key === 'ArrowDown' || e.key === 'ArrowUp') {
      e.preventDefault();
      dismissed = false;
      openList();
      if (results.length) {
        // Step over takes the input cannot use.
        const step = e.key === 'ArrowDown' ? 1 : -1;
        let next = active;
        for (let k = 0; k < results.length; k += 1) {
          next = (next + step + results.length) % results.length;
          if (usable(results[next])) {
            active = next;
            break;
          }
        }
      }
      renderResults();
      list.querySelector('.is-active')?.scrollIntoView({ block: 'nearest' });
    } else if (e.key === 'Enter') {
      if (open && active >= 0 && results[active]) {
        e.preventDefault();
        choose(results[active]);
      }
    } else if (e.key === 'Escape') {
      if (open) {
        // One Escape closes the list; keep the typed text (the search input would clear it)
        // and stop the key here so a dialog around the form does not also close.
        e.preventDefault();
        e.stopPropagation();
      }
      dismissed = true;
      clearTimeout(debounce);
      serial += 1; // a search in flight no longer re-renders into a closed list
      close();
    } else if (e.key === 'Backspace' && input.value === '' && selected.length) {
      remove(selected[selected.length - 1]);
    }
  });

  setValue(selected);
  return { element, input, getValue: () => selected.slice(), setValue: (ids) => setValue(ids) };
}
