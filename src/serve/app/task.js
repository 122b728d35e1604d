// Task input: reading task files (CSV or JSON) and drawing a path with the mouse.

import { s, clear, num, h, showError } from './util.js';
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

/** Most edits the task's undo keeps. */
const UNDO_DEPTH = 200;
/** How near (px) a press must be to a point to take it. */
const NEAR_PX = 8;

/** The nearest point of segment a–b to p, and the distance. */
function nearestOnSegment(p, a, b) {
  const dx = b[0] - a[0], dy = b[1] - a[1];
  const len2 = dx * dx + dy * dy;
  const t = len2 > 0 ? Math.min(1, Math.max(0, ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2)) : 0;
  const q = [a[0] + t * dx, a[1] + t * dy];
  return { q, d: Math.hypot(p[0] - q[0], p[1] - q[1]) };
}

/**
 * A path task on an SVG canvas: shows the points over a grid; while drawing is on, adds a
 * point per click or a stroke of points per press-and-drag; while editing is on, a press on a
 * point drags it, a click selects it (Delete removes it), a double click inserts a point on
 * the nearest segment, and a press elsewhere pans. The wheel zooms; Snap puts every added,
 * moved or inserted point on the grid; Undo (or Ctrl+Z) takes back the last change.
 */
export class TaskEditor {
  constructor({ svg, drawButton, clearButton, fitButton, count, cursor, onChange }) {
    this.plot = new Plot(svg);
    for (const name of ['grid', 'under', 'task', 'mech', 'over']) this.plot.layer(name);
    this.points = [];
    this.history = [];
    this.selected = -1;
    this.count = count;
    this.onChange = onChange || (() => {});
    this.onRedraw = () => {};
    this.drawButton = drawButton;
    this.drawing = true;
    this.editing = false;
    svg.classList.add('drawing');
    this.plot.fit({ x0: 0, y0: 0, x1: 10, y1: 6 }, 0);
    const id = svg.id;
    this.editButton = h('button', { id: `${id}-edit`, class: 'toggle', 'aria-pressed': 'false', title: 'Move (drag), select (click), insert (double click) points; drag elsewhere to pan' }, '✥ Edit');
    this.deleteButton = h('button', { id: `${id}-delete`, disabled: true, title: 'Delete the selected point (Delete)' }, 'Delete point');
    this.undoButton = h('button', { id: `${id}-undo`, disabled: true, title: 'Undo the last change of the task (Ctrl+Z)' }, 'Undo');
    this.snapBox = h('input', { type: 'checkbox', id: `${id}-snap` });
    clearButton.after(this.editButton, this.deleteButton, this.undoButton, h('label', { class: 'check snap', title: 'Put points on the grid' }, this.snapBox, 'Snap'));
    drawButton.addEventListener('click', () => this.setDrawing(!this.drawing));
    this.editButton.addEventListener('click', () => this.setEditing(!this.editing));
    this.deleteButton.addEventListener('click', () => this.deleteSelected());
    this.undoButton.addEventListener('click', () => this.undo());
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
    window.addEventListener('keydown', (e) => {
      // An undo an answer's editor has taken (edit.js) is not the task's.
      if (e.defaultPrevented) return;
      if (svg.offsetParent === null || (e.target && e.target.closest && e.target.closest('input, textarea, select'))) return;
      if ((e.ctrlKey || e.metaKey) && e.key === 'z') {
        e.preventDefault();
        this.undo();
      } else if ((e.key === 'Delete' || e.key === 'Backspace') && this.editing && this.selected >= 0) {
        e.preventDefault();
        this.deleteSelected();
      }
    });
    this.redraw();
  }

  setDrawing(on) {
    this.drawing = on;
    if (on && this.editing) this.setEditing(false);
    this.drawButton.setAttribute('aria-pressed', on ? 'true' : 'false');
    this.plot.svg.classList.toggle('drawing', on);
    this.drawTask();
    if (on) this.onChange('draw');
  }

  setEditing(on) {
    this.editing = on;
    if (on && this.drawing) this.setDrawing(false);
    if (!on) this.select(-1);
    this.editButton.setAttribute('aria-pressed', on ? 'true' : 'false');
    this.plot.svg.classList.toggle('editing', on);
    this.drawTask();
  }

  /** `p` on the grid when Snap is on. */
  snap(p) {
    if (!this.snapBox.checked) return [p[0], p[1]];
    const step = this.plot.gridStep();
    return [Math.round(p[0] / step) * step, Math.round(p[1] / step) * step];
  }

  /** Keeps the task as it is for Undo, before a change. */
  remember() {
    this.history.push(this.points.map((p) => [p[0], p[1]]));
    if (this.history.length > UNDO_DEPTH) this.history.shift();
    this.undoButton.disabled = false;
  }

  undo() {
    const previous = this.history.pop();
    this.undoButton.disabled = this.history.length === 0;
    if (!previous) return;
    this.select(-1);
    this.setPoints(previous, { fit: false, remember: false });
  }

  /** The index of the task point within NEAR_PX of the event, or -1. */
  pointAt(e) {
    const ctm = this.plot.svg.getScreenCTM();
    const scale = ctm ? ctm.a : 1;
    const w = this.plot.eventWorld(e);
    let best = -1, bestD = NEAR_PX / scale / this.plot.scale;
    this.points.forEach((p, i) => {
      const d = Math.hypot(p[0] - w[0], p[1] - w[1]);
      if (d <= bestD) { best = i; bestD = d; }
    });
    return best;
  }

  select(i) {
    this.selected = i;
    this.deleteButton.disabled = i < 0;
    this.drawTask();
  }

  deleteSelected() {
    const i = this.selected;
    if (i < 0 || i >= this.points.length) return;
    this.remember();
    this.points.splice(i, 1);
    this.select(-1);
    this.updateCount();
    this.onChange('points');
  }

  /** Inserts `w` (snapped) on the segment of the task nearest to it; its index. */
  insertAt(w) {
    const p = this.snap(w);
    let at = this.points.length;
    if (this.points.length > 1) {
      let best = Infinity;
      for (let i = 0; i + 1 < this.points.length; i++) {
        const { d } = nearestOnSegment(w, this.points[i], this.points[i + 1]);
        if (d < best) { best = d; at = i + 1; }
      }
    }
    this.remember();
    this.points.splice(at, 0, p);
    this.select(at);
    this.updateCount();
    this.onChange('points');
    return at;
  }

  listen(svg, cursor) {
    let stroke = null;
    let grab = null;
    let lastTap = null;
    svg.addEventListener('pointerdown', (e) => {
      if (e.button !== 0) return;
      if (this.editing) {
        e.preventDefault();
        svg.setPointerCapture(e.pointerId);
        const i = this.pointAt(e);
        grab = { index: i, x: e.clientX, y: e.clientY, moved: false, world: this.plot.eventWorld(e), center: [this.plot.cx, this.plot.cy] };
        return;
      }
      if (!this.drawing) return;
      e.preventDefault();
      svg.setPointerCapture(e.pointerId);
      stroke = { x: e.clientX, y: e.clientY, dragging: false, last: null, remembered: false };
    });
    svg.addEventListener('pointermove', (e) => {
      const w = this.plot.eventWorld(e);
      if (cursor) cursor.textContent = `${num(w[0], 4)}, ${num(w[1], 4)}`;
      if (grab) {
        if (!grab.moved && Math.hypot(e.clientX - grab.x, e.clientY - grab.y) > 3) {
          grab.moved = true;
          if (grab.index >= 0) this.remember();
        }
        if (!grab.moved) return;
        if (grab.index >= 0) {
          this.points[grab.index] = this.snap(w);
          this.selected = grab.index;
          this.drawTask();
        } else {
          // Pan: the world point pressed stays under the pointer.
          const ctm = svg.getScreenCTM();
          const k = (ctm ? ctm.a : 1) * this.plot.scale;
          this.plot.cx = grab.center[0] - (e.clientX - grab.x) / k;
          this.plot.cy = grab.center[1] + (e.clientY - grab.y) / k;
          this.redraw();
        }
        return;
      }
      if (!stroke) return;
      const moved = Math.hypot(e.clientX - stroke.x, e.clientY - stroke.y);
      if (!stroke.dragging && moved > 5) {
        stroke.dragging = true;
        const start = this.plot.eventWorld({ clientX: stroke.x, clientY: stroke.y });
        this.remember();
        stroke.remembered = true;
        this.add(start);
        stroke.last = [stroke.x, stroke.y];
      }
      if (stroke.dragging && Math.hypot(e.clientX - stroke.last[0], e.clientY - stroke.last[1]) >= 6) {
        this.add(w);
        stroke.last = [e.clientX, e.clientY];
      }
    });
    const end = (e) => {
      if (grab) {
        const g = grab;
        grab = null;
        if (g.index >= 0 && g.moved) {
          this.select(g.index);
          this.onChange('points');
        } else if (!g.moved && e.type === 'pointerup') {
          // A second click within 450 ms and 6 px is a double click: it inserts a point.
          const now = performance.now();
          const tap = lastTap;
          lastTap = { t: now, x: e.clientX, y: e.clientY };
          if (tap && now - tap.t < 450 && Math.hypot(e.clientX - tap.x, e.clientY - tap.y) < 6) {
            lastTap = null;
            this.insertAt(this.plot.eventWorld(e));
          } else this.select(g.index);
        }
        return;
      }
      if (!stroke) return;
      if (!stroke.dragging && e.type === 'pointerup') {
        this.remember();
        this.add(this.plot.eventWorld(e));
      }
      stroke = null;
      this.onChange('points');
    };
    svg.addEventListener('pointerup', end);
    svg.addEventListener('pointercancel', end);
    svg.addEventListener('pointerleave', () => { if (cursor) cursor.textContent = ''; });
  }

  add(p) {
    this.points.push(this.snap(p));
    this.drawTask();
    this.updateCount();
  }

  setPoints(points, { fit = true, remember = true } = {}) {
    if (remember && (this.points.length || points.length)) this.remember();
    this.points = points.map((p) => [p[0], p[1]]);
    this.selected = -1;
    this.deleteButton.disabled = true;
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
    this.points.forEach((p, i) => {
      const on = i === this.selected;
      s('circle', {
        cx: this.plot.X(p[0]), cy: this.plot.Y(p[1]), r: on ? r + 2.4 : r, 'data-index': i,
        class: on ? 'selected' : null, 'data-x': p[0], 'data-y': p[1],
      }, g);
    });
  }
}

/**
 * Poses typed by hand on the motion page: one pose a line, `x, y, angle` with the angle in
 * degrees (commas, spaces or semicolons between). `use(text)` gets them as the CSV text the
 * engine's task reader reads (a `theta_deg` column), so the page parses nothing itself.
 */
export function poseEntry(container, use) {
  const area = h('textarea', { id: 'motion-hand-poses', rows: 5, class: 'mono', placeholder: '0, 0, 0\n1, 0.5, 15\n2, 0.8, 30', 'aria-label': 'Poses x, y, angle in degrees' });
  const button = h('button', { id: 'motion-hand-use' }, 'Use these poses');
  button.addEventListener('click', () => {
    const lines = area.value.split('\n').map((l) => l.trim()).filter((l) => l && !l.startsWith('#'));
    if (!lines.length) return showError('Type one pose a line: x, y, angle in degrees.');
    use(`x,y,theta_deg\n${lines.map((l) => l.split(/[\s,;]+/).join(',')).join('\n')}\n`);
  });
  container.append(h('label', {}, 'Poses by hand (x, y, angle in degrees; one a line)', area), h('div', { class: 'row' }, button));
}
