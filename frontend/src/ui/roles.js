/**
 * The signed-in user's roles as the page template states them (`<body data-roles>`, from the
 * same context processor as the nav), so a page can hide what the API would refuse without
 * waiting for /api/me/. The API still checks every request; this only shapes the UI.
 */

export const ANNOTATE_ROLES = ['laban_expert', 'admin'];
export const JOB_ROLES = ['researcher', 'admin'];
export const UPLOAD_ROLES = ['researcher', 'admin'];

/** "laban_expert, admin" / "a,b" / array -> ['laban_expert', 'admin'] */
export function parseRoles(value) {
  const list = Array.isArray(value) ? value : String(value ?? '').split(',');
  return [...new Set(list.map((r) => String(r).trim()).filter(Boolean))];
}

/** Roles from the page, or null when the template did not say (a page cached from an old template). */
export function pageRoles(doc = globalThis.document) {
  const raw = doc?.body?.dataset?.roles;
  return raw === undefined ? null : parseRoles(raw);
}

/** True when `roles` holds one of `wanted`; admin holds every role. */
function hasRole(roles, wanted) {
  const held = parseRoles(roles);
  return held.includes('admin') || held.some((r) => wanted.includes(r));
}

export const canAnnotate = (roles) => hasRole(roles, ANNOTATE_ROLES);
export const canRunJobs = (roles) => hasRole(roles, JOB_ROLES);
export const canUpload = (roles) => hasRole(roles, UPLOAD_ROLES);
