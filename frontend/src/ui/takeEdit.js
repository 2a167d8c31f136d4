/**
 * The takes page without the DOM: its filters as the URL holds them, the facets' suggestions,
 * and the edit form (one take, or many at once through POST /api/takes/bulk-update/) checked
 * before sending as the API checks it.
 */

/** Filters of the takes list, in the order the page shows them; all are query parameters. */
export const TAKE_FILTERS = ['search', 'content', 'style', 'performer', 'session', 'intensity', 'source', 'kind'];
export const INTENSITIES = ['low', 'neutral', 'high'];
/** What PATCH /api/takes/{id}/ may change; a bulk edit sets all of them but the name. */
export const EDIT_FIELDS = ['name', 'performer', 'session', 'content', 'style', 'intensity', 'labels'];
export const BULK_FIELDS = EDIT_FIELDS.filter((f) => f !== 'name');
const MAX_LENGTH = { name: 255, performer: 200, session: 200, content: 100, style: 100 };

/** URLSearchParams -> {search, content, ...} ('' for each absent filter). */
export function filtersFromQuery(query) {
  const q = query instanceof URLSearchParams ? query : new URLSearchParams(query ?? '');
  return Object.fromEntries(TAKE_FILTERS.map((f) => [f, (q.get(f) ?? '').trim()]));
}

/** Filters -> URLSearchParams holding only the filters set, in TAKE_FILTERS order. */
export function queryFromFilters(filters, query = new URLSearchParams()) {
  for (const f of TAKE_FILTERS) {
    const v = String(filters?.[f] ?? '').trim();
    if (v) query.set(f, v);
  }
  return query;
}

export const anyFilter = (filters) => TAKE_FILTERS.some((f) => String(filters?.[f] ?? '').trim() !== '');

/**
 * One facet of GET /api/takes/facets/ as datalist options: [{value, label}], label with the
 * count ("walk · 12"). Performers and sessions are offered by name (the filter reads a name).
 */
export function facetOptions(facets, key) {
  const rows = Array.isArray(facets?.[key]) ? facets[key] : [];
  const seen = new Set();
  const out = [];
  for (const row of rows) {
    const value = String(row?.value ?? row?.name ?? '');
    if (!value || seen.has(value)) continue;
    seen.add(value);
    out.push({ value, label: `${value} · ${Number(row.count) || 0}` });
  }
  return out;
}

/** A choice filter's option text with its count from the facets: "high · 3" ("high · 0" when
 * no take holds it under the other filters); the bare value before the facets arrive. */
export function choiceLabel(facets, key, value) {
  const rows = Array.isArray(facets?.[key]) ? facets[key] : null;
  if (!rows) return value;
  const row = rows.find((r) => String(r?.value) === value);
  return `${value} · ${Number(row?.count) || 0}`;
}

function parseLabels(text) {
  const raw = String(text ?? '').trim();
  if (!raw) return { value: {} };
  let value;
  try {
    value = JSON.parse(raw);
  } catch {
    return { error: 'labels must be JSON, e.g. {"session": "A"}' };
  }
  if (value === null || typeof value !== 'object' || Array.isArray(value)) return { error: 'labels must be a JSON object, e.g. {"session": "A"}' };
  return { value };
}

/** A take's current values as the edit form shows them (strings; labels as JSON text). */
export function formValues(take = {}) {
  const performer = take.performer && typeof take.performer === 'object' ? take.performer.name : take.performer;
  const session = take.session && typeof take.session === 'object' ? take.session.name : take.session;
  return {
    name: String(take.name ?? ''),
    performer: String(performer ?? ''),
    session: String(session ?? ''),
    content: String(take.content ?? ''),
    style: String(take.style ?? ''),
    intensity: String(take.intensity ?? ''),
    labels: take.labels && Object.keys(take.labels).length ? JSON.stringify(take.labels) : '',
  };
}

/**
 * The edit form's values -> {changes, errors}. One take (`original` given): only the fields
 * that differ from it, a blank performer or session unlinks, the name may not be blank. Many
 * (`bulk`): a blank field is left as it is on every take, so `changes` holds the filled ones
 * and at least one must be. `errors` maps a field to its messages, as the API's fields do.
 */
export function editChanges(values, { original = null, bulk = false } = {}) {
  const errors = {};
  const changes = {};
  const fields = bulk ? BULK_FIELDS : EDIT_FIELDS;
  const before = original ? formValues(original) : null;
  for (const f of fields) {
    const text = String(values?.[f] ?? '').trim();
    if (before && text === before[f]) continue;
    if (bulk && text === '') continue;
    if (f === 'labels') {
      const parsed = parseLabels(text);
      if (parsed.error) errors.labels = [parsed.error];
      else changes.labels = parsed.value;
      continue;
    }
    if (f === 'intensity') {
      if (!INTENSITIES.includes(text)) errors.intensity = [`intensity must be one of ${INTENSITIES.join(', ')}`];
      else changes.intensity = text;
      continue;
    }
    if (f === 'name' && text === '') {
      errors.name = ['a take needs a name'];
      continue;
    }
    if (MAX_LENGTH[f] && text.length > MAX_LENGTH[f]) {
      errors[f] = [`at most ${MAX_LENGTH[f]} characters`];
      continue;
    }
    changes[f] = text;
  }
  if (bulk && !Object.keys(errors).length && !Object.keys(changes).length) errors.general = ['Fill in at least one field to set on the selected takes.'];
  return { changes, errors };
}

/** "Set intensity to high and style to active on the 10 selected takes." */
export function bulkSummary(count, changes) {
  const parts = Object.entries(changes ?? {}).map(([k, v]) => {
    if (k === 'labels') return `labels to ${JSON.stringify(v)}`;
    return v === '' ? `no ${k}` : `${k} to ${v}`;
  });
  const what = parts.length > 1 ? `${parts.slice(0, -1).join(', ')} and ${parts.at(-1)}` : parts[0] ?? 'nothing';
  return `Set ${what} on the ${count} selected take${count === 1 ? '' : 's'}.`;
}

/** A bulk-update or PATCH error's fields ({"set": {...}, "ids": [...]}) -> field -> messages. */
export function editErrors(err) {
  const fields = err?.fields ?? {};
  const inner = fields.set && typeof fields.set === 'object' && !Array.isArray(fields.set) ? fields.set : fields;
  const out = {};
  for (const [k, v] of Object.entries(inner)) {
    if (k === 'missing') continue;
    const msgs = (Array.isArray(v) ? v : [v]).map((m) => (typeof m === 'object' ? JSON.stringify(m) : String(m)));
    out[EDIT_FIELDS.includes(k) ? k : 'general'] = [...(out[EDIT_FIELDS.includes(k) ? k : 'general'] ?? []), ...msgs];
  }
  if (!Object.keys(out).length) out.general = [err?.message || String(err)];
  return out;
}

/** "Delete “walk 1”?" / "Delete 3 takes: a, b, c?" (names cut after 6). */
export function deletePrompt(names) {
  const list = [...names].map((n) => `“${n}”`);
  if (list.length === 1) return `Delete the take ${list[0]}? Its frames and files are removed; this cannot be undone.`;
  const shown = list.length > 6 ? `${list.slice(0, 6).join(', ')} and ${list.length - 6} more` : list.join(', ');
  return `Delete ${list.length} takes: ${shown}? Their frames and files are removed; this cannot be undone.`;
}

/** The take a 409 duplicate_take upload error names, else null. */
export function duplicateTakeId(err) {
  if (err?.code !== 'duplicate_take') return null;
  const take = err?.fields?.take;
  const id = Array.isArray(take) ? take[0] : take;
  return id === undefined || id === null || id === '' ? null : String(id);
}
