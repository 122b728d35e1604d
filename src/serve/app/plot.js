// A drawing in task coordinates on an SVG: one uniform scale (drawn to scale), y up, a grid
// in task units, named layers. The SVG carries its own style so a downloaded copy looks the
// same as on the page.

import { s, clear, num } from './util.js';

const STYLE = `
.grid line { stroke: #e6e9ef; stroke-width: 1; }
.grid line.axis { stroke: #c3c9d3; }
.grid text { fill: #8a94a3; font: 10px system-ui, sans-serif; }
.task circle { fill: #1f2933; }
.task circle.selected { fill: #d6336c; stroke: #fff; stroke-width: 1.5; }
.task polyline { fill: none; stroke: #1f2933; stroke-width: 1; stroke-opacity: .35; }
.curve { fill: none; stroke: #7048e8; stroke-width: 1.6; }
.curve.faint { stroke-opacity: .45; stroke-dasharray: 4 3; }
.ground-line { stroke: #868e96; stroke-width: 1.2; stroke-dasharray: 6 4; }
.ground path { fill: none; stroke: #495057; stroke-width: 1.2; }
.ground polygon { fill: #dee2e6; stroke: #495057; stroke-width: 1.2; }
.link { stroke-width: 5; stroke-linecap: round; fill: none; }
.link.crank { stroke: #e8590c; }
.link.rocker { stroke: #2f9e44; }
.link.bar { stroke: #1971c2; }
.link.thin { stroke-width: 3; stroke-opacity: .7; }
.plate { fill: #1971c2; fill-opacity: .18; stroke: #1971c2; stroke-width: 2.5; stroke-linejoin: round; }
.joint { fill: #fff; stroke: #212529; stroke-width: 1.6; }
.coupler-point { fill: #d6336c; stroke: #fff; stroke-width: 1.5; }
.link.bar.in-plate { stroke-width: 3; }
.mech [data-index], .mech .coupler-point { cursor: grab; }
.block { fill: #fab005; fill-opacity: .8; stroke: #5c4400; stroke-width: 1.2; }
.guide { stroke: #868e96; stroke-width: 1.2; stroke-dasharray: 8 4; fill: none; }
.body { fill: #495057; fill-opacity: .08; stroke: #495057; stroke-width: 1; }
.body.current { fill: #d6336c; fill-opacity: .25; stroke: #a61e4d; stroke-width: 1.6; }
.body.control { fill: none; stroke: #f08c00; stroke-dasharray: 3 2; }
.body.missing { fill: #fa5252; fill-opacity: .25; stroke: #c92a2a; stroke-dasharray: 4 2; }
.region { fill: none; stroke: #adb5bd; stroke-dasharray: 5 4; }
.trajectory { fill: none; stroke: #d6336c; stroke-width: 1.8; }
.origin-path { fill: none; stroke: #495057; stroke-width: 1; stroke-opacity: .5; }
.pin { fill: #fff; stroke: #a61e4d; stroke-width: 2; }
.band { fill: #f08c00; fill-opacity: .22; stroke: none; }
.band-edge { fill: none; stroke: #e8590c; stroke-width: 1; stroke-opacity: .8; }
.label { font: 11px system-ui, sans-serif; fill: #495057; }
.label.warn { fill: #c92a2a; font-weight: 600; }
`;

/** The smallest box holding every [x, y] of `points` (and `box`, if given). */
export function bbox(points, box = null) {
  let b = box ? { ...box } : { x0: Infinity, y0: Infinity, x1: -Infinity, y1: -Infinity };
  for (const p of points) {
    if (!p || !Number.isFinite(p[0]) || !Number.isFinite(p[1])) continue;
    b.x0 = Math.min(b.x0, p[0]);
    b.y0 = Math.min(b.y0, p[1]);
    b.x1 = Math.max(b.x1, p[0]);
    b.y1 = Math.max(b.y1, p[1]);
  }
  return b;
}

export const validBox = (b) => b && Number.isFinite(b.x0) && Number.isFinite(b.x1) && Number.isFinite(b.y0) && Number.isFinite(b.y1);

function niceStep(span) {
  const raw = span / 8;
  const p = 10 ** Math.floor(Math.log10(raw));
  for (const m of [1, 2, 5, 10]) if (m * p >= raw) return m * p;
  return 10 * p;
}

export class Plot {
  constructor(svg) {
    this.svg = svg;
    const vb = svg.viewBox.baseVal;
    this.W = vb.width;
    this.H = vb.height;
    clear(svg);
    s('style', { text: STYLE }, svg);
    this.layers = {};
    this.fit({ x0: 0, y0: 0, x1: 10, y1: 6 });
  }

  /** A named layer, created (on top of the others) when first asked for. */
  layer(name) {
    if (!this.layers[name]) this.layers[name] = s('g', { class: name, 'data-layer': name }, this.svg);
    return this.layers[name];
  }

  /** Shows `box` (task units), scaled uniformly, with a margin. */
  fit(box, margin = 0.08) {
    let { x0, y0, x1, y1 } = box;
    if (!(x1 > x0)) { x0 -= 1; x1 += 1; }
    if (!(y1 > y0)) { y0 -= 1; y1 += 1; }
    const w = (x1 - x0) * (1 + 2 * margin);
    const hgt = (y1 - y0) * (1 + 2 * margin);
    this.scale = Math.min(this.W / w, this.H / hgt);
    this.cx = (x0 + x1) / 2;
    this.cy = (y0 + y1) / 2;
  }

  /** Zooms by `factor` keeping world point `at` fixed on screen. */
  zoom(factor, at) {
    this.cx = at[0] + (this.cx - at[0]) / factor;
    this.cy = at[1] + (this.cy - at[1]) / factor;
    this.scale *= factor;
  }

  X(x) { return this.W / 2 + (x - this.cx) * this.scale; }
  Y(y) { return this.H / 2 - (y - this.cy) * this.scale; }
  P(p) { return [this.X(p[0]), this.Y(p[1])]; }
  len(d) { return d * this.scale; }

  /** The world box visible. */
  visible() {
    const hw = this.W / 2 / this.scale, hh = this.H / 2 / this.scale;
    return { x0: this.cx - hw, y0: this.cy - hh, x1: this.cx + hw, y1: this.cy + hh };
  }

  /** The task-coordinates point under a mouse event. */
  eventWorld(evt) {
    const ctm = this.svg.getScreenCTM();
    if (!ctm) return [0, 0];
    const pt = new DOMPoint(evt.clientX, evt.clientY).matrixTransform(ctm.inverse());
    return [this.cx + (pt.x - this.W / 2) / this.scale, this.cy - (pt.y - this.H / 2) / this.scale];
  }

  /** SVG points attribute of world points. */
  points(pts) {
    return pts.filter((p) => p).map((p) => `${this.X(p[0]).toFixed(2)},${this.Y(p[1]).toFixed(2)}`).join(' ');
  }

  /** The grid's spacing in task units at the current view. */
  gridStep() {
    const v = this.visible();
    return niceStep(Math.max(v.x1 - v.x0, v.y1 - v.y0));
  }

  /** The grid (task units) in the `grid` layer. */
  drawGrid() {
    const g = clear(this.layer('grid'));
    const v = this.visible();
    const step = this.gridStep();
    const decimals = Math.max(0, -Math.floor(Math.log10(step) + 1e-9));
    const label = (x) => num(Number(x.toFixed(decimals + 1)), 6);
    for (let x = Math.ceil(v.x0 / step) * step; x <= v.x1; x += step) {
      const px = this.X(x);
      s('line', { x1: px, y1: 0, x2: px, y2: this.H, class: Math.abs(x) < step / 2 ? 'axis' : null }, g);
      s('text', { x: px + 3, y: this.H - 4, text: label(x) }, g);
    }
    for (let y = Math.ceil(v.y0 / step) * step; y <= v.y1; y += step) {
      const py = this.Y(y);
      s('line', { x1: 0, y1: py, x2: this.W, y2: py, class: Math.abs(y) < step / 2 ? 'axis' : null }, g);
      s('text', { x: 3, y: py - 3, text: label(y) }, g);
    }
  }

  /** The drawing as a standalone SVG document. */
  serialize() {
    const copy = this.svg.cloneNode(true);
    copy.setAttribute('xmlns', 'http://www.w3.org/2000/svg');
    copy.setAttribute('width', this.W);
    copy.setAttribute('height', this.H);
    const bg = s('rect', { x: 0, y: 0, width: this.W, height: this.H, fill: '#fff' });
    copy.insertBefore(bg, copy.children[1] || null);
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + new XMLSerializer().serializeToString(copy);
  }

  /** Wheel zoom about the cursor; `redraw` repaints. */
  enableZoom(redraw) {
    this.svg.addEventListener('wheel', (e) => {
      e.preventDefault();
      this.zoom(e.deltaY < 0 ? 1.15 : 1 / 1.15, this.eventWorld(e));
      redraw();
    }, { passive: false });
  }
}
