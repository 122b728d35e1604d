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

/** GET (no body) or POST `body` to `route`; the answer's JSON, or an ApiError. */
export async function api(route, body) {
  setBusy(1);
  try {
    let response;
    try {
      response = await fetch(route, body === undefined ? {} : {
        method: 'POST',
        headers: { 'Content-Type': 'application/json' },
        body: JSON.stringify(body),
      });
    } catch (e) {
      throw new ApiError(`cannot reach the server (${e.message})`, 0);
    }
    let doc;
    try {
      doc = await response.json();
    } catch (e) {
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
    showError(e.message, route);
    return null;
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
