/**
 * The gap strip of a marker take: one row per marker, time left to right, a dark bar where the
 * marker is missing (GET /api/takes/{id}/gaps/). Pure layout (gapStripLayout) and an SVG
 * builder (gapStrip); no network code, no three.js.
 */

const SVG_NS = 'http://www.w3.org/2000/svg';

/**
 * Rectangles of a gap report in a strip `width` px wide with rows `rowHeight` px high.
 * A gap of any length gets at least one pixel, so a one-frame dropout stays visible.
 * @returns {{width: number, height: number, rows: {label: string, y: number, fraction: number}[],
 *            rects: {x: number, y: number, w: number, h: number, marker: string, start: number,
 *                    length: number, edge: boolean}[]}}
 */
export function gapStripLayout(report, { width = 300, rowHeight = 3 } = {}) {
  const frames = Math.max(Number(report?.frame_count) || 0, 1);
  const markers = Array.isArray(report?.markers) ? report.markers : [];
  const scale = width / frames;
  const rows = [];
  const rects = [];
  markers.forEach((m, i) => {
    const y = i * rowHeight;
    rows.push({ label: m.label, y, fraction: m.fraction_missing });
    for (const g of m.gaps ?? []) {
      rects.push({
        x: g.start * scale,
        y,
        w: Math.max(g.length * scale, 1),
        h: rowHeight,
        marker: m.label,
        start: g.start,
        length: g.length,
        edge: Boolean(g.edge),
      });
    }
  });
  return { width, height: markers.length * rowHeight, rows, rects };
}

/** Row height (px) that keeps a strip of `markers` rows within about 120 px: 1 to 4 px. */
export function stripRowHeight(markers) {
  return Math.max(1, Math.min(4, Math.floor(120 / Math.max(markers, 1))));
}

/** One-line summary: "3 of 41 markers have gaps · 1.2 % missing · longest 0.42 s (RFHD)". */
export function gapSummary(report) {
  const markers = report?.markers ?? [];
  const gappy = markers.filter((m) => m.gap_count > 0);
  if (gappy.length === 0) return `no gaps in ${markers.length} markers`;
  const longest = gappy.reduce((a, b) => (b.longest_s > a.longest_s ? b : a));
  const pct = (100 * (report.fraction_missing ?? 0)).toFixed(1);
  return `${gappy.length} of ${markers.length} markers have gaps · ${pct} % missing · longest ${longest.longest_s.toFixed(2)} s (${longest.label})`;
}

function svg(tag, attrs = {}) {
  const node = document.createElementNS(SVG_NS, tag);
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, String(v));
  return node;
}

/** The strip as an SVG element; each gap has a tooltip naming the marker, frames and seconds. */
export function gapStrip(report, options = {}) {
  const layout = gapStripLayout(report, options);
  const rate = Number(report?.rate) || 1;
  const root = svg('svg', {
    class: 'gap-strip',
    width: layout.width,
    height: Math.max(layout.height, 1),
    viewBox: `0 0 ${layout.width} ${Math.max(layout.height, 1)}`,
    role: 'img',
    'aria-label': `Marker gaps: ${gapSummary(report)}`,
  });
  root.append(svg('rect', { class: 'gap-strip-bg', x: 0, y: 0, width: layout.width, height: layout.height }));
  layout.rows.forEach((row, i) => {
    if (i % 2 === 1) root.append(svg('rect', { class: 'gap-strip-row', x: 0, y: row.y, width: layout.width, height: options.rowHeight ?? 3 }));
  });
  for (const r of layout.rects) {
    const rect = svg('rect', { class: r.edge ? 'gap-strip-gap is-edge' : 'gap-strip-gap', x: r.x.toFixed(2), y: r.y, width: r.w.toFixed(2), height: r.h });
    const title = svg('title');
    title.textContent = `${r.marker}: frames ${r.start}–${r.start + r.length - 1} (${(r.length / rate).toFixed(2)} s)${r.edge ? ', at an end of the take' : ''}`;
    rect.append(title);
    root.append(rect);
  }
  return root;
}
