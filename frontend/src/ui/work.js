/**
 * "My work" without the DOM: what an expert has left on each panel and survey, what a
 * researcher sees of a panel's progress, and the checks of the new-panel form (the server's
 * rules in laban/serializers.py PanelSerializer and laban/services.py check_panel_owner).
 */

const plural = (n, one, many = `${one}s`) => `${n} ${n === 1 ? one : many}`;

/** The caller's own progress row of a panel (experts see only theirs while it is open). */
export function ownProgress(panel, username) {
  const row = (panel?.progress ?? []).find((r) => r.expert === username);
  const done = new Set((row?.takes ?? []).map(Number));
  const takes = (panel?.take_list ?? []).map((t) => ({ id: Number(t.id), name: t.name, done: done.has(Number(t.id)) }));
  return { takes, annotated: takes.filter((t) => t.done).length, total: takes.length, annotations: row?.annotations ?? 0 };
}

/** "1 of 3 takes annotated" / "all 3 takes annotated" / "no take annotated yet". */
export function panelProgressText({ annotated, total }) {
  if (total > 0 && annotated >= total) return total === 1 ? 'the take is annotated' : `all ${total} takes annotated`;
  if (annotated === 0) return `none of ${plural(total, 'take')} annotated yet`;
  return `${annotated} of ${plural(total, 'take')} annotated`;
}

/**
 * What the survey row says and offers its expert, from the campaign's state and the caller's
 * `my_progress` {answered, total, finished}: only an open campaign with questions left is
 * answered; a finished one says so and offers nothing.
 * @returns {{key: string, label: string, action: string|null}}
 */
export function surveyStatus(survey) {
  const p = survey?.my_progress ?? null;
  const counts = p && p.total > 0 ? `${p.answered} / ${p.total}` : '';
  if (survey?.state === 'generating') return { key: 'generating', label: 'Being prepared', action: null };
  if (survey?.state === 'failed') return { key: 'failed', label: 'Not available (generation failed)', action: null };
  if (p?.finished) return { key: 'finished', label: `Finished · ${counts} answered`, action: null };
  if (survey?.state === 'closed') return { key: 'closed', label: counts ? `Closed · ${counts} answered` : 'Closed', action: null };
  if (survey?.state !== 'ready') return { key: String(survey?.state ?? 'unknown'), label: String(survey?.state ?? 'unknown'), action: null };
  if (!p || p.answered === 0) return { key: 'new', label: counts ? `Not started · 0 / ${p.total}` : 'Not started', action: 'Start' };
  return { key: 'in_progress', label: `${counts} answered`, action: 'Continue' };
}

/** Surveys in the order an expert works through them: what is left to answer first. */
export function sortSurveys(surveys) {
  const rank = { in_progress: 0, new: 1, generating: 2, finished: 3, closed: 4, failed: 5 };
  return [...surveys].sort((a, b) => (rank[surveyStatus(a).key] ?? 9) - (rank[surveyStatus(b).key] ?? 9) || Number(b.id) - Number(a.id));
}

/** A researcher's view of a panel: one row per expert with their count of annotated takes. */
export function expertRows(panel) {
  const total = (panel?.take_list ?? panel?.takes ?? []).length;
  return (panel?.progress ?? [])
    .map((r) => ({ expert: r.expert, annotated: r.annotated_takes ?? 0, total, annotations: r.annotations ?? 0, done: total > 0 && (r.annotated_takes ?? 0) >= total }))
    .sort((a, b) => a.expert.localeCompare(b.expert));
}

/** May this user close or delete the panel? Its maker or an admin; a panel made by a script any researcher. */
export function mayManage(panel, me) {
  const roles = new Set(me?.roles ?? []);
  if (roles.has('admin')) return true;
  if (!roles.has('researcher')) return false;
  return panel?.created_by == null || panel.created_by === me?.username;
}

/**
 * The new-panel form's body and its errors per field, checked before the request (the
 * server checks again): a name, at least one take and at least one expert.
 */
export function panelPayload({ name = '', takes = [], experts = [] } = {}) {
  const errors = {};
  const clean = String(name).trim();
  if (!clean) errors.name = ['Give the panel a name.'];
  else if (clean.length > 200) errors.name = ['At most 200 characters.'];
  const ids = [...new Set(takes.map(Number).filter((n) => Number.isInteger(n) && n > 0))];
  if (ids.length === 0) errors.takes = ['Pick at least one take to annotate.'];
  const who = [...new Set(experts.map(String).filter(Boolean))];
  if (who.length === 0) errors.experts = ['Seat at least one Laban expert.'];
  return { body: { name: clean, takes: ids, experts: who }, errors, ok: Object.keys(errors).length === 0 };
}

/**
 * The open panel that seats `username` on this take, for the annotate page's strip: how many
 * of its takes they have annotated (this take counted from the annotations now on the page,
 * so the strip follows a save or a delete) and the next take left to do.
 * @returns {{panel: object, annotated: number, total: number, next: {id: number, name: string}|null, done: boolean}|null}
 */
export function panelContext({ panels = [], takeId, username, annotations = [] } = {}) {
  const here = Number(takeId);
  const panel = panels.find((p) => p.is_open && (p.experts ?? []).includes(username) && (p.take_list ?? []).some((t) => Number(t.id) === here));
  if (!panel) return null;
  const own = ownProgress(panel, username);
  const mineHere = annotations.some((a) => a.annotator === username && Number(a.take ?? here) === here);
  const takes = own.takes.map((t) => (t.id === here ? { ...t, done: mineHere } : t));
  const annotated = takes.filter((t) => t.done).length;
  const at = takes.findIndex((t) => t.id === here);
  const rest = [...takes.slice(at + 1), ...takes.slice(0, at)].filter((t) => !t.done);
  return { panel, annotated, total: takes.length, next: rest[0] ? { id: rest[0].id, name: rest[0].name } : null, done: annotated === takes.length };
}
