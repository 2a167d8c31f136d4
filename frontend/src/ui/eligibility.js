/**
 * DOM-free eligibility and ranking of takes for the pickers and the spine links.
 *
 * A job type's take parameter states what it accepts in GET /api/job-types/ (`inputs`:
 * {kind: [take kinds], requires: [capability names]}); a take record lists what it has
 * (`capabilities`). Both come from one server module (motions.capabilities), the one that
 * refuses a take at submit, so the rule here is only "kind listed, every requirement held".
 */

/** What each capability means, in the words a picker shows for a missing one. */
export const CAPABILITY_TEXT = {
  skeleton: 'a skeleton (joint rotations)',
  markers: 'markers only (a C3D capture)',
  standard_joints: 'a skeleton that maps to the 17 standard joints (a known rig or C3D trunk markers)',
  captured_spine: 'a deformable spine in its own data (C3D trunk markers or a CMU / Character Creator BVH spine)',
  spine_data: 'stored spine data (made by spine_reconstruct or spine_exaggerate)',
  deformable_spine: 'a deformable spine (its own, or one a spine job made)',
};

const KIND_TEXT = { skeleton: 'skeleton takes', markers: 'marker (C3D) takes' };

/** The input's needs from a job type record: `type.inputs[name]`, or null (any take). */
export function inputNeeds(type, name) {
  const n = type?.inputs?.[name];
  if (!n || typeof n !== 'object') return null;
  return { kind: Array.isArray(n.kind) ? n.kind.map(String) : [], requires: Array.isArray(n.requires) ? n.requires.map(String) : [] };
}

/** One line saying what an input accepts ('' when it takes any take). */
export function describeNeeds(needs) {
  if (!needs) return '';
  const parts = [];
  const kinds = needs.kind ?? [];
  if (kinds.length && kinds.length < Object.keys(KIND_TEXT).length) parts.push(`only ${kinds.map((k) => KIND_TEXT[k] ?? k).join(' or ')}`);
  for (const r of needs.requires ?? []) parts.push(`needs ${CAPABILITY_TEXT[r] ?? r.replace(/_/g, ' ')}`);
  return parts.join('; ');
}

/**
 * Whether `take` fits `needs`: {ok: true} or {ok: false, reason}. A take record without
 * `capabilities` (an older server) is not judged: ok, and the submit check decides.
 */
export function takeEligibility(take, needs) {
  if (!needs) return { ok: true };
  const kinds = needs.kind ?? [];
  if (kinds.length && take?.kind && !kinds.includes(String(take.kind))) {
    return { ok: false, reason: `holds ${take.kind === 'markers' ? 'markers only' : `a ${take.kind}`}; this input takes ${kinds.map((k) => KIND_TEXT[k] ?? k).join(' or ')}` };
  }
  if (!Array.isArray(take?.capabilities)) return { ok: true };
  const lacking = (needs.requires ?? []).filter((r) => !take.capabilities.includes(r));
  if (lacking.length) return { ok: false, reason: `needs ${lacking.map((r) => CAPABILITY_TEXT[r] ?? r).join(' and ')}` };
  return { ok: true };
}

/**
 * Takes a spine job can use (the spine links): reconstructable ones (17 standard joints) and
 * ones with a deformable spine (exaggerate, train, the spine view's charts).
 */
export function spineJobCanUse(take) {
  const caps = take?.capabilities;
  return Array.isArray(caps) && (caps.includes('standard_joints') || caps.includes('deformable_spine'));
}

/**
 * The picker's order for a search `query`: exact name matches, then names starting with it,
 * then source takes (captured, synthetic: what a user uploaded) before generated ones, then
 * the rest; within each group source takes before generated ones, then the server's order.
 * With `needs`, ineligible takes go after every eligible one.
 */
export function rankTakes(takes, query = '', needs = null) {
  const q = String(query ?? '').trim().toLowerCase();
  const list = Array.isArray(takes) ? takes : [];
  const generated = (t) => String(t?.source ?? '').toLowerCase() === 'generated';
  const tier = (t) => {
    const name = String(t?.name ?? '').toLowerCase();
    if (q && name === q) return 0;
    if (q && name.startsWith(q)) return 1;
    return generated(t) ? 3 : 2;
  };
  return list
    .map((t, i) => ({ t, i, bad: takeEligibility(t, needs).ok ? 0 : 1, tier: tier(t), gen: generated(t) ? 1 : 0 }))
    .sort((a, b) => a.bad - b.bad || a.tier - b.tier || a.gen - b.gen || a.i - b.i)
    .map((x) => x.t);
}
