// Editing an answer's mechanism by hand: drag any fixed pivot, moving joint or the traced
// point (or type a joint's coordinates or a link's length); the engine re-simulates the
// edited linkage (/api/linkage/frames, one request in flight, the newest edit next) and the
// panel shows its fit to the task, Grashof class, every loop's transmission range and its
// verification. Undo/redo (buttons, Ctrl+Z / Ctrl+Shift+Z) and "refine from here"
// (/api/linkage/refine: the path query's refinement started at the edited four-bar).

import { h, clear, num, pct, api, isDropped } from './util.js';
import { jointName, loopsText, linkageFramesOf } from './mech.js';

const copy = (linkage) => JSON.parse(JSON.stringify(linkage));
const same = (a, b) => JSON.stringify(a) === JSON.stringify(b);

/** The edit panel of one page, driving that page's MechanismView. */
export class LinkageEditor {
  /**
   * `view`: the page's MechanismView; `panel`: the element the controls are built in;
   * `task()`: the page's task points; `prefix`: the page's element id prefix.
   */
  constructor({ view, panel, task, prefix = '' }) {
    this.view = view;
    this.plot = view.plot;
    this.panel = panel;
    this.task = task;
    this.prefix = prefix;
    this.linkage = null;
    this.doc = null;
    this.frames = null;
    this.undoStack = [];
    this.redoStack = [];
    this.inFlight = false;
    this.pending = null;
    this.drag = null;
    this.generation = 0;
    this.build();
    this.listen();
  }

  build() {
    const id = (name) => `${this.prefix}edit-${name}`;
    const button = (name, text, title, onClick) => {
      const b = h('button', { id: id(name), type: 'button', title }, text);
      b.addEventListener('click', onClick);
      return b;
    };
    this.undoButton = button('undo', 'Undo', 'Undo the last edit (Ctrl+Z)', () => this.undo());
    this.redoButton = button('redo', 'Redo', 'Redo (Ctrl+Shift+Z)', () => this.redo());
    this.refineButton = button('refine', 'Refine from here', 'Refine the edited four-bar on the task', () => this.refine());
    this.resetButton = button('reset', 'Back to the answer', 'Undoably return to the answer as found', () => this.reset());
    this.startButton = button('start', 'Edit this design', 'Draw it from its linkage and edit it', () => this.start());
    this.readout = h('dl', { id: id('readout'), class: 'dims' });
    this.status = h('p', { id: id('status'), class: 'hint' }, 'Drag a joint, a pivot or the traced point; or type a dimension below.');
    this.table = h('div', { id: id('dims'), class: 'edit-dims' });
    this.controls = h('div', {}, h('div', { class: 'row' }, this.undoButton, this.redoButton, this.refineButton, this.resetButton),
      this.readout, this.status, this.table);
    clear(this.panel).append(h('h4', {}, 'Edit the mechanism'), this.startButton, this.controls);
    this.panel.hidden = true;
  }

  /**
   * Offers to edit answer `doc`, drawn another way, by its `linkage`: a button that redraws
   * it from the linkage and starts editing.
   */
  offer(doc, linkage) {
    this.detach();
    this.offered = { doc, linkage };
    this.panel.hidden = false;
    this.startButton.hidden = false;
    this.controls.hidden = true;
  }

  async start() {
    if (!this.offered) return;
    const { doc, linkage } = this.offered;
    const g = this.generation;
    const frames = await linkageFramesOf(linkage, this.task());
    if (!frames || g !== this.generation) return;
    this.view.show(doc, frames, { fit: false });
    this.attach(doc, frames);
  }

  /** Starts editing the linkage `frames` (a /api/linkage/frames document) of answer `doc`. */
  attach(doc, frames) {
    this.offered = null;
    this.startButton.hidden = true;
    this.controls.hidden = false;
    this.generation += 1;
    this.doc = doc;
    this.frames = frames;
    this.linkage = copy(frames.linkage);
    this.original = copy(frames.linkage);
    this.undoStack = [];
    this.redoStack = [];
    this.pending = null;
    this.panel.hidden = false;
    this.panel.dataset.edits = '0';
    this.refineButton.disabled = frames.type !== 'four-bar';
    this.shown(frames, null);
  }

  detach() {
    this.generation += 1;
    this.offered = null;
    this.linkage = null;
    this.frames = null;
    this.panel.hidden = true;
    this.changed();
  }

  /**
   * The edited mechanism, or null while none is edited or it is the answer as found: its
   * frames document, the mechanism document the drawings are made of (its `linkage`) and
   * the JSON document the downloads give (library/guide/explorer.md "Editing an answer").
   */
  edited() {
    const f = this.frames;
    if (!this.linkage || !f || !this.original || same(f.linkage, this.original)) return null;
    const figure = (v) => (v === undefined ? null : v);
    return {
      frames: f,
      mechanism: { linkage: f.linkage },
      document: {
        edited: true,
        mechanism: { type: f.type, linkage: f.linkage },
        original: { type: f.type, linkage: this.original },
        fit_error: figure(f.fit_error),
        grashof: figure(f.grashof),
        transmission: figure(f.transmission),
        verification: figure(f.verification),
      },
    };
  }

  /** Tells `onChange` (the page's downloads) what is edited now. */
  changed() {
    if (this.onChange) this.onChange(this.edited());
  }

  listen() {
    const svg = this.plot.svg;
    svg.addEventListener('pointerdown', (e) => {
      if (!this.linkage || e.button !== 0 || svg.classList.contains('drawing')) return;
      const target = e.target.closest('[data-index], .coupler-point');
      if (!target || !target.closest('[data-layer="mech"]')) return;
      const index = target.classList.contains('coupler-point') ? this.linkage.point : Number(target.dataset.index);
      const frame = this.view.frames.frames[this.view.player.frame];
      if (!frame) return;
      e.preventDefault();
      e.stopPropagation();
      svg.setPointerCapture(e.pointerId);
      this.view.player.pause();
      // The configuration on screen becomes the reference the edit starts from.
      this.drag = { index, joints: frame.joints.map((p) => [p[0], p[1]]), before: copy(this.linkage), moved: false };
    });
    svg.addEventListener('pointermove', (e) => {
      if (!this.drag) return;
      const w = this.plot.eventWorld(e);
      const joints = this.drag.joints.map((p) => [p[0], p[1]]);
      joints[this.drag.index] = w;
      this.drag.moved = true;
      this.propose({ ...this.linkage, joints }, performance.now());
    });
    const end = () => {
      if (!this.drag) return;
      const { before, moved } = this.drag;
      this.drag = null;
      if (moved) this.settle(before);
    };
    svg.addEventListener('pointerup', end);
    svg.addEventListener('pointercancel', end);
    document.addEventListener('keydown', (e) => {
      if (!this.linkage || this.panel.offsetParent === null) return;
      if (!(e.ctrlKey || e.metaKey) || e.key.toLowerCase() !== 'z') return;
      if (e.target.closest && e.target.closest('input, textarea, select')) return;
      e.preventDefault();
      if (e.shiftKey) this.redo();
      else this.undo();
    });
  }

  /** Once the edits in flight are answered, records the edit made from `before`. */
  async settle(before) {
    const g = this.generation;
    while (this.inFlight || this.pending) await new Promise((r) => setTimeout(r, 5));
    if (g !== this.generation || same(before, this.linkage)) return;
    this.undoStack.push(before);
    this.redoStack = [];
    this.panel.dataset.edits = String(Number(this.panel.dataset.edits || 0) + 1);
    this.updateButtons();
  }

  /** Asks the engine for `linkage`'s frames: now if nothing is in flight, else next. */
  propose(linkage, started = performance.now()) {
    if (this.inFlight) {
      this.pending = { linkage, started };
      return;
    }
    this.send(linkage, started);
  }

  async send(linkage, started) {
    const g = this.generation;
    this.inFlight = true;
    this.panel.dataset.state = 'computing';
    try {
      const points = this.task();
      const body = { linkage, frames: 120 };
      if (points && points.length) body.points = points;
      const frames = await api('/api/linkage/frames', body);
      if (g !== this.generation) return;
      this.shown(frames, started);
    } catch (e) {
      if (g !== this.generation || isDropped(e)) return;
      this.panel.dataset.state = 'refused';
      this.status.textContent = `Not this: ${e.message}`;
    } finally {
      this.inFlight = false;
      const next = this.pending;
      this.pending = null;
      if (next && g === this.generation) this.send(next.linkage, next.started);
      else if (this.panel.dataset.state === 'computing') this.panel.dataset.state = 'idle';
    }
  }

  /**
   * Draws an answered linkage and its figures; `started` is when its edit was made (the
   * pointer move, the typed value), null for the answer as found. Each edit's time to its
   * new curve drawn is a performance measure `kinatlas-edit` (edit → the drawing's DOM
   * holds the new curve) and `kinatlas-edit-frame` (→ the next animation frame after it).
   */
  shown(frames, started) {
    this.frames = frames;
    this.linkage = copy(frames.linkage);
    if (started !== null) {
      // Frame 0 is the new reference: the configuration under the pointer.
      this.view.player.frame = 0;
      this.view.update(this.doc, frames);
      const drawn = performance.now();
      const ms = drawn - started;
      // A long session keeps the newest measures only.
      if (performance.getEntriesByName('kinatlas-edit').length >= 5000) performance.clearMeasures();
      performance.measure('kinatlas-edit', { start: started, end: drawn });
      requestAnimationFrame(() => performance.measure('kinatlas-edit-frame', { start: started, end: performance.now() }));
      this.status.textContent = `Re-simulated in ${ms.toFixed(1)} ms.`;
      this.panel.dataset.lastMs = ms.toFixed(2);
    }
    const p = this.panel.dataset;
    p.state = 'idle';
    p.fit = frames.fit_error === null || frames.fit_error === undefined ? '' : String(frames.fit_error);
    p.grashof = frames.grashof || '';
    p.verified = String(frames.verification.verified);
    p.linkage = JSON.stringify(frames.linkage);
    clear(this.readout);
    const rows = [
      ['fit error', pct(frames.fit_error)],
      ['Grashof', frames.grashof || '—'],
      ['transmission', loopsText(frames)],
      ['verification', frames.verification.verified
        ? `links hold (${num(frames.verification.link_length_error, 2)})${frames.verification.full_rotation ? ', crank turns fully' : ', crank rocks'}`
        : `links drift by ${num(frames.verification.link_length_error, 3)}`],
    ];
    for (const [k, v] of rows) {
      this.readout.append(h('dt', {}, k), h('dd', { 'data-figure': k.split(' ')[0] }, v));
    }
    this.drawDims();
    this.updateButtons();
    this.changed();
  }

  updateButtons() {
    this.undoButton.disabled = !this.undoStack.length;
    this.redoButton.disabled = !this.redoStack.length;
  }

  /** Moves to `linkage` as an edit of its own (undoable), or without recording it. */
  async go(linkage, { record = true } = {}) {
    const before = copy(this.linkage);
    this.view.player.pause();
    this.propose(linkage);
    if (record) await this.settle(before);
  }

  async undo() {
    if (!this.undoStack.length) return;
    const to = this.undoStack.pop();
    this.redoStack.push(copy(this.linkage));
    this.updateButtons();
    await this.go(to, { record: false });
  }

  async redo() {
    if (!this.redoStack.length) return;
    const to = this.redoStack.pop();
    this.undoStack.push(copy(this.linkage));
    this.updateButtons();
    await this.go(to, { record: false });
  }

  reset() {
    if (this.original && !same(this.original, this.linkage)) this.go(copy(this.original));
  }

  /** The path query's refinement started at the edited four-bar; undoable. */
  async refine() {
    const points = this.task();
    if (!this.linkage || !points || !points.length) return;
    const g = this.generation;
    this.refineButton.disabled = true;
    this.status.textContent = 'Refining…';
    try {
      const answer = await api('/api/linkage/refine', { linkage: this.linkage, points });
      if (g !== this.generation) return;
      this.panel.dataset.refined = String(answer.fit_error);
      this.panel.dataset.refineStart = String(answer.start_fit_error);
      await this.go(answer.linkage);
      this.status.textContent = answer.improved
        ? `Refined: fit ${pct(answer.start_fit_error)} → ${pct(answer.fit_error)}.`
        : `Already at a local best (fit ${pct(answer.fit_error)}).`;
    } catch (e) {
      if (g === this.generation && !isDropped(e)) this.status.textContent = `Cannot refine: ${e.message}`;
    } finally {
      if (g === this.generation) this.refineButton.disabled = !this.frames || this.frames.type !== 'four-bar';
    }
  }

  /** The joints' coordinates and the links' lengths, each an input that edits. */
  drawDims() {
    const l = this.linkage;
    const active = document.activeElement;
    if (active && this.table.contains(active)) return;
    const input = (value, onChange, attrs) => {
      const e = h('input', { type: 'number', step: 'any', value: Number(value.toPrecision(8)), ...attrs });
      e.addEventListener('change', () => {
        const v = Number(e.value);
        if (Number.isFinite(v)) onChange(v);
      });
      return e;
    };
    const joints = h('table', { class: 'edit-joints' }, h('tr', {}, h('th', {}, 'joint'), h('th', {}, 'x'), h('th', {}, 'y')));
    l.joints.forEach((p, i) => {
      const name = i === l.point ? `${jointName(this.frames, i)} (traced)` : `${jointName(this.frames, i)}${l.fixed.includes(i) ? ' (fixed)' : ''}`;
      const set = (axis) => (v) => {
        const joints = l.joints.map((q) => [q[0], q[1]]);
        joints[i][axis] = v;
        this.go({ ...l, joints });
      };
      joints.append(h('tr', {}, h('td', {}, name),
        h('td', {}, input(p[0], set(0), { 'data-joint': i, 'data-axis': 'x' })),
        h('td', {}, input(p[1], set(1), { 'data-joint': i, 'data-axis': 'y' }))));
    });
    const links = h('table', { class: 'edit-links' }, h('tr', {}, h('th', {}, 'link'), h('th', {}, 'length')));
    for (const [a, b] of this.frames.links) {
      const [pa, pb] = [l.joints[a], l.joints[b]];
      const length = Math.hypot(pb[0] - pa[0], pb[1] - pa[1]);
      // The later-placed joint moves along the link.
      const set = (v) => {
        if (!(v > 0)) return;
        const joints = l.joints.map((q) => [q[0], q[1]]);
        const k = v / length;
        joints[b] = [pa[0] + (pb[0] - pa[0]) * k, pa[1] + (pb[1] - pa[1]) * k];
        this.go({ ...l, joints });
      };
      links.append(h('tr', {}, h('td', {}, `${jointName(this.frames, a)}–${jointName(this.frames, b)}`),
        h('td', {}, input(length, set, { 'data-link': `${a}-${b}` }))));
    }
    clear(this.table).append(joints, links);
  }
}
