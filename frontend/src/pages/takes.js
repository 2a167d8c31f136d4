import '../styles/takes.css';
import { getJob, getMe, listTakes, uploadTake } from '../api/index.js';
import { bulkUpdateTakes, deleteTake, exportTakesGlb, getTakeFacets, updateTake } from '../api/takes.js';
import { badge, el, setChildren } from '../ui/dom.js';
import { describeError } from '../ui/errors.js';
import { applyPage, clearPage, mountPager, pageParam, pushQuery, readPage, writePage } from '../ui/pager.js';
import { formatClock, formatCount, formatFps, sourceBadge, viewerUrl } from '../ui/format.js';
import { canAnnotate, canUpload, pageRoles } from '../ui/roles.js';
import { spineViewUseful } from '../ui/spine.js';
import { checkUploadFile, describeLimits, formatBytes, importWarningText, nameFromFile, readLimits, uploadErrors, uploadOutcome } from '../ui/upload.js';
import { jobPageUrl, takeExportUrl, waitForJob } from '../ui/jobs.js';
import { anyFilter, BULK_FIELDS, bulkSummary, choiceLabel, deletePrompt, duplicateTakeId, EDIT_FIELDS, editChanges, editErrors, facetOptions, filtersFromQuery, formValues, queryFromFilters, TAKE_FILTERS } from '../ui/takeEdit.js';

/**
 * Take list page: filterable, sortable, paged table from GET /api/takes/, with a
 * selection that survives paging and opens in the viewer. Filters, ordering and page live
 * in the URL so a view can be bookmarked and the back button works.
 */

const FILTERS = TAKE_FILTERS;
// Typed filters replace the history entry as they change (one entry per search, not per key).
const TYPED = new Set(['search', 'content', 'style', 'performer', 'session']);

const COLUMNS = [
  { key: 'name', label: 'Name', ordering: 'name' },
  { key: 'performer', label: 'Performer' },
  { key: 'content', label: 'Content', ordering: 'content' },
  { key: 'style', label: 'Style', ordering: 'style' },
  { key: 'intensity', label: 'Intensity' },
  { key: 'fps', label: 'FPS', ordering: 'fps', numeric: true },
  { key: 'frame_count', label: 'Frames', ordering: 'frame_count', numeric: true },
  { key: 'duration', label: 'Duration', numeric: true },
  { key: 'source', label: 'Source' },
  { key: 'actions', label: 'Actions' },
];

const annotateUrl = (id) => `/annotate/${encodeURIComponent(id)}/`;


const ui = {
  filters: filtersFromQuery(''),
  ordering: '',
  page: 1,
  pageSize: 0, // learnt from the first full page
  loading: false,
  error: null,
  count: 0,
  next: null,
  previous: null,
  results: [],
  selected: new Map(), // id -> name, kept across pages
  facets: null, // GET /api/takes/facets/ for the current filters: every filter's suggestions
  forAnnotate: false, // ?for=annotate (the nav's "Annotate"): names open the annotation page
  roles: pageRoles(), // from the template; null -> asked from /api/me/
  upload: { busy: false, progress: 0, result: null, errors: {}, general: [], duplicate: null },
  edit: { ids: [], bulk: false, original: null, busy: false, errors: {} },
  remove: { ids: [], names: [], busy: false, error: '' },
  notice: '',
};

const $ = (id) => document.getElementById(id);
let requestSerial = 0;

function readUrl() {
  const q = new URLSearchParams(window.location.search);
  ui.filters = filtersFromQuery(q);
  ui.ordering = q.get('ordering') ?? '';
  ui.page = readPage(q);
  ui.forAnnotate = q.get('for') === 'annotate';
}

function writeUrl({ replace = false } = {}) {
  const q = queryFromFilters(ui.filters);
  if (ui.ordering) q.set('ordering', ui.ordering);
  writePage(q, ui.page);
  if (ui.forAnnotate) q.set('for', 'annotate');
  if (!replace) {
    pushQuery(q);
    return;
  }
  const text = q.toString();
  window.history.replaceState(null, '', `${window.location.pathname}${text ? `?${text}` : ''}`);
}

let facetSerial = 0;
let facetKey = null; // the filters the shown facets were counted for

async function loadFacets({ force = false } = {}) {
  const key = JSON.stringify(ui.filters);
  if (!force && key === facetKey) return; // a new page or ordering: the same counts
  facetKey = key;
  const serial = ++facetSerial;
  try {
    const facets = await getTakeFacets(ui.filters);
    if (serial !== facetSerial) return;
    ui.facets = facets;
  } catch {
    if (serial !== facetSerial) return;
    ui.facets = null; // suggestions only: the list itself says what went wrong
    facetKey = null;
  }
  renderFilters();
}

function performerName(p) {
  if (p === null || p === undefined) return '';
  if (typeof p === 'object') return p.name ?? p.code ?? String(p.id ?? '');
  return String(p);
}

function cellValue(take, key) {
  switch (key) {
    case 'performer':
      return performerName(take.performer);
    case 'fps':
      return formatFps(take.fps);
    case 'frame_count':
      return formatCount(take.frame_count);
    case 'duration':
      if (Number.isFinite(take.duration)) return formatClock(take.duration);
      return take.fps > 0 && Number.isFinite(take.frame_count) ? formatClock(take.frame_count / take.fps) : '—';
    default:
      return take[key] === null || take[key] === undefined ? '' : String(take[key]);
  }
}

async function load() {
  const serial = ++requestSerial;
  ui.loading = true;
  ui.error = null;
  render();
  const params = { page: pageParam(ui.page), ordering: ui.ordering, ...ui.filters };
  loadFacets();
  try {
    const data = await listTakes(params);
    if (serial !== requestSerial) return; // a newer request superseded this one
    applyPage(ui, data);
  } catch (err) {
    if (serial !== requestSerial) return;
    ui.error = err;
    clearPage(ui);
  } finally {
    if (serial === requestSerial) {
      ui.loading = false;
      render();
    }
  }
}

function renderHead() {
  const current = ui.ordering.replace(/^-/, '');
  const desc = ui.ordering.startsWith('-');
  const all = ui.results.length > 0 && ui.results.every((t) => ui.selected.has(String(t.id)));
  const selectAll = el('input', {
    type: 'checkbox',
    'aria-label': 'Select all takes on this page',
    checked: all,
    disabled: ui.results.length === 0,
    onchange: (e) => {
      for (const t of ui.results) {
        if (e.target.checked) ui.selected.set(String(t.id), t.name);
        else ui.selected.delete(String(t.id));
      }
      render();
    },
  });
  $('takes-head').replaceChildren(
    el(
      'tr',
      {},
      el('th', { class: 'col-select' }, selectAll),
      ...COLUMNS.map((c) => {
        if (!c.ordering) return el('th', { class: c.numeric ? 'num' : '', text: c.label });
        const active = current === c.ordering;
        const arrow = active ? (desc ? ' ▼' : ' ▲') : '';
        return el(
          'th',
          { class: c.numeric ? 'num' : '', 'aria-sort': active ? (desc ? 'descending' : 'ascending') : 'none' },
          el('button', {
            type: 'button',
            class: `sort${active ? ' is-active' : ''}`,
            text: `${c.label}${arrow}`,
            onclick: () => {
              ui.ordering = active && !desc ? `-${c.ordering}` : active && desc ? '' : c.ordering;
              ui.page = 1;
              writeUrl();
              load();
            },
          }),
        );
      }),
    ),
  );
}

function renderBody() {
  const body = $('takes-body');
  if (ui.error) {
    body.replaceChildren(el('tr', {}, el('td', { colspan: COLUMNS.length + 1, class: 'table-message is-error', text: `Could not load takes: ${describeError(ui.error)}` })));
    return;
  }
  if (!ui.loading && ui.results.length === 0) {
    const filtered = anyFilter(ui.filters);
    body.replaceChildren(el('tr', {}, el('td', { colspan: COLUMNS.length + 1, class: 'table-message', text: filtered ? 'No takes match these filters.' : 'No takes yet.' })));
    return;
  }
  body.replaceChildren(
    ...ui.results.map((t) => {
      const id = String(t.id);
      const checked = ui.selected.has(id);
      return el(
        'tr',
        { class: checked ? 'is-selected' : '', dataset: { take: id } },
        el(
          'td',
          { class: 'col-select' },
          el('input', {
            type: 'checkbox',
            'aria-label': `Select ${t.name}`,
            checked,
            onchange: (e) => {
              if (e.target.checked) ui.selected.set(id, t.name);
              else ui.selected.delete(id);
              render();
            },
          }),
        ),
        ...COLUMNS.map((c) => {
          if (c.key === 'name') {
            const annotating = ui.forAnnotate && canAnnotate(ui.roles ?? []);
            return el(
              'td',
              { class: 'col-name' },
              el('a', { href: annotating ? annotateUrl(id) : viewerUrl([id]), text: t.name || `Take ${id}` }),
              spineViewUseful(t) ? [' ', el('a', { class: 'spine-link', href: `/spine/${encodeURIComponent(id)}/`, title: 'Spine view: rigid vs deformable, length ratios, exaggeration', text: 'spine' })] : null,
            );
          }
          if (c.key === 'actions') return el('td', { class: 'col-actions' }, rowActions(t, id));
          if (c.key === 'source') return el('td', {}, badge(sourceBadge(t.source)) ?? el('span', { class: 'muted', text: t.source || 'captured' }));
          return el('td', { class: c.numeric ? 'num' : '', text: cellValue(t, c.key) });
        }),
      );
    }),
  );
}

function rowActions(t, id) {
  const label = t.name || `Take ${id}`;
  return [
    canAnnotate(ui.roles ?? []) ? el('a', { class: 'btn btn-small action-annotate', href: annotateUrl(id), title: `Annotate Effort on ${label}`, text: 'Annotate' }) : null,
    // BVH re-imports to the same local rotations; marker-only takes export their positions as CSV.
    t.kind === 'markers' ? null : el('a', { class: 'export-link', href: takeExportUrl(id, 'bvh'), download: '', title: `Export ${label} as BVH`, text: 'BVH' }),
    // glTF (.glb): skinned body and animation in metres, for Blender, game engines and web viewers.
    t.kind === 'markers' ? null : el('a', { class: 'export-link export-glb', href: takeExportUrl(id, 'glb'), download: '', title: `Download ${label} as glTF (.glb) with a body mesh`, text: 'glTF' }),
    el('a', { class: 'export-link', href: takeExportUrl(id, 'csv'), download: '', title: `Export the world positions of ${label} as CSV`, text: 'CSV' }),
    // Marker takes (a cleaned take included) go back out as C3D for Nexus, Mokka or OpenSim.
    t.kind === 'markers' ? el('a', { class: 'export-link export-c3d', href: takeExportUrl(id, 'c3d'), download: '', title: `Export ${label} as C3D`, text: 'C3D' }) : null,
    // Researchers and admins only (the API refuses the others; they get no button at all).
    canUpload(ui.roles ?? []) ? el('button', { type: 'button', class: 'btn btn-small action-edit', title: `Edit ${label}`, text: 'Edit', onclick: () => openEdit([id], t) }) : null,
    canUpload(ui.roles ?? []) ? el('button', { type: 'button', class: 'btn btn-small btn-danger action-delete', title: `Delete ${label}`, text: 'Delete', onclick: () => openDelete([id], [label]) }) : null,
  ];
}

// ---- edit and delete ------------------------------------------------------------------

function openEdit(ids, take = null) {
  const dialog = $('edit-dialog');
  if (!dialog) return;
  const bulk = take === null;
  ui.edit = { ids, bulk, original: take, busy: false, errors: {} };
  const form = $('edit-form');
  const values = bulk ? {} : formValues(take);
  for (const f of EDIT_FIELDS) form.elements.namedItem(f).value = values[f] ?? '';
  $('edit-name-field').hidden = bulk;
  $('edit-intensity-keep').hidden = !bulk;
  $('edit-title').textContent = bulk ? `Edit ${ids.length} selected take${ids.length === 1 ? '' : 's'}` : `Edit ${take.name || `take ${ids[0]}`}`;
  $('edit-hint').textContent = bulk ? 'Fill in what to set on every selected take; blank fields stay as they are. All change, or none.' : 'A performer or session is a name (a new one is made) or a performer id; blank unlinks.';
  renderEdit();
  dialog.showModal();
  form.elements.namedItem(bulk ? BULK_FIELDS[0] : 'name').focus();
}

function renderEdit() {
  const form = $('edit-form');
  if (!form) return;
  const { errors, busy } = ui.edit;
  for (const node of form.querySelectorAll('[data-errors]')) {
    const msgs = errors[node.dataset.errors] ?? [];
    setChildren(node, msgs.map((m) => el('li', { text: m })));
    node.closest('.upload-field')?.classList.toggle('has-error', msgs.length > 0);
  }
  const box = $('edit-error');
  box.hidden = !errors.general?.length;
  box.textContent = (errors.general ?? []).join(' ');
  $('edit-save').disabled = busy;
}

async function submitEdit(e) {
  e.preventDefault();
  const form = $('edit-form');
  const edit = ui.edit;
  if (edit.busy) return;
  const values = Object.fromEntries(EDIT_FIELDS.map((f) => [f, form.elements.namedItem(f).value]));
  const { changes, errors } = editChanges(values, { original: edit.bulk ? null : edit.original, bulk: edit.bulk });
  edit.errors = errors;
  if (Object.keys(errors).length || (!edit.bulk && !Object.keys(changes).length)) {
    if (!Object.keys(errors).length) $('edit-dialog').close(); // nothing changed
    renderEdit();
    return;
  }
  edit.busy = true;
  renderEdit();
  try {
    if (edit.bulk) {
      const done = await bulkUpdateTakes(edit.ids, changes);
      ui.notice = `Done: ${bulkSummary(done.updated, changes)}`;
    } else {
      const take = await updateTake(edit.ids[0], changes);
      ui.notice = `Saved ${take.name || `take ${take.id}`}.`;
      if (ui.selected.has(String(take.id))) ui.selected.set(String(take.id), take.name);
    }
    $('edit-dialog').close();
    facetKey = null;
    load();
  } catch (err) {
    edit.errors = editErrors(err);
  } finally {
    edit.busy = false;
    renderEdit();
    renderNotice();
  }
}

function openDelete(ids, names) {
  const dialog = $('delete-dialog');
  if (!dialog) return;
  ui.remove = { ids, names, busy: false, error: '' };
  $('delete-title').textContent = ids.length === 1 ? 'Delete take' : `Delete ${ids.length} takes`;
  $('delete-prompt').textContent = deletePrompt(names);
  renderDelete();
  dialog.showModal();
  $('delete-cancel').focus();
}

function renderDelete() {
  const box = $('delete-error');
  if (!box) return;
  box.hidden = !ui.remove.error;
  box.textContent = ui.remove.error;
  $('delete-confirm').disabled = ui.remove.busy;
}

async function submitDelete(e) {
  e.preventDefault();
  const r = ui.remove;
  if (r.busy) return;
  r.busy = true;
  r.error = '';
  renderDelete();
  const done = [];
  try {
    for (const id of r.ids) {
      await deleteTake(id);
      done.push(id);
      ui.selected.delete(String(id));
    }
    $('delete-dialog').close();
    ui.notice = done.length === 1 ? `Deleted ${r.names[0]}.` : `Deleted ${done.length} takes.`;
  } catch (err) {
    const left = r.ids.length - done.length;
    r.error = `${done.length ? `Deleted ${done.length}; ` : ''}${left} not deleted: ${describeError(err)}`;
  } finally {
    r.busy = false;
    renderDelete();
    renderNotice();
    if (done.length) {
      facetKey = null;
      load();
    }
  }
}

/** The selected takes as one .glb (a refusal, such as takes of different rigs, is shown). */
async function downloadSelectedGlb() {
  const ids = [...ui.selected.keys()];
  if (!ids.length) return;
  const button = $('export-selected');
  button.disabled = true;
  ui.notice = `Exporting ${ids.length === 1 ? 'the take' : `${ids.length} takes`} as glTF…`;
  renderNotice();
  try {
    const bytes = await exportTakesGlb(ids);
    const url = URL.createObjectURL(new Blob([bytes], { type: 'model/gltf-binary' }));
    const a = el('a', { href: url, download: ids.length === 1 ? `take-${ids[0]}.glb` : `takes-${ids.join('-')}.glb` });
    document.body.append(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(url), 10000);
    ui.notice = '';
  } catch (err) {
    ui.notice = `Could not export glTF: ${describeError(err)}`;
  } finally {
    button.disabled = false;
    renderNotice();
  }
}

function renderNotice() {
  const box = $('takes-notice');
  box.hidden = !ui.notice;
  box.textContent = ui.notice;
}

function bindEdit() {
  const form = $('edit-form');
  if (!form) return;
  form.addEventListener('submit', submitEdit);
  $('edit-cancel').addEventListener('click', () => $('edit-dialog').close());
  $('delete-form').addEventListener('submit', submitDelete);
  $('delete-cancel').addEventListener('click', () => $('delete-dialog').close());
  $('edit-selected').addEventListener('click', () => {
    if (ui.selected.size) openEdit([...ui.selected.keys()]);
  });
  $('delete-selected').addEventListener('click', () => {
    if (ui.selected.size) openDelete([...ui.selected.keys()], [...ui.selected.values()]);
  });
}

// ---- upload ---------------------------------------------------------------------------

let limits = null;

function renderUpload() {
  const form = $('upload-form');
  if (!form) return;
  const u = ui.upload;
  for (const node of form.querySelectorAll('[data-errors]')) {
    const msgs = u.errors[node.dataset.errors] ?? [];
    setChildren(node, msgs.map((m) => el('li', { text: m })));
    node.closest('.upload-field')?.classList.toggle('has-error', msgs.length > 0);
  }
  const box = $('upload-error');
  box.hidden = u.general.length === 0 && !u.duplicate;
  setChildren(
    box,
    u.general.length === 1 ? u.general[0] : el('ul', {}, u.general.map((m) => el('li', { text: m }))),
    u.duplicate
      ? el(
          'div',
          { class: 'upload-duplicate' },
          el('a', { id: 'upload-duplicate-link', href: viewerUrl([u.duplicate]), text: `Open take #${u.duplicate}` }),
          ' ',
          el('button', { type: 'button', class: 'btn btn-small', id: 'upload-anyway', text: 'Upload anyway', onclick: () => submitUpload(null, { allowDuplicate: true }) }),
        )
      : null,
  );
  const bar = $('upload-progress');
  bar.hidden = !u.busy;
  bar.value = u.progress;
  $('upload-submit').disabled = u.busy;
  const result = $('upload-result');
  result.hidden = !u.result;
  if (!u.result) return;
  if (u.result.kind === 'take') {
    const take = u.result.take ?? {};
    const id = String(take.id);
    setChildren(
      result,
      el('strong', { text: `Uploaded ${take.name || `take ${id}`} (#${id})` }),
      take.frame_count ? el('span', { class: 'muted', text: ` · ${formatCount(take.frame_count)} frames at ${formatFps(take.fps)} fps` }) : null,
      ' ',
      el('a', { class: 'btn btn-small', id: 'upload-open', href: viewerUrl([id]), text: 'Open in viewer' }),
      canAnnotate(ui.roles ?? []) ? [' ', el('a', { class: 'btn btn-small', href: annotateUrl(id), text: 'Annotate' })] : null,
      importWarningText(take) ? el('div', { class: 'upload-warning', id: 'upload-warning', text: importWarningText(take) }) : null,
    );
  } else {
    const job = u.result.job;
    const state = u.result.state;
    const taken = u.result.take;
    // A background import's warnings come in its result (the same words the take stores).
    const jobWarning = importWarningText({ provenance: { import_warnings: u.result.warnings ?? [] } });
    setChildren(
      result,
      el('strong', { text: 'Large file: the server imports it in a background job. ' }),
      el('a', { id: 'upload-job', href: jobPageUrl(job), text: `Job #${job}` }),
      el('span', { class: 'muted', text: state ? ` · ${state}` : ' · queued' }),
      taken ? [' ', el('a', { class: 'btn btn-small', id: 'upload-open', href: viewerUrl([taken]), text: `Open take #${taken} in viewer` })] : null,
      jobWarning ? el('div', { class: 'upload-warning', id: 'upload-warning', text: jobWarning }) : null,
    );
  }
}

async function followImportJob(job) {
  // The job page has the whole story; here only the outcome, so the new take gets a link.
  const update = (data) => {
    if (ui.upload.result?.job !== job) return;
    ui.upload.result = { ...ui.upload.result, state: data.state };
    const ids = Array.isArray(data.result?.takes) ? data.result.takes : [];
    if (data.state === 'succeeded' && ids.length) ui.upload.result.take = String(ids[0]);
    if (data.state === 'succeeded' && Array.isArray(data.result?.warnings)) ui.upload.result.warnings = data.result.warnings;
    renderUpload();
  };
  let data = null;
  try {
    data = await waitForJob(job, { getJob, onUpdate: update });
  } catch (err) {
    if (ui.upload.result?.job === job) {
      ui.upload.result = { ...ui.upload.result, state: `unknown (${describeError(err)}); see the job page` };
      renderUpload();
    }
    return;
  }
  if (data?.state === 'succeeded' && ui.upload.result?.job === job) load();
}

async function submitUpload(e, { allowDuplicate = false } = {}) {
  e?.preventDefault();
  const form = $('upload-form');
  const u = ui.upload;
  if (u.busy) return;
  u.errors = {};
  u.general = [];
  u.duplicate = null;
  u.result = null;
  const file = form.elements.namedItem('file').files[0] ?? null;
  const asf = form.elements.namedItem('asf')?.files[0] ?? null;
  const problem = checkUploadFile(file, limits, { asf });
  if (problem) {
    u.errors.file = [problem];
    renderUpload();
    form.elements.namedItem('file').focus();
    return;
  }
  const data = new FormData();
  data.append('file', file);
  if (asf && /\.amc$/i.test(file.name)) data.append('asf', asf);
  for (const name of ['name', 'performer', 'session', 'content', 'style', 'intensity']) {
    const v = String(form.elements.namedItem(name)?.value ?? '').trim();
    if (v) data.append(name, v);
  }
  if (allowDuplicate) data.append('allow_duplicate', 'true'); // said explicitly, by the button
  u.busy = true;
  u.progress = 0;
  $('upload-status').textContent = `Uploading ${file.name} (${formatBytes(file.size)})…`;
  renderUpload();
  try {
    const { status, body } = await uploadTake(data, {
      onProgress: (loaded, total) => {
        u.progress = total ? loaded / total : 0;
        $('upload-progress').value = u.progress;
        $('upload-status').textContent = loaded >= total && total ? `Importing ${file.name}…` : `Uploading ${file.name}: ${Math.round(u.progress * 100)}%`;
      },
    });
    u.result = uploadOutcome(status, body);
    $('upload-status').textContent = '';
    form.reset();
    showAsfField(form);
    form.elements.namedItem('name').placeholder = 'from the file name';
    if (u.result.kind === 'take') {
      facetKey = null; // a new take: new counts, perhaps a new content or performer
      load();
    }
    else if (u.result.job !== null) followImportJob(u.result.job);
  } catch (err) {
    u.duplicate = duplicateTakeId(err);
    const { byField, general } = u.duplicate ? { byField: {}, general: [err.message] } : uploadErrors(err);
    u.errors = byField;
    u.general = general;
    $('upload-status').textContent = '';
  } finally {
    u.busy = false;
    renderUpload();
  }
  const firstBad = Object.keys(u.errors)[0];
  if (firstBad) form.elements.namedItem(firstBad)?.focus();
}

function bindUpload() {
  const form = $('upload-form');
  if (!form) return;
  limits = readLimits(form.dataset);
  $('upload-limits').textContent = describeLimits(limits);
  const toggle = $('upload-toggle');
  toggle.addEventListener('click', () => {
    const panel = $('upload-panel');
    panel.hidden = !panel.hidden;
    toggle.setAttribute('aria-expanded', String(!panel.hidden));
    if (!panel.hidden) form.elements.namedItem('file').focus();
  });
  const fileInput = form.elements.namedItem('file');
  const asfInput = form.elements.namedItem('asf');
  const checkChosen = () => {
    const file = fileInput.files[0] ?? null;
    showAsfField(form);
    const problem = file ? checkUploadFile(file, limits, { asf: asfInput?.files[0] ?? null }) : null;
    ui.upload.errors = problem ? { file: [problem] } : {};
    ui.upload.general = [];
    ui.upload.duplicate = null;
    const nameInput = form.elements.namedItem('name');
    if (file && !nameInput.value.trim()) nameInput.placeholder = nameFromFile(file.name);
    $('upload-status').textContent = file && !problem && file.size > limits.syncMaxBytes ? `${formatBytes(file.size)}: over ${formatBytes(limits.syncMaxBytes)}, so a background job imports it.` : '';
    renderUpload();
  };
  fileInput.addEventListener('change', checkChosen);
  asfInput?.addEventListener('change', checkChosen);
  form.addEventListener('submit', submitUpload);
}

/** The .asf field shows only while an .amc is chosen (its skeleton comes in a second file). */
function showAsfField(form) {
  const field = $('up-asf-field');
  if (!field) return;
  const file = form.elements.namedItem('file').files[0] ?? null;
  field.hidden = !(file && /\.amc$/i.test(file.name));
}

let renderPager = () => {};

function renderSelection() {
  const n = ui.selected.size;
  const open = $('open-viewer');
  open.disabled = n === 0;
  open.textContent = n ? `Open ${n} in viewer` : 'Open in viewer';
  $('selection-info').textContent = n ? [...ui.selected.values()].join(', ') : 'Select takes to compare them side by side.';
  $('clear-selection').hidden = n === 0;
  const glb = $('export-selected');
  glb.hidden = n === 0;
  glb.textContent = n > 1 ? `Download ${n} as glTF` : 'Download glTF';
  for (const id of ['edit-selected', 'delete-selected']) {
    const button = $(id);
    if (button) button.hidden = n === 0;
  }
  const edit = $('edit-selected');
  if (edit) edit.textContent = n ? `Edit ${n} selected…` : 'Edit selected…';
}

function renderFilters() {
  const form = $('take-filters');
  for (const f of FILTERS) {
    const input = form.elements.namedItem(f);
    if (input && document.activeElement !== input) input.value = ui.filters[f];
  }
  for (const k of ['content', 'style', 'performer', 'session']) {
    const list = $(`options-${k}`);
    if (list) list.replaceChildren(...facetOptions(ui.facets, k).map((o) => el('option', { value: o.value, label: o.label })));
  }
  for (const k of ['intensity', 'source', 'kind']) {
    for (const option of form.elements.namedItem(k)?.options ?? []) {
      if (option.value) option.textContent = choiceLabel(ui.facets, k, option.value);
    }
  }
}

function render() {
  $('annotate-hint').hidden = !(ui.forAnnotate && canAnnotate(ui.roles ?? []));
  renderFilters();
  renderHead();
  renderBody();
  renderPager();
  renderSelection();
  $('takes-table').setAttribute('aria-busy', String(ui.loading));
  renderNotice();
}

function bind() {
  const form = $('take-filters');
  let debounce = null;
  let typed = false; // only typing since the last apply: replace the history entry
  const apply = () => {
    const before = JSON.stringify(ui.filters);
    for (const f of FILTERS) ui.filters[f] = (form.elements.namedItem(f)?.value ?? '').trim();
    const replace = typed;
    typed = false;
    if (JSON.stringify(ui.filters) === before) return;
    ui.page = 1;
    writeUrl({ replace });
    load();
  };
  form.addEventListener('submit', (e) => {
    e.preventDefault();
    clearTimeout(debounce);
    apply();
  });
  form.addEventListener('input', (e) => {
    clearTimeout(debounce);
    typed = TYPED.has(e.target.name);
    debounce = setTimeout(apply, e.target.tagName === 'SELECT' ? 0 : 350);
  });
  $('reset-filters').addEventListener('click', () => {
    for (const f of FILTERS) {
      const input = form.elements.namedItem(f);
      if (input) input.value = '';
    }
    apply();
  });
  renderPager = mountPager(ui, {
    noun: 'takes',
    loadingText: 'Loading…',
    onPage: () => {
      writeUrl();
      load();
    },
  });
  $('open-viewer').addEventListener('click', () => {
    if (ui.selected.size) window.location.assign(viewerUrl([...ui.selected.keys()]));
  });
  $('clear-selection').addEventListener('click', () => {
    ui.selected.clear();
    render();
  });
  $('export-selected').addEventListener('click', downloadSelectedGlb);
  window.addEventListener('popstate', () => {
    readUrl();
    load();
  });
}

readUrl();
bind();
bindUpload();
bindEdit();
load();
if (ui.roles === null) {
  // No roles in the page (a page cached from an old template): ask the API, as the other pages do.
  getMe().then(
    (me) => {
      ui.roles = Array.isArray(me?.roles) ? me.roles : [];
      render();
    },
    () => {},
  );
}
window.__takes = ui;
