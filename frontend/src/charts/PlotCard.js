import { el } from '../ui/dom.js';
import { normalisePlot } from './plotData.js';
import { plotSvg } from './svgChart.js';

/**
 * One plot in a card: title, kind, HTML legend, the SVG (redrawn at the card's width on
 * resize), the plot's note and any data warnings, and an "SVG" download for papers.
 */

let serial = 0;

function legend(plot) {
  if (plot.kind === 'heatmap') return null;
  const named = plot.series.filter((s) => s.name);
  if (named.length === 0 || (plot.series.length === 1 && !plot.series[0].band)) return null;
  return el(
    'ul',
    { class: 'plot-legend' },
    plot.series.map((s) =>
      el(
        'li',
        {},
        el('span', { class: `plot-swatch plot-swatch-${plot.kind}${s.band ? ' has-band' : ''}${s.dash ? ' is-dashed' : ''}${s.markers ? ' has-markers' : ''}`, style: `--c:${s.color}` }),
        s.name || '—',
        s.band ? el('span', { class: 'muted', text: ' ± band' }) : null,
      ),
    ),
  );
}

function chartHeight(plot, width, fixed) {
  if (fixed > 0) return fixed;
  if (plot.kind === 'heatmap') {
    const rows = plot.z.length;
    const cols = plot.z[0]?.length || 1;
    // Roughly square cells, within sensible bounds.
    return Math.round(Math.min(Math.max(((width - 140) * rows) / cols + 70, 220), 420));
  }
  return 280;
}

/**
 * @param {object} raw a plot as the API sends it
 * @param {{height?: number}} options a fixed chart height in px (default: by kind)
 * @returns {{element: HTMLElement, plot: object, draw: () => boolean}}
 */
export function plotCard(raw, index = 0, { height = 0 } = {}) {
  const plot = normalisePlot(raw, index);
  serial += 1;
  plot.domId = `p${serial}-${plot.id.replace(/[^A-Za-z0-9_-]/g, '_')}`;
  const chart = el('div', { class: 'plot-chart', role: 'figure', 'aria-label': plot.title });
  const download = el('button', {
    type: 'button',
    class: 'btn btn-small plot-download',
    title: 'Download this plot as SVG',
    text: 'SVG',
    onclick: () => {
      const svg = chart.querySelector('svg');
      if (!svg) return;
      const blob = new Blob([svg.outerHTML], { type: 'image/svg+xml' });
      const a = el('a', { href: URL.createObjectURL(blob), download: `${plot.id}.svg` });
      document.body.append(a);
      a.click();
      a.remove();
      setTimeout(() => URL.revokeObjectURL(a.href), 1000);
    },
  });
  const element = el(
    'article',
    { class: `plot-card plot-${plot.kind}`, dataset: { plot: plot.id, kind: plot.kind } },
    el('header', { class: 'plot-head' }, el('h3', { class: 'plot-title', text: plot.title }), el('span', { class: 'plot-kind', text: plot.kind }), download),
    legend(plot),
    chart,
    plot.note ? el('p', { class: 'plot-note', text: plot.note }) : null,
    plot.warnings.length ? el('p', { class: 'plot-warning', text: `Data problems: ${plot.warnings.join('; ')}` }) : null,
  );

  let drawnWidth = 0;
  function draw() {
    const width = Math.floor(chart.clientWidth);
    if (width <= 0 || width === drawnWidth) return drawnWidth > 0;
    drawnWidth = width;
    if (plot.empty) {
      chart.replaceChildren(el('div', { class: 'plot-empty', text: 'No data to plot.' }));
      return true;
    }
    chart.innerHTML = plotSvg(plot, { width, height: chartHeight(plot, width, height) });
    return true;
  }
  new ResizeObserver(() => draw()).observe(chart);
  return { element, plot, draw };
}
