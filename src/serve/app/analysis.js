// The analysis view of a selected answer: the engine's /api/analyze document (speed,
// acceleration, every loop's transmission angle, the input torque of a static load, the
// tolerance band) drawn as the page's own SVG charts, each with a cursor at the animation's
// current input angle, and the band drawn around the curve in the main drawing.

import { $, h, s, clear, num, deg, showError, isDropped, numberValue } from './util.js';

const CHART_W = 340, CHART_H = 120;
const PAD = { l: 44, r: 8, t: 16, b: 20 };

/** The smallest difference of two angles, in [0, π]. */
const angleGap = (a, b) => Math.abs(Math.atan2(Math.sin(a - b), Math.cos(a - b)));
const norm = (v) => (v ? Math.hypot(v[0], v[1]) : null);

/** Whether the engine analyses `doc`: a linkage in the general form, or a four-bar. */
export const analysable = (doc) => Boolean(doc && (doc.linkage || doc.type === 'four-bar'));

/** A crank's joints [pivot, pin] at frame `i` of a frames document: the named joints of
 * /api/mechanism/frames, or the general form's of /api/linkage/frames. */
export function fourBarCrank(frames, i) {
  const f = frames && frames.frames[i];
  if (!f) return null;
  if (Array.isArray(f.joints)) {
    const c = frames.linkage && frames.linkage.crank;
    return c ? [f.joints[c[0]], f.joints[c[1]]] : null;
  }
  return f.joints.A0 && f.joints.A ? [f.joints.A0, f.joints.A] : null;
}

/** The traced point at animation frame `i`, of either frames document (as above). */
export function tracedPoint(frames, i) {
  const f = frames && frames.frames[i];
  if (!f) return null;
  if (Array.isArray(f.joints)) return frames.linkage ? f.joints[frames.linkage.point] || null : null;
  return f.joints.P || null;
}

/**
 * One chart: values against the input angle (degrees) as the page's own SVG, a line per
 * series (a null value breaks it), and a cursor — a vertical line and a dot per series — at
 * one sample.
 */
class Chart {
  constructor(parent, { id, title, unit, xs, series }) {
    this.xs = xs.map(deg);
    this.series = series;
    this.svg = s('svg', { id, class: 'chart analysis-chart', viewBox: `0 0 ${CHART_W} ${CHART_H}`, 'data-chart': id }, parent);
    const ys = series.flatMap((q) => q.values).filter((v) => v !== null && Number.isFinite(v));
    let lo = Math.min(...ys), hi = Math.max(...ys);
    if (!(hi > lo)) { lo -= 1; hi += 1; }
    const x0 = Math.min(...this.xs), x1 = Math.max(...this.xs);
    this.box = { x0, x1: x1 > x0 ? x1 : x0 + 1, y0: lo, y1: hi };
    const { l, r, t, b } = PAD;
    s('rect', { x: l, y: t, width: CHART_W - l - r, height: CHART_H - t - b, class: 'frame' }, this.svg);
    s('text', { x: l, y: 11, class: 'chart-title', text: `${title} (${unit})` }, this.svg);
    s('text', { x: l - 4, y: t + 8, 'text-anchor': 'end', class: 'tick', text: num(hi, 3) }, this.svg);
    s('text', { x: l - 4, y: CHART_H - b, 'text-anchor': 'end', class: 'tick', text: num(lo, 3) }, this.svg);
    s('text', { x: l, y: CHART_H - 6, class: 'tick', text: `${num(x0, 4)}°` }, this.svg);
    s('text', { x: CHART_W - r, y: CHART_H - 6, 'text-anchor': 'end', class: 'tick', text: `${num(x1, 4)}° input` }, this.svg);
    series.forEach((q, k) => {
      let d = '';
      let pen = false;
      q.values.forEach((v, i) => {
        if (v === null || !Number.isFinite(v)) { pen = false; return; }
        d += `${pen ? 'L' : 'M'}${this.X(this.xs[i]).toFixed(2)},${this.Y(v).toFixed(2)}`;
        pen = true;
      });
      s('path', { d, class: `series series-${k}`, 'data-series': q.name }, this.svg);
    });
    this.cursor = s('line', { y1: t, y2: CHART_H - b, class: 'cursor' }, this.svg);
    this.dots = series.map((q, k) => s('circle', { r: 3, class: `cursor-dot series-${k}` }, this.svg));
  }

  X(x) { return PAD.l + ((x - this.box.x0) / (this.box.x1 - this.box.x0)) * (CHART_W - PAD.l - PAD.r); }
  Y(y) { return CHART_H - PAD.b - ((y - this.box.y0) / (this.box.y1 - this.box.y0)) * (CHART_H - PAD.t - PAD.b); }

  /** Puts the cursor at sample `i`. */
  at(i) {
    const x = this.X(this.xs[i]);
    this.cursor.setAttribute('x1', x.toFixed(2));
    this.cursor.setAttribute('x2', x.toFixed(2));
    this.cursor.dataset.sample = String(i);
    this.cursor.dataset.input = String(this.xs[i]);
    this.series.forEach((q, k) => {
      const v = q.values[i];
      const dot = this.dots[k];
      dot.setAttribute('visibility', v === null || !Number.isFinite(v) ? 'hidden' : 'visible');
      if (v !== null && Number.isFinite(v)) {
        dot.setAttribute('cx', x.toFixed(2));
        dot.setAttribute('cy', this.Y(v).toFixed(2));
      }
    });
  }
}

/**
 * The analysis panel of one page. `panel` is an empty element the view fills; `plot` the
 * page's main drawing (the band goes in its `band` layer, under the curve); `requests` the
 * page's Requests (a new task drops an analysis on its way); `crankAt(i)` the animation
 * frame `i`'s crank as [pivot, moving joint] and `pointAt(i)` its traced point, so the
 * cursor finds the analysis sample of the frame shown; `task()` the path task's points (for
 * the timing), or null.
 */
export class AnalysisView {
  constructor({ panel, prefix, plot, requests, crankAt, pointAt, task = () => null }) {
    this.panel = panel;
    this.prefix = prefix;
    this.plot = plot;
    this.requests = requests;
    this.crankAt = crankAt;
    this.pointAt = pointAt;
    this.task = task;
    this.mechanism = null;
    this.doc = null;
    this.charts = [];
    this.frame = 0;
    panel.classList.add('analysis');
    const field = (name, label, attrs) => h('label', {}, label, h('input', { id: `${prefix}analysis-${name}`, ...attrs }));
    this.inputs = {
      speed: field('speed', 'speed (rpm)', { type: 'number', value: 60, step: 'any' }),
      fx: field('fx', 'load Fx', { type: 'number', step: 'any', placeholder: '0' }),
      fy: field('fy', 'load Fy', { type: 'number', step: 'any', placeholder: '0' }),
      tolerance: field('tolerance', 'tolerance ±D', { type: 'number', step: 'any', min: 0, placeholder: 'none' }),
    };
    this.run = h('button', { id: `${prefix}analysis-run`, class: 'small' }, 'Analyse');
    this.run.addEventListener('click', () => this.analyse());
    for (const l of Object.values(this.inputs)) {
      l.querySelector('input').addEventListener('keydown', (e) => { if (e.key === 'Enter') this.analyse(); });
    }
    this.summary = h('dl', { class: 'dims', id: `${prefix}analysis-summary` });
    this.sensitive = h('div', { class: 'sensitive', id: `${prefix}analysis-sensitive` });
    this.chartBox = h('div', { class: 'charts', id: `${prefix}analysis-charts` });
    clear(panel).append(
      h('h3', {}, 'Analysis ', h('span', { class: 'muted', id: `${prefix}analysis-info` }, '')),
      h('div', { class: 'row inline analysis-inputs' }, ...Object.values(this.inputs), this.run),
      this.summary, this.chartBox, this.sensitive,
    );
    panel.hidden = true;
  }

  input(name) { return this.inputs[name].querySelector('input'); }

  /** The inputs as the project file keeps them. */
  settings() {
    const o = {};
    for (const k of Object.keys(this.inputs)) o[k] = this.input(k).value;
    return o;
  }

  setSettings(o) {
    for (const k of Object.keys(this.inputs)) if (o && typeof o[k] === 'string') this.input(k).value = o[k];
  }

  /** A new selected answer (a mechanism document the analysis reads): analysed at once. */
  select(mechanism) {
    this.mechanism = mechanism;
    this.panel.hidden = false;
    return this.analyse();
  }

  hide() {
    this.mechanism = null;
    this.doc = null;
    this.panel.hidden = true;
    delete this.panel.dataset.ready;
    clear(this.chartBox);
    this.charts = [];
    clear(this.plot.layer('band'));
  }

  options() {
    const o = { speed: numberValue(this.input('speed'), 60) };
    const fx = numberValue(this.input('fx'), null), fy = numberValue(this.input('fy'), null);
    if (fx !== null || fy !== null) o.load = [fx || 0, fy || 0];
    const d = numberValue(this.input('tolerance'), null);
    if (d !== null) o.tolerance = d;
    return o;
  }

  async analyse() {
    const mechanism = this.mechanism;
    if (!mechanism) return null;
    const body = { mechanism, options: this.options() };
    const points = this.task();
    if (points && points.length) body.points = points;
    delete this.panel.dataset.ready;
    let doc;
    try {
      doc = await this.requests.api('/api/analyze', body, { what: 'analysing the mechanism', slot: `${this.prefix}analysis` });
    } catch (e) {
      if (!isDropped(e)) showError(e.message, '/api/analyze');
      return null;
    }
    if (this.mechanism !== mechanism) return null;
    this.doc = doc;
    this.render();
    return doc;
  }

  render() {
    const a = this.doc;
    const xs = a.input_angles;
    $(`#${this.prefix}analysis-info`).textContent = `${a.samples} samples · ${num(a.speed_rpm, 4)} rpm · ${a.full_rotation ? 'full rotation' : 'rocking input'}`;
    clear(this.chartBox);
    const charts = [
      { id: `${this.prefix}chart-speed`, title: 'speed of the traced point', unit: 'per s', series: [{ name: 'speed', values: a.velocity.map(norm) }] },
      { id: `${this.prefix}chart-acceleration`, title: 'acceleration', unit: 'per s²', series: [{ name: 'acceleration', values: a.acceleration.map(norm) }] },
      {
        id: `${this.prefix}chart-transmission`, title: 'transmission angle', unit: '°',
        series: a.transmission.map((t) => ({ name: `loop ${t.dyad} (joint ${t.joint})`, values: t.angles.map((v) => (v === null ? null : deg(v))) })),
      },
    ];
    if (a.statics) charts.push({ id: `${this.prefix}chart-torque`, title: 'input torque', unit: 'force × length', series: [{ name: 'torque', values: a.statics.torque }] });
    this.charts = charts.filter((c) => c.series.length).map((c) => new Chart(this.chartBox, { ...c, xs }));
    const dl = clear(this.summary);
    const m = a.summary;
    const peak = (p, f = (v) => num(v, 4)) => (p ? `${f(p.value)} at ${num(deg(p.input), 4)}°` : '—');
    const rows = [
      ['peak speed', peak(m.peak_speed)], ['peak acceleration', peak(m.peak_acceleration)],
      ['least transmission', m.min_transmission ? `${num(deg(m.min_transmission.value), 4)}° (loop ${m.min_transmission.dyad}) at ${num(deg(m.min_transmission.input), 4)}°` : '—'],
    ];
    if (a.statics) rows.push(['load', `(${a.statics.load.map((v) => num(v, 4)).join(', ')})`], ['peak input torque', peak(a.statics.peak_torque)]);
    if (a.timing) rows.push(['task points timed', `${a.timing.length}, farthest ${num(Math.max(...a.timing.map((t) => t.distance)), 3)} from the path`]);
    if (a.tolerance) rows.push(['tolerance band', `±${num(a.tolerance.deviation, 3)}: worst case ${num(a.tolerance.max[0], 3)}, RMS ${num(a.tolerance.max[1], 3)}`]);
    for (const [k, v] of rows) dl.append(h('dt', {}, k), h('dd', { 'data-key': k }, v));
    this.renderSensitive();
    this.drawBand();
    this.panel.dataset.ready = 'true';
    this.panel.dataset.samples = String(a.samples);
    this.cursor(this.frame);
  }

  renderSensitive() {
    const t = this.doc.tolerance;
    const box = clear(this.sensitive);
    if (!t) return;
    box.dataset.mostSensitive = t.most_sensitive;
    box.append(h('p', {}, 'Most sensitive dimension: ', h('strong', { class: 'most-sensitive' }, t.most_sensitive),
      ' — the path moves up to ', num(t.dimensions[0].peak.value, 3), ' per unit of its error.'));
    const rows = t.dimensions.slice(0, 6).map((d) => h('tr', { 'data-dimension': d.name },
      h('td', {}, d.name), h('td', {}, d.kind), h('td', {}, num(d.peak.value, 3)), h('td', {}, `${num(deg(d.peak.input), 4)}°`)));
    box.append(h('table', { class: 'results' },
      h('thead', {}, h('tr', {}, h('th', {}, 'dimension'), h('th', {}, 'kind'), h('th', { title: 'largest |∂d/∂x| over the circuit' }, 'peak sensitivity'), h('th', {}, 'at input'))),
      h('tbody', {}, rows)));
  }

  /**
   * The worst-case band's two edges around the analysed curve, each point moved by its
   * half-width along the curve's normal. A band thinner than 3 px is drawn widened, and the
   * factor said.
   */
  drawBand() {
    const plot = this.plot;
    const g = clear(plot.layer('band'));
    // Under the curve the mechanism view draws.
    const under = plot.layers.under;
    if (under && g.nextSibling !== under) plot.svg.insertBefore(g, under);
    const a = this.doc;
    if (!a || !a.tolerance) return;
    const pts = a.points, w = a.tolerance.worst, n = pts.length;
    const widest = Math.max(...w.filter((v) => v !== null));
    let widen = 1;
    if (plot.len(widest) < 3 && widest > 0) widen = 10 ** Math.ceil(Math.log10(3 / plot.len(widest)));
    const closed = a.full_rotation;
    const edges = [[], []];
    const runs = [];
    const flush = () => {
      if (edges[0].length > 1) runs.push([edges[0].slice(), edges[1].slice()]);
      edges[0].length = 0;
      edges[1].length = 0;
    };
    for (let i = 0; i < n; i++) {
      const prev = pts[i > 0 ? i - 1 : closed ? n - 1 : i], next = pts[i < n - 1 ? i + 1 : closed ? 0 : i];
      const tx = next[0] - prev[0], ty = next[1] - prev[1], len = Math.hypot(tx, ty);
      if (w[i] === null || !(len > 0)) { flush(); continue; }
      const k = (w[i] * widen) / len;
      edges[0].push([pts[i][0] - ty * k, pts[i][1] + tx * k]);
      edges[1].push([pts[i][0] + ty * k, pts[i][1] - tx * k]);
    }
    flush();
    g.dataset.widen = String(widen);
    g.dataset.max = String(widest);
    g.setAttribute('id', `${this.prefix}tolerance-band`);
    for (const [left, right] of runs) {
      const whole = closed && runs.length === 1 && left.length === n;
      const d = whole
        ? `M${plot.points(left).split(' ').join(' L')} Z M${plot.points(right).split(' ').join(' L')} Z`
        : `M${plot.points([...left, ...right.slice().reverse()]).split(' ').join(' L')} Z`;
      s('path', { d, class: 'band', 'fill-rule': 'evenodd' }, g);
      for (const e of [left, right]) s('polyline', { points: plot.points(whole ? [...e, e[0]] : e), class: 'band-edge' }, g);
    }
    if (widen > 1) {
      s('text', { x: 8, y: 16, class: 'label', text: `tolerance band ±${num(a.tolerance.deviation, 3)} drawn ×${widen}` }, g);
    }
  }

  /** Moves the cursor with `player`'s frames (after what the player already draws). */
  follow(player) {
    const draw = player.onFrame;
    player.onFrame = (i) => {
      draw(i);
      this.cursor(i);
    };
  }

  /** Redraws the band whenever `editor` redraws (a zoom, a pan, a fit). */
  redrawWith(editor) {
    const redraw = editor.onRedraw;
    editor.onRedraw = () => {
      redraw();
      this.drawBand();
    };
  }

  /** The analysis sample of animation frame `i`: the nearest in input angle and position. */
  sampleOf(i) {
    const a = this.doc;
    const crank = this.crankAt(i), point = this.pointAt(i);
    if (!a || !crank || !point) return null;
    const j = a.linkage.joints, [p, q] = a.linkage.crank;
    const ref = Math.atan2(j[q][1] - j[p][1], j[q][0] - j[p][0]);
    const phi = Math.atan2(crank[1][1] - crank[0][1], crank[1][0] - crank[0][0]) - ref;
    const [[x0, y0], [x1, y1]] = a.summary.point_range;
    const size = Math.hypot(x1 - x0, y1 - y0) || 1;
    let best = 0, bestScore = Infinity;
    a.input_angles.forEach((u, k) => {
      const d = Math.hypot(a.points[k][0] - point[0], a.points[k][1] - point[1]) / size;
      const score = angleGap(u, phi) ** 2 + d * d;
      if (score < bestScore) { bestScore = score; best = k; }
    });
    return best;
  }

  /** Moves every chart's cursor to the analysis sample of animation frame `i`. */
  cursor(i) {
    this.frame = i;
    if (!this.doc || !this.charts.length) return;
    const k = this.sampleOf(i);
    if (k === null) return;
    for (const c of this.charts) c.at(k);
    const p = this.doc.points[k];
    this.panel.dataset.frame = String(i);
    this.panel.dataset.sample = String(k);
    this.panel.dataset.input = String(this.doc.input_angles[k]);
    this.panel.dataset.x = String(p[0]);
    this.panel.dataset.y = String(p[1]);
  }
}
