import { el } from '../ui/dom.js';
import { timeChartModel } from '../ui/spine.js';

/**
 * A per-frame chart under the timeline: one line per series over time (s), an optional set
 * of faint reference lines (e.g. the neutral spine while a preview is shown), a playhead
 * that moves without redrawing the lines, and click/drag to seek. Redraws at its width.
 */

const esc = (s) => String(s).replace(/[&<>"']/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&#39;' })[c]);
const f1 = (v) => (Math.round(v * 10) / 10).toString();

export class TimeChart {
  /**
   * @param {{title: string, unit?: string, id: string, height?: number, onSeek?: (t: number) => void}} options
   */
  constructor({ title, unit = '', id, height = 170, onSeek = null }) {
    this.id = id;
    this.height = height;
    this.onSeek = onSeek;
    this.series = [];
    this.reference = [];
    this.frameTime = 1 / 30;
    this.frames = 0;
    this.time = 0;
    this.model = null;
    this.legend = el('ul', { class: 'plot-legend time-chart-legend' });
    this.chart = el('div', { class: 'time-chart-svg', role: 'figure', 'aria-label': title });
    this.element = el(
      'article',
      { class: 'plot-card time-chart', id, dataset: { chart: id } },
      el('header', { class: 'plot-head' }, el('h3', { class: 'plot-title', text: title }), unit ? el('span', { class: 'plot-kind', text: unit }) : null),
      this.legend,
      this.chart,
    );
    this._width = 0;
    this._observer = new ResizeObserver(() => this.draw());
    this._observer.observe(this.chart);
    let dragging = false;
    const seek = (e) => {
      if (!this.model || !this.onSeek) return;
      const rect = this.chart.getBoundingClientRect();
      const px = e.clientX - rect.left;
      const { margin, plotWidth, duration } = this.model;
      const t = Math.min(Math.max((px - margin.left) / plotWidth, 0), 1) * duration;
      this.onSeek(t);
    };
    this.chart.addEventListener('pointerdown', (e) => {
      dragging = true;
      this.chart.setPointerCapture?.(e.pointerId);
      seek(e);
    });
    this.chart.addEventListener('pointermove', (e) => dragging && seek(e));
    const stop = () => {
      dragging = false;
    };
    this.chart.addEventListener('pointerup', stop);
    this.chart.addEventListener('pointercancel', stop);
  }

  /**
   * @param {{name, color, values}[]} series drawn solid
   * @param {{frameTime: number, reference?: {name, color, values}[], yDomain?: [number, number]}} options
   */
  setData(series, { frameTime, reference = [], yDomain } = {}) {
    this.series = series;
    this.reference = reference;
    this.frameTime = frameTime;
    this.frames = Math.max(0, ...series.map((s) => s.values.length));
    this.yDomain = yDomain;
    const items = series.map((s) => el('li', {}, el('span', { class: 'plot-swatch plot-swatch-line', style: `--c:${s.color}` }), s.name));
    if (reference.length) items.push(el('li', { class: 'muted' }, el('span', { class: 'plot-swatch plot-swatch-line is-dashed', style: '--c:#98a2b3' }), 'neutral (c = 0.5)'));
    this.legend.replaceChildren(...items);
    this._width = 0;
    this.draw();
  }

  draw() {
    const width = Math.floor(this.chart.clientWidth);
    if (width <= 0 || width === this._width || this.series.length === 0) return;
    this._width = width;
    const opts = { width, height: this.height, frameTime: this.frameTime, frames: this.frames, yDomain: this.yDomain };
    const model = timeChartModel(this.series, opts);
    const ref = this.reference.length ? timeChartModel(this.reference, { ...opts, yDomain: model.yDomain }) : null;
    this.model = model;
    const { margin: m, plotWidth: pw, plotHeight: ph } = model;
    const parts = [`<rect x="${m.left}" y="${m.top}" width="${f1(pw)}" height="${f1(ph)}" fill="#fff"/>`];
    const labels = [];
    for (const t of model.yLabels) {
      const py = f1(model.y(t.v));
      parts.push(`<line x1="${m.left}" x2="${f1(m.left + pw)}" y1="${py}" y2="${py}" stroke="#eef0f3"/>`);
      labels.push(`<text x="${m.left - 6}" y="${py}" text-anchor="end" dominant-baseline="middle">${esc(t.text)}</text>`);
    }
    for (const t of model.xLabels) {
      const px = f1(model.x(t.v));
      parts.push(`<line x1="${px}" x2="${px}" y1="${m.top}" y2="${f1(m.top + ph)}" stroke="#eef0f3"/>`);
      labels.push(`<text x="${px}" y="${f1(m.top + ph + 15)}" text-anchor="middle">${esc(t.text)}</text>`);
    }
    const clip = `clip-${esc(this.id)}`;
    parts.push(`<g clip-path="url(#${clip})">`);
    if (ref) for (const p of ref.paths) if (p.d) parts.push(`<path class="ref-line" d="${p.d}" fill="none" stroke="${esc(p.color)}" stroke-opacity="0.45" stroke-width="1.2" stroke-dasharray="3 3"/>`);
    for (const p of model.paths) if (p.d) parts.push(`<path class="series-line" data-series="${esc(p.name)}" d="${p.d}" fill="none" stroke="${esc(p.color)}" stroke-width="1.6" stroke-linejoin="round"/>`);
    parts.push('</g>');
    parts.push(`<path d="M${m.left},${m.top}V${f1(m.top + ph)}H${f1(m.left + pw)}" fill="none" stroke="#98a2b3"/>`);
    parts.push(`<g fill="#475467" font-size="11">${labels.join('')}</g>`);
    parts.push(`<line class="playhead" x1="0" x2="0" y1="${m.top}" y2="${f1(m.top + ph)}" stroke="#e11d48" stroke-width="1.5"/>`);
    this.chart.innerHTML = `<svg xmlns="http://www.w3.org/2000/svg" width="${width}" height="${this.height}" viewBox="0 0 ${width} ${this.height}" font-family="system-ui, sans-serif"><defs><clipPath id="${clip}"><rect x="${m.left}" y="${m.top - 2}" width="${f1(pw)}" height="${f1(ph + 4)}"/></clipPath></defs>${parts.join('')}</svg>`;
    this._playhead = this.chart.querySelector('.playhead');
    this.setTime(this.time);
  }

  /** Move the playhead to `time` seconds (cheap: one attribute pair). */
  setTime(time) {
    this.time = time;
    if (!this.model || !this._playhead) return;
    const x = f1(this.model.x(Math.min(Math.max(time, 0), this.model.duration)));
    this._playhead.setAttribute('x1', x);
    this._playhead.setAttribute('x2', x);
  }

  /** Number of solid series lines drawn (for tests). */
  get lineCount() {
    return this.chart.querySelectorAll('path.series-line').length;
  }

  /** The drawn path data, joined: changes when the data changes (for tests). */
  get signature() {
    return [...this.chart.querySelectorAll('path.series-line')].map((p) => p.getAttribute('d')).join('|');
  }

  dispose() {
    this._observer.disconnect();
    this.element.remove();
  }
}
