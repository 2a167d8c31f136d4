import { finiteRuns, formatSignificant, formatTick, labelLines, luminance, niceTicks, viridis } from './plotData.js';

/**
 * Draws a normalised plot (see plotData.js) as one SVG string: axes with ticks and labels,
 * light grid, lines with shaded bands, scatter points, grouped (or stacked) bars, or a heatmap with a
 * colour bar. The legend is HTML (see PlotCard) so it wraps for many series.
 */

const FONT = "system-ui, -apple-system, 'Segoe UI', Roboto, sans-serif";
const AXIS = '#98a2b3';
const GRID = '#eef0f3';
const TEXT = '#475467';

const esc = (s) => String(s).replace(/[&<>"']/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&#39;' })[c]);
const f1 = (v) => (Math.round(v * 10) / 10).toString();
// Rough text width for layout (SVG has no layout engine); 11px system font ~ 6.2 px/char.
const textWidth = (s, size = 11) => String(s).length * size * 0.56;

function linear([d0, d1], [r0, r1]) {
  const k = (r1 - r0) / (d1 - d0 || 1);
  return (v) => r0 + (v - d0) * k;
}

function yAxisLabels(plot) {
  if (plot.kind === 'heatmap') {
    const rows = plot.z.length;
    return Array.from({ length: rows }, (_, i) => ({ v: i, text: plot.yTicks?.[i] ?? String(i) }));
  }
  const { step, ticks } = niceTicks(plot.yDomain[0], plot.yDomain[1], 5);
  return ticks.map((v) => ({ v, text: formatTick(v, step) }));
}

function xAxisLabels(plot, plotWidth) {
  if (plot.kind === 'heatmap') {
    const cols = plot.z[0]?.length ?? 0;
    return Array.from({ length: cols }, (_, i) => ({ v: i, text: plot.xTicks?.[i] ?? String(i) }));
  }
  if (plot.kind === 'bar') return plot.categories.map((c, i) => ({ v: i, text: c.label }));
  if (plot.xTicks) {
    return plot.xTicks
      .map((text, i) => ({ v: i, text }))
      .filter((t) => t.v >= plot.xDomain[0] - 1e-9 && t.v <= plot.xDomain[1] + 1e-9);
  }
  const count = Math.max(2, Math.min(8, Math.floor(plotWidth / 70)));
  const { step, ticks } = niceTicks(plot.xDomain[0], plot.xDomain[1], count);
  return ticks.map((v) => ({ v, text: formatTick(v, step) }));
}

/**
 * @param {object} plot normalised plot
 * @param {{width:number, height:number}} size
 * @returns {string} SVG markup
 */
export function plotSvg(plot, { width = 520, height = 300 } = {}) {
  const heat = plot.kind === 'heatmap';
  const yLabels = yAxisLabels(plot);
  const yLabelWidth = Math.max(16, ...yLabels.map((t) => textWidth(t.text)));
  const colorBar = heat ? 64 : 0;
  // Margins for `titleLines` lines of y-axis title (rotated, 14 px apart).
  const frame = (titleLines) => {
    const m = { top: 10, right: 14 + colorBar, bottom: 40, left: Math.ceil(yLabelWidth) + 14 + (titleLines ? 4 + 14 * titleLines : 0) };
    let pw = Math.max(40, width - m.left - m.right);
    let xLabels = xAxisLabels(plot, pw);
    const slot = pw / Math.max(xLabels.length, 1);
    const longest = Math.max(0, ...xLabels.map((t) => textWidth(t.text)));
    // Categorical labels that do not fit side by side are turned 35 degrees.
    const rotate = (heat || plot.kind === 'bar' || plot.xTicks) && longest > slot - 6;
    if (rotate) m.bottom += Math.min(70, longest * 0.6);
    if (!plot.xLabel) m.bottom -= 14;
    const ph = Math.max(40, height - m.top - m.bottom);
    pw = Math.max(40, width - m.left - m.right);
    xLabels = xAxisLabels(plot, pw);
    return { m, pw, ph, rotate, xLabels };
  };
  // The y title runs along the plot's height: a long one (a take name + "frame", a unit
  // note) wraps onto a second line, and only then loses its middle.
  let layout = frame(plot.yLabel ? 1 : 0);
  let yTitle = plot.yLabel ? labelLines(plot.yLabel, layout.ph - 4) : [];
  if (yTitle.length > 1) {
    layout = frame(yTitle.length);
    yTitle = labelLines(plot.yLabel, layout.ph - 4, { maxLines: yTitle.length });
  }
  const { m, pw, ph, rotate, xLabels } = layout;
  const xTitle = plot.xLabel ? labelLines(plot.xLabel, pw, { maxLines: 1 }) : [];

  const x = linear(plot.xDomain, [m.left, m.left + pw]);
  // Heatmap rows run top to bottom like the matrix they come from.
  const y = heat ? linear(plot.yDomain, [m.top, m.top + ph]) : linear(plot.yDomain, [m.top + ph, m.top]);
  const parts = [];
  parts.push(`<rect x="${m.left}" y="${m.top}" width="${f1(pw)}" height="${f1(ph)}" fill="#fff"/>`);

  // Grid + tick labels.
  const yl = [];
  for (const t of yLabels) {
    const py = f1(y(t.v));
    if (!heat) parts.push(`<line x1="${m.left}" x2="${f1(m.left + pw)}" y1="${py}" y2="${py}" stroke="${t.v === 0 ? '#d0d5dd' : GRID}"/>`);
    yl.push(`<text x="${m.left - 6}" y="${py}" text-anchor="end" dominant-baseline="middle">${esc(t.text)}</text>`);
  }
  const xl = [];
  for (const t of xLabels) {
    const px = f1(x(t.v));
    if (!heat && plot.kind !== 'bar') parts.push(`<line x1="${px}" x2="${px}" y1="${m.top}" y2="${f1(m.top + ph)}" stroke="${GRID}"/>`);
    const ty = m.top + ph + 14;
    xl.push(
      rotate
        ? `<text x="${px}" y="${ty - 4}" text-anchor="end" transform="rotate(-35 ${px} ${ty - 4})">${esc(t.text)}</text>`
        : `<text x="${px}" y="${ty}" text-anchor="middle">${esc(t.text)}</text>`,
    );
  }

  parts.push(`<g clip-path="url(#clip-${esc(plot.domId)})">`);
  if (plot.refY !== undefined && !plot.refLabel) {
    const ry = f1(y(plot.refY));
    parts.push(`<line x1="${m.left}" x2="${f1(m.left + pw)}" y1="${ry}" y2="${ry}" stroke="#98a2b3" stroke-dasharray="2 3"/>`);
  }
  if (plot.kind === 'line') parts.push(...drawLines(plot, x, y));
  else if (plot.kind === 'scatter') parts.push(...drawScatter(plot, x, y));
  else if (plot.kind === 'bar') parts.push(...drawBars(plot, x, y, pw));
  else parts.push(...drawHeatmap(plot, x, y, pw, ph));
  parts.push('</g>');
  // A labelled reference (a classifier's threshold) is drawn over the lines, so it stays visible.
  if (plot.refY !== undefined && plot.refLabel) {
    const ry = y(plot.refY);
    if (ry >= m.top - 0.5 && ry <= m.top + ph + 0.5) {
      parts.push(`<line class="ref-rule" x1="${m.left}" x2="${f1(m.left + pw)}" y1="${f1(ry)}" y2="${f1(ry)}" stroke="#344054" stroke-width="1.25" stroke-dasharray="6 4"><title>${esc(plot.refLabel)}</title></line>`);
      const above = ry - m.top > 16;
      parts.push(`<text class="ref-label" x="${f1(m.left + pw - 4)}" y="${f1(above ? ry - 4 : ry + 12)}" text-anchor="end" font-size="11" fill="#344054" stroke="#fff" stroke-width="3" paint-order="stroke">${esc(plot.refLabel)}</text>`);
    }
  }

  // Axes frame: left and bottom lines.
  parts.push(`<path d="M${m.left},${m.top}V${f1(m.top + ph)}H${f1(m.left + pw)}" fill="none" stroke="${AXIS}"/>`);
  parts.push(`<g fill="${TEXT}" font-size="11">${yl.join('')}${xl.join('')}</g>`);
  if (xTitle.length) {
    parts.push(`<text class="x-title" x="${f1(m.left + pw / 2)}" y="${height - 6}" text-anchor="middle" font-size="12" fill="#344054"><title>${esc(plot.xLabel)}</title>${esc(xTitle[0])}</text>`);
  }
  if (yTitle.length) {
    const cy = f1(m.top + ph / 2);
    const lines = yTitle.map((line, i) => `<tspan x="0" dy="${i ? 14 : 0}">${esc(line)}</tspan>`).join('');
    parts.push(`<text class="y-title" transform="translate(12 ${cy}) rotate(-90)" text-anchor="middle" font-size="12" fill="#344054"><title>${esc(plot.yLabel)}</title>${lines}</text>`);
  }
  if (heat) parts.push(...drawColorBar(plot, m.left + pw + 16, m.top, ph));

  const clip = `<defs><clipPath id="clip-${esc(plot.domId)}"><rect x="${m.left}" y="${m.top}" width="${f1(pw)}" height="${f1(ph)}"/></clipPath>${heat ? gradientDef(plot.domId) : ''}</defs>`;
  return `<svg xmlns="http://www.w3.org/2000/svg" width="${width}" height="${height}" viewBox="0 0 ${width} ${height}" font-family="${FONT}" role="img" aria-label="${esc(plot.title)}">${clip}${parts.join('')}</svg>`;
}

function drawLines(plot, x, y) {
  const out = [];
  // Bands first so every line stays on top of every band.
  for (const s of plot.series) {
    if (!s.band) continue;
    const { lower, upper } = s.band;
    for (const [a, b] of finiteRuns(s.n, (i) => Number.isFinite(s.x[i]) && Number.isFinite(lower[i]) && Number.isFinite(upper[i]))) {
      let d = `M${f1(x(s.x[a]))},${f1(y(upper[a]))}`;
      for (let i = a + 1; i <= b; i += 1) d += `L${f1(x(s.x[i]))},${f1(y(upper[i]))}`;
      for (let i = b; i >= a; i -= 1) d += `L${f1(x(s.x[i]))},${f1(y(lower[i]))}`;
      out.push(`<path d="${d}Z" fill="${esc(s.color)}" fill-opacity="0.18" stroke="none"/>`);
    }
  }
  for (const s of plot.series) {
    let d = '';
    const runs = finiteRuns(s.n, (i) => Number.isFinite(s.x[i]) && Number.isFinite(s.y[i]));
    for (const [a, b] of runs) {
      d += `M${f1(x(s.x[a]))},${f1(y(s.y[a]))}`;
      for (let i = a + 1; i <= b; i += 1) d += `L${f1(x(s.x[i]))},${f1(y(s.y[i]))}`;
    }
    const dash = s.dash ? ` stroke-dasharray="${esc(s.dash)}"` : '';
    if (d) out.push(`<path d="${d}" fill="none" stroke="${esc(s.color)}" stroke-width="1.75" stroke-linejoin="round" stroke-linecap="round"${dash}/>`);
    if (s.markers) {
      for (let i = 0; i < s.n; i += 1) {
        if (!Number.isFinite(s.x[i]) || !Number.isFinite(s.y[i])) continue;
        out.push(`<circle cx="${f1(x(s.x[i]))}" cy="${f1(y(s.y[i]))}" r="3.5" fill="${esc(s.color)}" stroke="#fff" stroke-width="1.2"/>`);
      }
    } else {
      // Isolated samples (a run of one) would be invisible as a path: mark them.
      for (const [a, b] of runs) if (a === b) out.push(`<circle cx="${f1(x(s.x[a]))}" cy="${f1(y(s.y[a]))}" r="2.5" fill="${esc(s.color)}"/>`);
    }
  }
  return out;
}

function drawScatter(plot, x, y) {
  const total = plot.series.reduce((n, s) => n + s.n, 0);
  const r = total > 3000 ? 1.6 : total > 800 ? 2.2 : 3;
  return plot.series.map((s) => {
    // One path per series (a circle per point as two arcs): thousands of points stay cheap.
    let d = '';
    for (let i = 0; i < s.n; i += 1) {
      if (!Number.isFinite(s.x[i]) || !Number.isFinite(s.y[i])) continue;
      const cx = x(s.x[i]);
      const cy = y(s.y[i]);
      d += `M${f1(cx - r)},${f1(cy)}a${r},${r} 0 1,0 ${2 * r},0a${r},${r} 0 1,0 ${-2 * r},0`;
    }
    return `<path d="${d}" fill="${esc(s.color)}" fill-opacity="0.72" stroke="#fff" stroke-width="0.4"/>`;
  });
}

function drawBars(plot, x, y, pw) {
  const out = [];
  const cats = plot.categories;
  const slot = pw / Math.max(cats.length, 1);
  const group = slot * 0.78;
  const n = Math.max(plot.series.length, 1);
  const bw = group / n;
  const base = y(0);
  const index = new Map(cats.map((c, i) => [c.value, i]));
  if (plot.stacked) return drawStackedBars(plot, x, y, group, index);
  plot.series.forEach((s, k) => {
    for (let i = 0; i < s.n; i += 1) {
      const ci = index.get(plot.xTicks ? Math.round(s.x[i]) : s.x[i]);
      if (ci === undefined || !Number.isFinite(s.y[i])) continue;
      const left = x(ci) - group / 2 + k * bw;
      const top = y(s.y[i]);
      const h = Math.abs(base - top);
      const label = `${s.name ? `${s.name} · ` : ''}${cats[ci].label}: ${s.y[i]}`;
      out.push(
        `<rect x="${f1(left + 0.5)}" y="${f1(Math.min(top, base))}" width="${f1(Math.max(bw - 1, 1))}" height="${f1(Math.max(h, 0.5))}" fill="${esc(s.color)}"><title>${esc(label)}</title></rect>`,
      );
      if (s.band && Number.isFinite(s.band.lower[i]) && Number.isFinite(s.band.upper[i])) {
        const cx = f1(left + bw / 2);
        out.push(`<path d="M${cx},${f1(y(s.band.lower[i]))}V${f1(y(s.band.upper[i]))}M${f1(left + bw / 2 - 3)},${f1(y(s.band.lower[i]))}h6M${f1(left + bw / 2 - 3)},${f1(y(s.band.upper[i]))}h6" stroke="#344054" stroke-width="1"/>`);
      }
    }
  });
  return out;
}

/** One bar per category with the series piled in order (bottom first); a title per piece. */
function drawStackedBars(plot, x, y, group, index) {
  const out = [];
  const up = plot.categories.map(() => 0);
  const down = plot.categories.map(() => 0);
  for (const s of plot.series) {
    for (let i = 0; i < s.n; i += 1) {
      const ci = index.get(plot.xTicks ? Math.round(s.x[i]) : s.x[i]);
      const v = s.y[i];
      if (ci === undefined || !Number.isFinite(v) || v === 0) continue;
      const from = v > 0 ? up[ci] : down[ci];
      const to = from + v;
      if (v > 0) up[ci] = to;
      else down[ci] = to;
      const top = Math.min(y(from), y(to));
      const h = Math.abs(y(to) - y(from));
      const label = `${s.name ? `${s.name} · ` : ''}${plot.categories[ci].label}: ${v}`;
      out.push(
        `<rect x="${f1(x(ci) - group / 2 + 0.5)}" y="${f1(top)}" width="${f1(Math.max(group - 1, 1))}" height="${f1(Math.max(h, 0.5))}" fill="${esc(s.color)}" stroke="#fff" stroke-width="0.5"><title>${esc(label)}</title></rect>`,
      );
    }
  }
  return out;
}

function drawHeatmap(plot, x, y, pw, ph) {
  const out = [];
  const rows = plot.z.length;
  const cols = plot.z[0]?.length ?? 0;
  const cw = pw / Math.max(cols, 1);
  const chh = ph / Math.max(rows, 1);
  const [z0, z1] = plot.zDomain;
  const showText = cw >= 28 && chh >= 16 && rows * cols <= 400;
  for (let r = 0; r < rows; r += 1) {
    for (let c = 0; c < cols; c += 1) {
      const v = plot.z[r][c];
      const left = x(c - 0.5);
      const top = y(r - 0.5);
      const fill = Number.isFinite(v) ? viridis((v - z0) / (z1 - z0 || 1)) : '#f2f4f7';
      const label = `${plot.yTicks?.[r] ?? r} × ${plot.xTicks?.[c] ?? c}: ${Number.isFinite(v) ? v : 'n/a'}`;
      out.push(`<rect x="${f1(left)}" y="${f1(top)}" width="${f1(cw + 0.4)}" height="${f1(chh + 0.4)}" fill="${fill}"><title>${esc(label)}</title></rect>`);
      if (showText && Number.isFinite(v)) {
        // Significant digits, not fixed decimals: energies of 1e-4..1e-3 must not read "0.00".
        const size = cw < 40 ? 10 : 11;
        const txt = [2, 1].map((d) => formatSignificant(v, d)).find((t) => textWidth(t, size) <= cw - 4);
        if (txt === undefined) continue;
        const ink = luminance(fill) > 0.35 ? '#1d2330' : '#ffffff';
        out.push(`<text x="${f1(left + cw / 2)}" y="${f1(top + chh / 2)}" text-anchor="middle" dominant-baseline="central" font-size="${size}" fill="${ink}">${esc(txt)}</text>`);
      }
    }
  }
  return out;
}

function gradientDef(id) {
  const stops = Array.from({ length: 11 }, (_, i) => `<stop offset="${i * 10}%" stop-color="${viridis(1 - i / 10)}"/>`).join('');
  return `<linearGradient id="cbar-${esc(id)}" x1="0" y1="0" x2="0" y2="1">${stops}</linearGradient>`;
}

function drawColorBar(plot, left, top, ph) {
  const [z0, z1] = plot.zDomain;
  const { step, ticks } = niceTicks(z0, z1, 4);
  const y = linear([z0, z1], [top + ph, top]);
  const out = [`<rect x="${left}" y="${top}" width="12" height="${f1(ph)}" fill="url(#cbar-${esc(plot.domId)})" stroke="${AXIS}" stroke-width="0.5"/>`];
  for (const v of ticks) {
    const py = f1(y(v));
    out.push(`<line x1="${left + 12}" x2="${left + 16}" y1="${py}" y2="${py}" stroke="${AXIS}"/>`);
    out.push(`<text x="${left + 19}" y="${py}" dominant-baseline="middle" font-size="10.5" fill="${TEXT}">${esc(formatTick(v, step))}</text>`);
  }
  return out;
}
