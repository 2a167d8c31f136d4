/**
 * Annotator panels and what a closed one freezes, without the DOM (the server's rules in
 * laban/services.py: create_annotation and frozen_by), so the annotate page can say so
 * before the expert edits, instead of failing with a 409 on Save.
 */

function sameTake(panel, takeId) {
  return (panel?.takes ?? []).map(Number).includes(Number(takeId));
}

function sitsOn(panel, username) {
  return Boolean(username) && (panel?.experts ?? []).includes(username);
}

/**
 * @param {{panels: object[], takeId: number|string, me: {username: string, roles: string[]}, annotations: object[]}} args
 * @returns {{blocked: object|null, frozen: Map<number, object>}} `blocked`: the closed panel
 *   that refuses new annotations by `me` on the take (none while one of their panels on it is
 *   open); `frozen`: annotation id -> the closed panel that made it read-only. Admins may
 *   still correct everything: nothing is locked for them.
 */
export function panelLock({ panels = [], takeId, me = null, annotations = [] } = {}) {
  const frozen = new Map();
  const roles = new Set(me?.roles ?? []);
  if (roles.has('admin') || !me?.username) return { blocked: null, frozen };
  const mine = panels.filter((p) => sameTake(p, takeId) && sitsOn(p, me.username));
  const open = mine.some((p) => p.is_open);
  const closed = mine.filter((p) => !p.is_open).sort((a, b) => String(b.created_at).localeCompare(String(a.created_at)));
  const byId = new Map(panels.map((p) => [Number(p.id), p]));
  for (const a of annotations) {
    if (a.annotator !== me.username) continue;
    const own = a.panel != null ? byId.get(Number(a.panel)) : null;
    if (own && !own.is_open) {
      frozen.set(a.id, own);
      continue;
    }
    // Made while a closed panel of this take and expert was open (a member of two panels).
    const t = Date.parse(a.created_at);
    const during = closed
      .filter((p) => p.closed_at && Date.parse(p.created_at) <= t && t <= Date.parse(p.closed_at))
      .sort((x, y) => Date.parse(x.closed_at) - Date.parse(y.closed_at))[0];
    if (during) frozen.set(a.id, during);
  }
  return { blocked: open ? null : (closed[0] ?? null), frozen };
}

/** "Panel “Wave” (closed 2026-12-17 20:38)" for notices. */
export function panelName(panel) {
  const when = panel?.closed_at ? ` (closed ${String(panel.closed_at).slice(0, 16).replace('T', ' ')} UTC)` : '';
  return `Panel “${panel?.name ?? panel?.id}”${when}`;
}
