// Keeping the work: a project file (the page, its task, its options, the chosen answer, the
// analysis inputs and whatever else a module keeps) saved and loaded as one JSON document; a
// link that restores the same view; the drawing exported as PNG and as an animated SVG.
// The format is a contract: library/guide/explorer.md "Keeping the work".
//
// Each page registers itself in `app.pages[name]`: its `plot` and `player`, `animated()`,
// `task()`, `answer()` and `restore(task, answer)` (which loads the task, asks the engine
// and selects the answer). Other modules may keep state of their own in the project by
// pushing `{name, save(), restore(value)}` onto `app.keepers`.

import { $, showError, clearMessage, setDownload, s } from './util.js';
import { readFile } from './task.js';

export const FORMAT = 'kinatlas-project';
export const VERSION = 1;
const PAGES = ['path', 'motion', 'synthesis'];
/** The longest task, as JSON, a link carries inline; a longer one goes by its example's name. */
export const MAX_LINK_TASK = 8000;

/** The current page's name (the tab shown). */
const currentPage = () => document.body.dataset.page;

/** The option fields of a page's side panel by id: a checkbox's state, any other's value. */
function fields(page) {
  const o = {};
  for (const e of document.querySelectorAll(`#page-${page} .side input[id], #page-${page} .side select[id]`)) {
    if (e.type === 'file' || e.id.endsWith('-example')) continue;
    o[e.id] = e.type === 'checkbox' ? e.checked : e.value;
  }
  return o;
}

function setFields(page, o, where) {
  for (const [id, v] of Object.entries(o || {})) {
    const e = document.getElementById(id);
    if (!e || !e.closest(`#page-${page} .side`)) throw new Error(`${where}: options: no field "${id}" on the ${page} page`);
    if (e.type === 'checkbox') e.checked = Boolean(v);
    else e.value = String(v);
  }
}

/** The project document of the page shown. */
export function project(app) {
  const page = currentPage();
  const p = app.pages[page];
  if (!p) throw new Error(`the ${page} page keeps no project`);
  const task = p.task();
  if (!task) throw new Error(`the ${page} page has no task yet`);
  const doc = { format: FORMAT, version: VERSION, page, task, options: fields(page), answer: p.answer() };
  if (p.analysis && p.analysis.mechanism) doc.analysis = p.analysis.settings();
  const extras = {};
  for (const k of app.keepers || []) {
    const v = k.save(page);
    if (v !== undefined && v !== null) extras[k.name] = v;
  }
  if (Object.keys(extras).length) doc.extras = extras;
  return doc;
}

/** Checks a project document read from `where`; the message names what is wrong. */
function check(doc, where) {
  if (!doc || typeof doc !== 'object' || doc.format !== FORMAT) throw new Error(`${where}: not a kinatlas project (no "format": "${FORMAT}")`);
  if (doc.version !== VERSION) throw new Error(`${where}: project version ${doc.version}, this page reads version ${VERSION}`);
  if (!PAGES.includes(doc.page)) throw new Error(`${where}: page "${doc.page}" is not one of ${PAGES.join(', ')}`);
  const t = doc.task;
  const rows = t && (doc.page === 'motion' ? t.poses : t.points);
  if (!t || (!Array.isArray(rows) && typeof t.example !== 'string')) {
    throw new Error(`${where}: task: needs ${doc.page === 'motion' ? '"poses"' : '"points"'} or an "example"`);
  }
  if (rows) {
    const width = doc.page === 'motion' ? 3 : 2;
    rows.forEach((r, i) => {
      if (!Array.isArray(r) || r.length !== width || !r.every(Number.isFinite)) {
        throw new Error(`${where}: task row ${i + 1}: needs ${width} finite numbers`);
      }
    });
  }
}

/** Restores the view a project document describes; `where` names it in errors. */
export async function restore(app, doc, where) {
  check(doc, where);
  const p = app.pages[doc.page];
  location.hash = doc.page;
  setFields(doc.page, doc.options, where);
  if (p.analysis) p.analysis.setSettings(doc.analysis || {});
  await p.restore(doc.task, doc.answer || null);
  for (const k of app.keepers || []) {
    if (doc.extras && doc.extras[k.name] !== undefined) await k.restore(doc.extras[k.name], doc.page);
  }
}

const toBase64Url = (text) => btoa(String.fromCharCode(...new TextEncoder().encode(text)))
  .replace(/\+/g, '-').replace(/\//g, '_').replace(/=+$/, '');

function fromBase64Url(text) {
  const b = atob(text.replace(/-/g, '+').replace(/_/g, '/'));
  return new TextDecoder().decode(Uint8Array.from(b, (c) => c.charCodeAt(0)));
}

/**
 * The link restoring the project `doc`: `?view=` and the document as base64url JSON, the
 * page in the hash. A task longer than MAX_LINK_TASK goes by its example's name.
 */
export function link(doc) {
  const d = { ...doc, task: { ...doc.task } };
  const rows = d.task.points || d.task.poses;
  if (JSON.stringify(rows || []).length > MAX_LINK_TASK) {
    if (!d.task.example) throw new Error(`the task (${rows.length} rows) is too long for a link and is no example: save a project file instead`);
    delete d.task.points;
    delete d.task.poses;
  }
  const text = toBase64Url(JSON.stringify(d));
  return `${location.origin}${location.pathname}?view=${text}#${d.page}`;
}

/** The PNG of an SVG document (twice its size): a Blob. */
export function svgToPng(svgText, width, height, scale = 2) {
  return new Promise((resolve, reject) => {
    const url = URL.createObjectURL(new Blob([svgText], { type: 'image/svg+xml' }));
    const img = new Image();
    img.onload = () => {
      const canvas = document.createElement('canvas');
      canvas.width = width * scale;
      canvas.height = height * scale;
      const ctx = canvas.getContext('2d');
      ctx.fillStyle = '#fff';
      ctx.fillRect(0, 0, canvas.width, canvas.height);
      ctx.drawImage(img, 0, 0, canvas.width, canvas.height);
      URL.revokeObjectURL(url);
      canvas.toBlob((b) => (b ? resolve(b) : reject(new Error('the drawing does not convert to PNG'))), 'image/png');
    };
    img.onerror = () => {
      URL.revokeObjectURL(url);
      reject(new Error('the drawing does not load as an image'));
    };
    img.src = url;
  });
}

/**
 * The page's drawing as a standalone SVG that animates when opened: the mechanism layer of
 * every frame, each shown in turn for one frame's time by SMIL (`<animate>` of its
 * visibility, discrete), looping over the player's period.
 */
export function animatedSvg(plot, player) {
  const n = player.n;
  if (n < 2) throw new Error('no mechanism is animated on this page');
  const shown = player.frame;
  const frames = [];
  const live = plot.layer('mech');
  for (let i = 0; i < n; i++) {
    player.onFrame(i);
    frames.push(Array.from(live.childNodes, (c) => c.cloneNode(true)));
  }
  player.onFrame(shown);
  const text = plot.serialize();
  const doc = new DOMParser().parseFromString(text, 'image/svg+xml');
  const svg = doc.documentElement;
  const mech = svg.querySelector('[data-layer="mech"]');
  while (mech.firstChild) mech.removeChild(mech.firstChild);
  const dur = `${(player.period / 1000).toFixed(3)}s`;
  const t = (k) => (k / n).toFixed(6);
  frames.forEach((nodes, i) => {
    const g = s('g', { class: 'frame', 'data-frame': i, visibility: i === 0 ? 'visible' : 'hidden' });
    for (const c of nodes) {
      // Each frame's copy of an element gets an id of its own.
      for (const e of [c, ...(c.querySelectorAll ? c.querySelectorAll('[id]') : [])]) if (e.id) e.id = `${e.id}-${i}`;
      g.append(doc.importNode(c, true));
    }
    const values = i === 0 ? 'visible;hidden' : i === n - 1 ? 'hidden;visible' : 'hidden;visible;hidden';
    const keyTimes = i === 0 ? `0;${t(1)}` : i === n - 1 ? `0;${t(n - 1)}` : `0;${t(i)};${t(i + 1)}`;
    s('animate', { attributeName: 'visibility', values, keyTimes, dur, calcMode: 'discrete', repeatCount: 'indefinite' }, g);
    mech.append(doc.importNode(g, true));
  });
  return new XMLSerializer().serializeToString(doc);
}

/**
 * A download link whose content is made when the user reaches for it (`make`, maybe async,
 * answers a Blob): on focus, mouse down or click; a click before it is ready waits for it.
 * `data-ready` says the link holds the current content.
 */
function lazyDownload(a, make) {
  let making = null;
  const build = async () => {
    await null;
    try {
      const blob = await make();
      if (a.dataset.url) URL.revokeObjectURL(a.dataset.url);
      a.dataset.url = URL.createObjectURL(blob);
      a.href = a.dataset.url;
      a.dataset.ready = 'true';
      return true;
    } catch (e) {
      showError(e.message);
      return false;
    }
  };
  const prepare = () => {
    if (!making) {
      delete a.dataset.ready;
      making = build().finally(() => { making = null; });
    }
    return making;
  };
  a.addEventListener('focus', prepare);
  a.addEventListener('mousedown', prepare);
  a.addEventListener('click', async (e) => {
    if (a.dataset.ready && !making) {
      // Shown content: hand it over, then let the next reach remake it.
      setTimeout(() => { delete a.dataset.ready; }, 0);
      return;
    }
    e.preventDefault();
    if (await prepare()) a.click();
  });
}

export function initProject(app) {
  app.pages = app.pages || {};
  app.keepers = app.keepers || [];
  const page = () => {
    const p = app.pages[currentPage()];
    if (!p) throw new Error(`the ${currentPage()} page has no drawing to export`);
    return p;
  };
  lazyDownload($('#project-save'), () => new Blob([JSON.stringify(project(app), null, 1)], { type: 'application/json' }));
  lazyDownload($('#export-png'), () => {
    const p = page();
    return svgToPng(p.plot.serialize(), p.plot.W, p.plot.H);
  });
  lazyDownload($('#export-svg'), () => {
    const p = page();
    return new Blob([animatedSvg(p.plot, p.player)], { type: 'image/svg+xml' });
  });
  $('#project-file').addEventListener('change', async (e) => {
    let name = 'the project file';
    try {
      const file = await readFile(e.target);
      name = file.name;
      let doc;
      try {
        doc = JSON.parse(file.text);
      } catch (err) {
        throw new Error(`${name}: not JSON (${err.message})`);
      }
      clearMessage();
      await restore(app, doc, name);
      document.body.dataset.restored = name;
    } catch (err) {
      showError(err.message);
    }
    e.target.value = '';
  });
  $('#project-link').addEventListener('click', () => {
    try {
      const url = link(project(app));
      history.replaceState(null, '', url);
      const out = $('#project-url');
      out.value = url;
      out.hidden = false;
      out.select();
      if (navigator.clipboard) navigator.clipboard.writeText(url).catch(() => {});
    } catch (err) {
      showError(err.message);
    }
  });
}

/** Restores the view the page's link carries (`?view=`), if it carries one. */
export async function restoreFromLink(app) {
  const text = new URLSearchParams(location.search).get('view');
  if (!text) return;
  try {
    let doc;
    try {
      doc = JSON.parse(fromBase64Url(text));
    } catch (err) {
      throw new Error(`the link's view is not a base64url JSON project (${err.message})`);
    }
    await restore(app, doc, "the link's view");
    document.body.dataset.restored = 'link';
  } catch (err) {
    showError(err.message);
  }
}
