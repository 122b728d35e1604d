// The kinatlas app: page tabs, the served library's summary, and the four pages. Every
// number shown comes from the engine's JSON API; the page draws documents and sends tasks.

import { $, $$, h, call, clearMessage } from './util.js';
import { initPath } from './path.js';
import { initMotion } from './motion.js';
import { initSynth } from './synth.js';
import { initLibrary, showLibrary } from './library.js';
import { initProject, restoreFromLink } from './project.js';

const PAGES = ['path', 'motion', 'synthesis', 'library'];

function showPage(name) {
  const page = PAGES.includes(name) ? name : 'path';
  for (const p of $$('.page')) p.hidden = p.dataset.page !== page;
  for (const t of $$('.tab')) {
    const on = t.dataset.page === page;
    t.classList.toggle('active', on);
    t.setAttribute('aria-selected', on ? 'true' : 'false');
  }
  document.body.dataset.page = page;
}

async function main() {
  const app = {};
  for (const t of $$('.tab')) t.addEventListener('click', () => { location.hash = t.dataset.page; });
  window.addEventListener('hashchange', () => showPage(location.hash.slice(1)));
  $('#message-close').addEventListener('click', clearMessage);
  showPage(location.hash.slice(1));
  initProject(app);
  initPath(app);
  initMotion(app);
  initSynth(app);
  initLibrary(app);
  const info = await call('/api/library');
  if (!info) return;
  const preset = (info.preset && info.preset.name) || 'library';
  $('#library-status').textContent = `${preset} · ${info.entries.toLocaleString('en')} entries`;
  $('#library-status').dataset.entries = info.entries;
  for (const select of $$('.descriptor-select')) {
    for (const d of info.descriptors) select.append(h('option', { value: d.name }, d.name));
  }
  showLibrary(info);
  document.body.dataset.ready = 'true';
  await restoreFromLink(app);
}

main();
