// Drawing mechanisms to scale and animating them: any answer's mechanism from its general
// linkage form (the /api/linkage/frames document: links as bars, rigid triangles as plates,
// fixed pivots as grounds, the traced point), the other path mechanisms from their
// /api/mechanism/frames document, and the frame player (play/pause and a slider).

import { s, clear, num, deg, api, showError } from './util.js';

/** Plays frames 0..n-1 in a loop (`period` ms per loop); the slider sets the frame. */
export class Player {
  constructor({ button, slider, label, onFrame, period = 4000, describe }) {
    this.button = button;
    this.slider = slider;
    this.label = label;
    this.onFrame = onFrame;
    this.period = period;
    this.describe = describe || ((i, n) => `${i + 1} / ${n}`);
    this.n = 0;
    this.frame = 0;
    this.playing = false;
    this.raf = null;
    button.addEventListener('click', () => (this.playing ? this.pause() : this.play()));
    slider.addEventListener('input', () => {
      this.pause();
      this.set(Number(slider.value));
    });
  }

  setCount(n) {
    this.n = n;
    this.slider.max = String(Math.max(0, n - 1));
    this.set(Math.min(this.frame, Math.max(0, n - 1)));
  }

  set(i) {
    if (this.n === 0) return;
    this.frame = ((i % this.n) + this.n) % this.n;
    this.slider.value = String(this.frame);
    this.slider.dataset.frame = String(this.frame);
    if (this.label) this.label.textContent = this.describe(this.frame, this.n);
    this.onFrame(this.frame);
  }

  play() {
    if (this.n < 2) return;
    this.playing = true;
    this.button.textContent = '❚❚';
    this.button.dataset.playing = 'true';
    const start = performance.now() - (this.frame / this.n) * this.period;
    const tick = (now) => {
      if (!this.playing) return;
      const i = Math.floor(((now - start) / this.period) * this.n) % this.n;
      // Drawn only while its page is shown.
      if (i !== this.frame && this.slider.offsetParent !== null) this.set(i);
      this.raf = requestAnimationFrame(tick);
    };
    this.raf = requestAnimationFrame(tick);
  }

  pause() {
    this.playing = false;
    this.button.textContent = '▶';
    this.button.dataset.playing = 'false';
    if (this.raf) cancelAnimationFrame(this.raf);
    this.raf = null;
  }
}

const add = (p, q) => [p[0] + q[0], p[1] + q[1]];
const mul = (p, k) => [p[0] * k, p[1] * k];
const rot = (p, a) => [p[0] * Math.cos(a) - p[1] * Math.sin(a), p[0] * Math.sin(a) + p[1] * Math.cos(a)];

/** A fixed pivot's ground symbol at world point `p`. */
export function ground(plot, parent, p, size = 9) {
  const [x, y] = plot.P(p);
  const g = s('g', { class: 'ground' }, parent);
  s('polygon', { points: `${x},${y} ${x - size},${y + size * 1.4} ${x + size},${y + size * 1.4}` }, g);
  let d = `M${x - size * 1.5},${y + size * 1.4} L${x + size * 1.5},${y + size * 1.4}`;
  for (let k = -1.5; k < 1.5; k += 0.6) {
    d += ` M${x + k * size},${y + size * 2} L${x + (k + 0.5) * size},${y + size * 1.4}`;
  }
  s('path', { d }, g);
}

export function link(plot, g, p, q, cls, attrs = {}) {
  const [x1, y1] = plot.P(p), [x2, y2] = plot.P(q);
  return s('line', { x1, y1, x2, y2, class: `link ${cls}`, ...attrs }, g);
}

export function joint(plot, g, p, r = 4.5, cls = 'joint', attrs = {}) {
  const [cx, cy] = plot.P(p);
  return s('circle', { cx, cy, r, class: cls, ...attrs }, g);
}

/** A slider block at world `p` along unit direction `d`. */
export function block(plot, g, p, d, attrs = {}) {
  const [x, y] = plot.P(p);
  const a = (-Math.atan2(d[1], d[0]) * 180) / Math.PI;
  return s('rect', { x: x - 11, y: y - 7, width: 22, height: 14, rx: 2, class: 'block', transform: `rotate(${a.toFixed(2)} ${x.toFixed(2)} ${y.toFixed(2)})`, ...attrs }, g);
}

/** The guide line through `p` along `d` across the visible drawing. */
export function guideLine(plot, g, p, d) {
  const v = plot.visible();
  const L = 2 * Math.hypot(v.x1 - v.x0, v.y1 - v.y0) + Math.hypot(p[0] - plot.cx, p[1] - plot.cy);
  link(plot, g, add(p, mul(d, -L)), add(p, mul(d, L)), '', { class: 'guide' });
}

/** An ellipse's outline (centre, semi-axes, direction of the first axis). */
export function ellipse(plot, g, center, axes, angle, cls = 'guide') {
  const [cx, cy] = plot.P(center);
  return s('ellipse', {
    cx, cy, rx: plot.len(axes[0]), ry: plot.len(axes[1]), class: cls,
    transform: `rotate(${(-deg(angle)).toFixed(3)} ${cx.toFixed(2)} ${cy.toFixed(2)})`,
  }, g);
}

/** Every point a mechanism's frames reach (for fitting the view). */
export function framePoints(frames) {
  const pts = [...frames.curve];
  for (const f of frames.frames) pts.push(...Object.values(f.joints));
  return pts;
}

/** The four-bar's joint names in its general form ([A0, B0, A, B, P]); `J<i>` otherwise. */
const FOUR_BAR_NAMES = ['A0', 'B0', 'A', 'B', 'P'];

/** What a linkage's joint `i` is called in the drawing (its `data-joint`). */
export function jointName(frames, i) {
  return frames.type === 'four-bar' ? FOUR_BAR_NAMES[i] : `J${i}`;
}

const linkageCache = new Map();

/**
 * The /api/linkage/frames document of `linkage` (with the task `points` its fit too), asked
 * once per linkage and task; null when the engine refuses it (the error shown unless `quiet`).
 */
export function linkageFramesOf(linkage, points = null, { quiet = false, frames = 120 } = {}) {
  const body = { linkage, frames };
  if (points && points.length) body.points = points;
  const key = JSON.stringify(body);
  if (!linkageCache.has(key)) {
    if (linkageCache.size > 64) linkageCache.clear();
    linkageCache.set(key, api('/api/linkage/frames', body).catch((e) => {
      linkageCache.delete(key);
      if (!quiet) showError(e.message, '/api/linkage/frames');
      return null;
    }));
  }
  return linkageCache.get(key);
}

/** Each loop's transmission angle range of a linkage frames document, in degrees. */
export function loopsText(frames) {
  const t = frames && frames.transmission;
  if (!t || !t.length) return '—';
  return t.map((l) => `${deg(l.range[0]).toFixed(1)}°–${deg(l.range[1]).toFixed(1)}°`).join(', ');
}

/**
 * The static part of a linkage's drawing (its traced curve, the ground line between its
 * fixed pivots and their ground symbols) in `g`.
 */
function drawLinkageStatic(plot, g, frames, prefix) {
  const curve = s('polyline', {
    id: `${prefix}coupler-curve`, class: 'curve', points: plot.points([...frames.curve, frames.curve[0]]),
  }, g);
  curve.dataset.closed = 'true';
  const at = frames.linkage.joints;
  const fixed = frames.linkage.fixed;
  for (let k = 1; k < fixed.length; k++) link(plot, g, at[fixed[k - 1]], at[fixed[k]], '', { class: 'ground-line' });
  for (const i of fixed) ground(plot, g, at[i]);
}

/**
 * A linkage at one frame in `g`: its rigid triangles as plates, every link as a bar (the
 * crank, the rocker and coupler of a four-bar named as the path page always named them),
 * every joint (`data-joint`, `data-index`) and the traced point.
 */
function drawLinkageFrame(plot, g, frames, i, prefix) {
  const f = frames.frames[i];
  const j = f.joints, l = frames.linkage;
  const plates = frames.plates || [];
  plates.forEach((tri, k) => {
    s('polygon', { points: plot.points(tri.map((n) => j[n])), class: 'plate', id: k === 0 ? `${prefix}link-coupler` : `${prefix}plate-${k}`, 'data-plate': tri.join('-') }, g);
  });
  const inPlate = ([a, b]) => plates.some((t) => t.includes(a) && t.includes(b));
  let rocker = false;
  for (const [a, b] of frames.links) {
    const crank = a === l.crank[0] && b === l.crank[1];
    const fromGround = !crank && (l.fixed.includes(a) || l.fixed.includes(b));
    let cls = crank ? 'crank' : fromGround ? 'rocker' : inPlate([a, b]) ? 'bar in-plate' : 'bar';
    const attrs = { 'data-link': `${a}-${b}` };
    if (crank) attrs.id = `${prefix}link-crank`;
    else if (fromGround && !rocker) { attrs.id = `${prefix}link-rocker`; rocker = true; }
    link(plot, g, j[a], j[b], cls, attrs);
  }
  j.forEach((p, n) => {
    if (n === l.point) return;
    const fixed = l.fixed.includes(n);
    const e = joint(plot, g, p, fixed ? 5 : 4.5, fixed ? 'joint fixed' : 'joint', { 'data-joint': jointName(frames, n), 'data-index': n });
    e.dataset.x = String(p[0]);
    e.dataset.y = String(p[1]);
  });
  return j[l.point];
}

/**
 * A path answer's mechanism drawn on a TaskEditor's plot: its curve, fixed pivots, links and
 * coupler point at one frame. `prefix` makes the element ids unique per page.
 */
export class MechanismView {
  constructor({ editor, controls, button, slider, label, prefix = '' }) {
    this.editor = editor;
    this.plot = editor.plot;
    this.controls = controls;
    this.prefix = prefix;
    this.doc = null;
    this.frames = null;
    this.player = new Player({
      button, slider, label,
      onFrame: (i) => this.drawFrame(i),
      describe: (i, n) => this.describeFrame(i, n),
    });
    editor.onRedraw = () => { if (this.frames) { this.drawStatic(); this.drawFrame(this.player.frame); } };
  }

  describeFrame(i, n) {
    const f = this.frames && this.frames.frames[i];
    if (!f) return '';
    if (this.frames.linkage) return `input ${num(deg(f.input), 4)}°  (${i + 1}/${n})`;
    return this.frames.type === 'four-bar' ? `φ = ${num(deg(f.input), 4)}°  (${i + 1}/${n})` : `t = ${f.input.toFixed(3)}  (${i + 1}/${n})`;
  }

  /** Shows `doc` moving through `frames`; fits the view to task and mechanism. */
  show(doc, frames, { fit = true } = {}) {
    this.doc = doc;
    this.frames = frames;
    this.controls.hidden = false;
    this.editor.extra = framePoints(frames);
    if (fit) this.editor.fitView();
    this.plot.svg.scrollIntoView({ block: 'nearest' });
    this.player.frame = 0;
    this.player.setCount(frames.frames.length);
    this.drawStatic();
    this.player.set(0);
    this.player.play();
  }

  hide() {
    this.player.pause();
    this.doc = null;
    this.frames = null;
    this.editor.extra = [];
    this.controls.hidden = true;
    clear(this.plot.layer('under'));
    clear(this.plot.layer('mech'));
  }

  /** New frames of the same mechanism (an edit): drawn at once, the view and frame kept. */
  update(doc, frames) {
    this.doc = doc;
    this.frames = frames;
    this.editor.extra = framePoints(frames);
    this.player.setCount(frames.frames.length);
    this.drawStatic();
    this.drawFrame(this.player.frame);
  }

  drawStatic() {
    const g = clear(this.plot.layer('under'));
    const f = this.frames;
    if (f.linkage) return drawLinkageStatic(this.plot, g, f, this.prefix);
    const curve = s('polyline', {
      id: `${this.prefix}coupler-curve`, class: 'curve',
      points: this.plot.points(f.closed ? [...f.curve, f.curve[0]] : f.curve),
    }, g);
    curve.dataset.closed = String(f.closed);
    const d = this.doc;
    if (d.type === 'four-bar') {
      link(this.plot, g, d.ground[0], d.ground[1], '', { class: 'ground-line' });
      ground(this.plot, g, d.ground[0]);
      ground(this.plot, g, d.ground[1]);
    } else if (d.type === 'crank' || d.type === 'rocker') {
      ground(this.plot, g, d.center);
    } else if (d.type === 'slider') {
      const a = add(d.point, mul(d.direction, d.extent[0] - 0.1 * (d.extent[1] - d.extent[0])));
      const b = add(d.point, mul(d.direction, d.extent[1] + 0.1 * (d.extent[1] - d.extent[0])));
      link(this.plot, g, a, b, '', { class: 'guide' });
    } else if (d.type === 'trammel') {
      const u = rot([1, 0], d.angle), v = rot([0, 1], d.angle);
      const r = d.semi_axes[0] - d.semi_axes[1];
      link(this.plot, g, add(d.center, mul(u, -r * 1.15)), add(d.center, mul(u, r * 1.15)), '', { class: 'guide' });
      link(this.plot, g, add(d.center, mul(v, -r * 1.15)), add(d.center, mul(v, r * 1.15)), '', { class: 'guide' });
    }
  }

  drawFrame(i) {
    const g = clear(this.plot.layer('mech'));
    const f = this.frames && this.frames.frames[i];
    if (!f) return;
    const d = this.doc, plot = this.plot;
    if (this.frames.linkage) {
      const traced = drawLinkageFrame(plot, g, this.frames, i, this.prefix);
      return this.drawPoint(g, traced, i);
    }
    const j = f.joints;
    if (d.type === 'four-bar') {
      s('polygon', { points: plot.points([j.A, j.B, j.P]), class: 'plate', id: `${this.prefix}link-coupler` }, g);
      link(plot, g, j.A0, j.A, 'crank', { id: `${this.prefix}link-crank` });
      link(plot, g, j.B0, j.B, 'rocker', { id: `${this.prefix}link-rocker` });
      for (const name of ['A0', 'B0', 'A', 'B']) joint(plot, g, j[name], 4.5, 'joint', { 'data-joint': name });
    } else if (j.O) {
      link(plot, g, j.O, j.P, d.type === 'crank' ? 'crank' : 'rocker', { id: `${this.prefix}link-crank` });
      joint(plot, g, j.O, 4.5, 'joint', { 'data-joint': 'O' });
    } else if (d.type === 'slider') {
      block(plot, g, j.P, d.direction);
    } else if (d.type === 'trammel') {
      // The blocks ride the ellipse's axes.
      const u = rot([1, 0], d.angle), v = rot([0, 1], d.angle);
      link(plot, g, j.B, j.P, 'bar');
      block(plot, g, j.A, u, { 'data-joint': 'A', 'data-x': j.A[0], 'data-y': j.A[1] });
      block(plot, g, j.B, v, { 'data-joint': 'B', 'data-x': j.B[0], 'data-y': j.B[1] });
      joint(plot, g, j.A, 3.5);
      joint(plot, g, j.B, 3.5);
    }
    this.drawPoint(g, j.P, i);
  }

  /** The traced point at `p` (frame `i`), over everything else. */
  drawPoint(g, p, i) {
    const e = joint(this.plot, g, p, 5.5, 'coupler-point', { id: `${this.prefix}coupler-point` });
    e.dataset.x = String(p[0]);
    e.dataset.y = String(p[1]);
    e.dataset.frame = String(i);
    if (this.onDrawn) this.onDrawn(g, i);
  }
}
