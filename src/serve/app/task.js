// Task input: reading task files (CSV or JSON) and drawing a path with the mouse.

import { s, clear, num, h } from './util.js';
import { Plot, bbox, validBox } from './plot.js';

/**
 * The rows of a task file, read by the engine's task-file reader (the command line's):
 * `[x, y]` points for a `path`, `[x, y, theta]` poses for a `motion`, angles in radians
 * (a `theta_deg` column converted). Errors name the file and line. Asked as a request of the
 * view's task (`requests`, a Requests): a Dropped once that task has changed.
 */
export async function readTask(text, name, kind, requests) {
  const doc = await requests.api('/api/task/read', { text, name, kind }, { what: `reading ${name}` });
  return kind === 'path' ? doc.points : doc.poses;
}

/** Reads a file input's file as text. */
export function readFile(input) {
  return new Promise((resolve, reject) => {
    const file = input.files && input.files[0];
    if (!file) return reject(new Error('no file chosen'));
    const reader = new FileReader();
    reader.onload = () => resolve({ name: file.name, text: String(reader.result) });
    reader.onerror = () => reject(new Error(`cannot read ${file.name}`));
    reader.readAsText(file);
  });
}

/** The shipped examples, served as app files. */
export const PATH_EXAMPLES = [
  { file: 'table6.2-closed.csv', label: 'Table 6.2 coupler curve (closed)' },
  { file: 'table6.2-open.csv', label: 'Table 6.2 coupler curve, 40 % (open)' },
  { file: 'table6.4-open.csv', label: 'Tables 6.3/6.4 open path (open)' },
];

export const MOTION_EXAMPLES = [
  { file: 'ch7.6-crank-rocker-motion.csv', label: 'Ch. 7.6 crank-rocker coupler motion' },
  { file: 'table8.2-control-positions.csv', label: 'Table 8.2 B-spline control positions', bspline: 100 },
  { file: 'table9.1-control-positions.csv', label: 'Table 9.1 positions to interpolate', interpolate: 100 },
  { file: 'ch10.6-tangent-lines-motion.csv', label: 'Ch. 10.6 tangent-line motion', lines: true },
  { file: 'ch5-table5.2-positions.csv', label: 'Table 5.2 positions (degrees)' },
  { file: 'ch4.4-bezier-gripper.csv', label: 'Ch. 4.4 gripper Bézier positions (degrees)' },
];

export async function fetchExample(file) {
  const r = await fetch(`/app/ex-${file}`);
  if (!r.ok) throw new Error(`example ${file}: status ${r.status}`);
  return r.text();
}

export function fillExamples(select, list) {
  for (const ex of list) select.append(h('option', { value: ex.file }, ex.label));
}

/**
 * A path task on an SVG canvas: shows the points over a grid, and (while drawing is on)
 * adds a point per click or a stroke of points per press-and-drag.
 */
export class TaskEditor {
  constructor({ svg, drawButton, clearButton, fitButton, count, cursor, onChange }) {
    this.plot = new Plot(svg);
    for (const name of ['grid', 'under', 'task', 'mech', 'over']) this.plot.layer(name);
    this.points = [];
    this.count = count;
    this.onChange = onChange || (() => {});
    this.onRedraw = () => {};
    this.drawButton = drawButton;
    this.drawing = true;
    svg.classList.add('drawing');
    this.plot.fit({ x0: 0, y0: 0, x1: 10, y1: 6 }, 0);
    drawButton.addEventListener('click', () => this.setDrawing(!this.drawing));
    clearButton.addEventListener('click', () => {
      // Keep the old task's scale: its box, without what the answer drew around it.
      const b = bbox(this.points);
      if (validBox(b)) this.plot.fit(b);
      this.extra = [];
      this.setPoints([], { fit: false });
      this.setDrawing(true);
    });
    fitButton.addEventListener('click', () => this.fitView());
    this.plot.enableZoom(() => this.redraw());
    this.listen(svg, cursor);
    this.redraw();
  }

  setDrawing(on) {
    this.drawing = on;
    this.drawButton.setAttribute('aria-pressed', on ? 'true' : 'false');
    this.plot.svg.classList.toggle('drawing', on);
    this.drawTask();
    if (on) this.onChange('draw');
  }

  listen(svg, cursor) {
    let stroke = null;
    svg.addEventListener('pointerdown', (e) => {
      if (!this.drawing || e.button !== 0) return;
      e.preventDefault();
      svg.setPointerCapture(e.pointerId);
      stroke = { x: e.clientX, y: e.clientY, dragging: false, last: null };
    });
    svg.addEventListener('pointermove', (e) => {
      const w = this.plot.eventWorld(e);
      if (cursor) cursor.textContent = `${num(w[0], 4)}, ${num(w[1], 4)}`;
      if (!stroke) return;
      const moved = Math.hypot(e.clientX - stroke.x, e.clientY - stroke.y);
      if (!stroke.dragging && moved > 5) {
        stroke.dragging = true;
        const start = this.plot.eventWorld({ clientX: stroke.x, clientY: stroke.y });
        this.add(start);
        stroke.last = [stroke.x, stroke.y];
      }
      if (stroke.dragging && Math.hypot(e.clientX - stroke.last[0], e.clientY - stroke.last[1]) >= 6) {
        this.add(w);
        stroke.last = [e.clientX, e.clientY];
      }
    });
    const end = (e) => {
      if (!stroke) return;
      if (!stroke.dragging && e.type === 'pointerup') this.add(this.plot.eventWorld(e));
      stroke = null;
      this.onChange('points');
    };
    svg.addEventListener('pointerup', end);
    svg.addEventListener('pointercancel', end);
    svg.addEventListener('pointerleave', () => { if (cursor) cursor.textContent = ''; });
  }

  add(p) {
    this.points.push([p[0], p[1]]);
    this.drawTask();
    this.updateCount();
  }

  setPoints(points, { fit = true } = {}) {
    this.points = points.map((p) => [p[0], p[1]]);
    if (fit && this.points.length) this.fitView();
    else this.redraw();
    this.updateCount();
    this.onChange('points');
  }

  updateCount() {
    const n = this.points.length;
    this.count.textContent = n === 0 ? 'no points' : `${n} point${n === 1 ? '' : 's'}`;
  }

  /** Fits the view to the task and whatever else is drawn (`extra` points). */
  fitView(extra = this.extra || []) {
    const b = bbox(extra, bbox(this.points));
    if (validBox(b)) this.plot.fit(b);
    this.redraw();
  }

  redraw() {
    this.plot.drawGrid();
    this.drawTask();
    this.onRedraw();
  }

  drawTask() {
    const g = clear(this.plot.layer('task'));
    g.setAttribute('id', `${this.plot.svg.id}-task`);
    if (this.points.length === 0) {
      s('text', {
        x: this.plot.W / 2, y: this.plot.H / 2, 'text-anchor': 'middle', class: 'label',
        text: this.drawing ? 'Click to add points, or press and drag to draw the path' : 'Press ✎ Draw to draw a path',
      }, g);
    }
    if (this.points.length > 1) s('polyline', { points: this.plot.points(this.points) }, g);
    const r = this.points.length > 200 ? 1.6 : 2.6;
    for (const p of this.points) s('circle', { cx: this.plot.X(p[0]), cy: this.plot.Y(p[1]), r }, g);
  }
}

