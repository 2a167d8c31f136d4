import { REGION_KEYS } from './effort.js';

/**
 * Timeline layout without the DOM: which body-region tiers to show, lanes for overlapping
 * annotations inside a tier, annotator colours, and frame <-> position mapping.
 */

/** Own annotations in the accent colour; others muted, a hue per annotator. */
export const OWN_COLOR = '#2563eb';
export const OTHER_COLORS = ['#8f7fb8', '#6f9c8f', '#b08a68', '#8d97ab', '#a87890', '#7a9bb5', '#9c9a6a'];

/** FNV-1a 32-bit hash of a string: stable across browsers and sessions. */
export function hashName(name) {
  let h = 0x811c9dc5;
  for (const ch of String(name)) {
    h ^= ch.codePointAt(0);
    h = Math.imul(h, 0x01000193) >>> 0;
  }
  return h >>> 0;
}

/** Own annotations in the accent colour; everyone else by a hash of their username, so a
 * given annotator has the same colour for every viewer whatever else is visible. */
export function annotatorColor(name, me = null) {
  if (me && name === me) return OWN_COLOR;
  return OTHER_COLORS[hashName(name) % OTHER_COLORS.length];
}

/** Map(annotator -> colour) in name order; the signed-in user is always in it. */
export function annotatorColors(annotators, me = null) {
  const map = new Map();
  for (const name of [...new Set(annotators)].sort()) map.set(name, annotatorColor(name, me));
  if (me && !map.has(me)) map.set(me, OWN_COLOR);
  return map;
}

/** Regions with annotations plus the edited one, in the canonical order. */
export function visibleRegions(annotations, editing = null) {
  const used = new Set(annotations.map((a) => a.body_region));
  if (editing) used.add(editing);
  return REGION_KEYS.filter((r) => used.has(r));
}

/**
 * Greedy interval packing: returns Map(id -> lane) so overlapping spans stack. Own
 * annotations first, so they keep the top lane.
 */
export function packLanes(items, me = null) {
  const sorted = [...items].sort(
    (a, b) => (a.annotator === me ? 0 : 1) - (b.annotator === me ? 0 : 1) || a.start_frame - b.start_frame || a.end_frame - b.end_frame,
  );
  const laneEnds = [];
  const lanes = new Map();
  for (const it of sorted) {
    let lane = laneEnds.findIndex((end) => end <= it.start_frame);
    if (lane < 0) {
      lane = laneEnds.length;
      laneEnds.push(0);
    }
    laneEnds[lane] = it.end_frame;
    lanes.set(it.id, lane);
  }
  return { lanes, count: Math.max(laneEnds.length, 1) };
}

/** Frame -> percentage of the track (frame f spans [f, f+1) of frameCount cells). */
export function frameToPct(f, frameCount) {
  return frameCount > 0 ? (Math.min(Math.max(f, 0), frameCount) / frameCount) * 100 : 0;
}

/** Pointer x inside a track of `width` px -> frame (cell under the pointer). */
export function xToFrame(x, width, frameCount) {
  if (!(width > 0) || frameCount <= 0) return 0;
  return Math.min(Math.max(Math.floor((x / width) * frameCount), 0), frameCount - 1);
}

/** Ruler ticks: a round frame step giving about `target` labelled ticks. */
export function rulerTicks(frameCount, fps, target = 10) {
  if (frameCount <= 1) return [];
  const raw = frameCount / target;
  const candidates = [1, 2, 5, 10, 15, 30, 60, 120, 150, 300, 600, 900, 1800, 3600, 7200, 18000, 36000];
  const step = candidates.find((c) => c >= raw) ?? Math.ceil(raw / 36000) * 36000;
  const out = [];
  for (let f = 0; f < frameCount; f += step) out.push({ frame: f, seconds: f / (fps || 30) });
  return out;
}

/**
 * Split plan for "split the take at this frame into phrase components".
 * No segments yet: two segments [0, f) and [f, N). Inside a segment [a, b): shorten it to
 * [a, f) and add [f, b). In a gap: a segment from f to the next segment start (or N).
 * @returns {{patch: {id, end_frame}[], create: {start_frame, end_frame}[]} | {error: string}}
 */
export function splitPlan(segments, frame, frameCount) {
  const f = Math.round(frame);
  if (!(f > 0 && f < frameCount)) return { error: 'Move the playhead inside the take to split it.' };
  const sorted = [...segments].sort((a, b) => a.start_frame - b.start_frame);
  if (sorted.length === 0) {
    return { patch: [], create: [{ start_frame: 0, end_frame: f }, { start_frame: f, end_frame: frameCount }] };
  }
  const inside = sorted.find((s) => s.start_frame < f && f < s.end_frame);
  if (inside) return { patch: [{ id: inside.id, end_frame: f }], create: [{ start_frame: f, end_frame: inside.end_frame }] };
  if (sorted.some((s) => s.start_frame === f)) return { error: `A segment already starts at frame ${f}.` };
  const next = sorted.find((s) => s.start_frame > f);
  return { patch: [], create: [{ start_frame: f, end_frame: next ? next.start_frame : frameCount }] };
}

/** "Phrase 3": the first free default name. */
export function nextSegmentName(segments, base = 'Phrase') {
  const used = new Set(segments.map((s) => s.name));
  for (let i = 1; ; i += 1) if (!used.has(`${base} ${i}`)) return `${base} ${i}`;
}
