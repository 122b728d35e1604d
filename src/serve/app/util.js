// Shared helpers: DOM building, number formatting, the API client and the message box.

export const $ = (sel, root = document) => root.querySelector(sel);
export const $$ = (sel, root = document) => Array.from(root.querySelectorAll(sel));

/** An HTML element: h('td', {class: 'x'}, 'text', child...). */
export function h(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  setAttrs(e, attrs);
  for (const c of children.flat()) {
    if (c === null || c === undefined || c === false) continue;
    e.append(c instanceof Node ? c : String(c));
  }
  return e;
}

function setAttrs(e, attrs) {
  for (const [k, v] of Object.entries(attrs || {})) {
    if (v === null || v === undefined || v === false) continue;
    if (k.startsWith('on') && typeof v === 'function') e.addEventListener(k.slice(2), v);
    else if (k === 'text') e.textContent = v;
    else e.setAttribute(k, v === true ? '' : String(v));
  }
}

const SVGNS = 'http://www.w3.org/2000/svg';

/** An SVG element appended to `parent` (if given). */
export function s(tag, attrs = {}, parent = null) {
  const e = document.createElementNS(SVGNS, tag);
  setAttrs(e, attrs);
  if (parent) parent.append(e);
  return e;
}

/** Removes every child of `e`. */
export function clear(e) {
  while (e.firstChild) e.removeChild(e.firstChild);
  return e;
}

/** A number in a short readable form. */
export function num(x, digits = 4) {
  if (x === null || x === undefined || Number.isNaN(x)) return '—';
  if (!Number.isFinite(x)) return x > 0 ? '∞' : '−∞';
  const a = Math.abs(x);
  if (a === 0) return '0';
  if (a < 1e-3 || a >= 1e6) return x.toExponential(Math.max(1, digits - 2)).replace(/-/g, '−');
  return Number(x.toPrecision(digits)).toString().replace(/-/g, '−');
}

/** A relative error as a percentage. */
export function pct(x) {
  if (x === null || x === undefined || !Number.isFinite(x)) return '—';
  const p = x * 100;
  if (p === 0) return '0 %';
  if (Math.abs(p) < 1e-3) return `${p.toExponential(1).replace(/-/g, '−')} %`;
  return `${Number(p.toPrecision(3))} %`.replace(/-/g, '−');
}

export const deg = (rad) => (rad * 180) / Math.PI;

export function pointText(p, digits = 4) {
  return p ? `(${num(p[0], digits)}, ${num(p[1], digits)})` : '—';
}

/** An error answered by the API (or the network). */
export class ApiError extends Error {
  constructor(message, status) {
    super(message);
    this.status = status;
  }
}

let pending = 0;

function setBusy(delta) {
  pending += delta;
  const b = $('#busy');
  if (b) b.hidden = pending <= 0;
}

/**
 * An answer that is not wanted any more: its task changed, a newer request took its place or
 * it was cancelled, so its fetch was aborted (the server stops its work). Never shown.
 */
export class Dropped extends Error {
  constructor(route) {
    super(`${route}: dropped`);
    this.route = route;
  }
}

export const isDropped = (e) => e instanceof Dropped;

/**
 * GET (no body) or POST `body` to `route`; the answer's JSON, or an ApiError (a Dropped if
 * `signal` aborted it).
 */
export async function api(route, body, signal) {
  setBusy(1);
  try {
    let response;
    try {
      response = await fetch(route, body === undefined ? { signal } : {
        method: 'POST',
        headers: { 'Content-Type': 'application/json' },
        body: JSON.stringify(body),
        signal,
      });
    } catch (e) {
      if (signal && signal.aborted) throw new Dropped(route);
      throw new ApiError(`cannot reach the server (${e.message})`, 0);
    }
    let doc;
    try {
      doc = await response.json();
    } catch (e) {
      if (signal && signal.aborted) throw new Dropped(route);
      throw new ApiError(`${route}: the server's answer is not JSON (status ${response.status})`, response.status);
    }
    if (!response.ok) {
      throw new ApiError(doc && doc.error ? doc.error : `status ${response.status}`, response.status);
    }
    return doc;
  } finally {
    setBusy(-1);
  }
}

/** Like `api`, but shows an error in the message box and answers null. */
export async function call(route, body) {
  try {
    return await api(route, body);
  } catch (e) {
    if (!isDropped(e)) showError(e.message, route);
    return null;
  }
}

/** How long a request runs before its view shows that it is working. */
const SHOW_AFTER_MS = 300;

/**
 * The requests of one view (a page of the app). The view's task has a generation, bumped by
 * `newTask()` whenever the task changes (a file, an example, a drawing, a new query): every
 * request carries the generation it was made in, and one whose generation is no longer
 * current is dropped — its fetch aborted, so the server can stop, and its answer never
 * rendered. A request in a `slot` (one body point inspected, one mechanism animated) also
 * drops the slot's earlier request of the same task.
 *
 * While a request has run longer than 300 ms, the view's progress line (`line`, with a
 * `.progress-text` and a `.cancel` button) says what is computed and for how long; Cancel
 * drops every request of the view and returns it to idle with the note "cancelled". The
 * line's `data-state` is `working` or `idle`, its `data-note` the note.
 */
export class Requests {
  constructor(line) {
    this.generation = 0;
    this.running = new Set();
    this.slots = new Map();
    this.line = line;
    this.timer = null;
    if (line) $('.cancel', line).addEventListener('click', () => this.cancel());
    this.show();
  }

  /** Starts a new task: drops every request of the old one; the new generation. */
  newTask() {
    this.generation += 1;
    this.note = null;
    for (const r of this.running) r.controller.abort();
    this.show();
    return this.generation;
  }

  /** Whether generation `g` is still the view's task. */
  live(g) {
    return g === this.generation;
  }

  /** Drops what the view is computing and says so. */
  cancel() {
    const working = this.running.size > 0;
    this.newTask();
    if (working) this.note = 'cancelled';
    this.show();
  }

  /** `api` for this view's current task: a Dropped when the answer is not wanted any more. */
  async api(route, body, { what = 'computing', slot = null } = {}) {
    const g = this.generation;
    let serial = 0;
    if (slot) {
      serial = (this.slots.get(slot) || 0) + 1;
      this.slots.set(slot, serial);
      for (const r of this.running) if (r.slot === slot) r.controller.abort();
    }
    const r = { controller: new AbortController(), what, slot, started: performance.now() };
    this.note = null;
    this.running.add(r);
    this.show();
    try {
      const doc = await api(route, body, r.controller.signal);
      if (!this.live(g) || (slot && this.slots.get(slot) !== serial)) throw new Dropped(route);
      return doc;
    } catch (e) {
      if (!isDropped(e) && !this.live(g)) throw new Dropped(route);
      throw e;
    } finally {
      this.running.delete(r);
      this.show();
    }
  }

  /** Like `api`, but shows a (real) error in the message box; null unless answered. */
  async call(route, body, options) {
    try {
      return await this.api(route, body, options);
    } catch (e) {
      if (!isDropped(e)) showError(e.message, route);
      return null;
    }
  }

  /** Updates the progress line: the oldest running request's work and time, or the note. */
  show() {
    const line = this.line;
    if (!line) return;
    const oldest = [...this.running].sort((a, b) => a.started - b.started)[0];
    const elapsed = oldest ? performance.now() - oldest.started : 0;
    const text = $('.progress-text', line);
    const cancel = $('.cancel', line);
    if (oldest && elapsed >= SHOW_AFTER_MS) {
      line.dataset.state = 'working';
      line.dataset.what = oldest.what;
      delete line.dataset.note;
      text.textContent = `${oldest.what}… ${(elapsed / 1000).toFixed(1)} s`;
      cancel.hidden = false;
      line.hidden = false;
    } else {
      line.dataset.state = 'idle';
      if (this.note) line.dataset.note = this.note;
      else delete line.dataset.note;
      delete line.dataset.what;
      text.textContent = this.note || '';
      cancel.hidden = true;
      line.hidden = !this.note;
    }
    if (oldest && !this.timer) this.timer = setInterval(() => this.show(), 100);
    if (!oldest && this.timer) {
      clearInterval(this.timer);
      this.timer = null;
    }
  }
}

export function showError(message, route) {
  const box = $('#message');
  $('#message-text').textContent = route ? `${route}: ${message}` : message;
  box.dataset.kind = 'error';
  box.hidden = false;
}

export function clearMessage() {
  $('#message').hidden = true;
}

/** Sets a download link to `text` (replacing the previous object URL). */
export function setDownload(link, text, type) {
  if (link.dataset.url) URL.revokeObjectURL(link.dataset.url);
  const url = URL.createObjectURL(new Blob([text], { type }));
  link.dataset.url = url;
  link.href = url;
  link.classList.remove('disabled');
}

export function disableDownload(link) {
  if (link.dataset.url) URL.revokeObjectURL(link.dataset.url);
  delete link.dataset.url;
  link.removeAttribute('href');
  link.classList.add('disabled');
}

/** Reads a number input, or `fallback` when empty. */
export function numberValue(input, fallback) {
  const v = input.value.trim();
  if (v === '') return fallback;
  const x = Number(v);
  return Number.isFinite(x) ? x : fallback;
}

/** `{closed: true}`, `{open: true}` or nothing, from an auto/closed/open select. */
export function closureOption(select) {
  if (select.value === 'closed') return { closed: true };
  if (select.value === 'open') return { open: true };
  return {};
}

/** Runs `f` over `items` at most `limit` at a time. */
export async function pool(items, limit, f) {
  let next = 0;
  const worker = async () => {
    while (next < items.length) {
      const i = next++;
      await f(items[i], i);
    }
  };
  await Promise.all(Array.from({ length: Math.min(limit, items.length) }, worker));
}
