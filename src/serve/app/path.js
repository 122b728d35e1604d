// The Path page: a path a point must trace → ranked mechanisms, drawn and animated.

import { $, h, clear, num, pct, showError, clearMessage, closureOption, numberValue, pool, Requests, isDropped } from './util.js';
import { TaskEditor, readTask, readFile, fetchExample, fillExamples, PATH_EXAMPLES } from './task.js';
import { MechanismView, linkageFramesOf, loopsText } from './mech.js';
import { LinkageEditor } from './edit.js';
import { framesOf, transmissionText, showDims, wireDownloads } from './design.js';
import { AnalysisView, analysable, fourBarCrank, tracedPoint } from './analysis.js';
import { boundsOptions, activeText, buildBounds } from './bounds.js';

/** Shows `query.closed` / `closure_detected` in a badge. */
export function closureBadge(badge, closed, detected) {
  badge.hidden = false;
  badge.textContent = `${closed ? 'closed' : 'open'} (${detected ? 'detected' : 'as set'})`;
  badge.dataset.closed = String(closed);
  badge.dataset.detected = String(detected);
}

export function initPath(app) {
  buildBounds('path');
  const state = { answer: null, selected: -1, doc: null, frames: null, stale: false, shows: 0 };
  const table = $('#path-results tbody');
  // The page's task: a new file, example, drawing or query drops the answers still on their way.
  const requests = new Requests($('#path-progress'));

  const editor = new TaskEditor({
    svg: $('#path-canvas'), drawButton: $('#path-draw'), clearButton: $('#path-clear'),
    fitButton: $('#path-fit'), count: $('#path-count'), cursor: $('#path-cursor'),
    onChange: (kind) => {
      if (kind === 'draw') view.hide();
      if (kind === 'points') {
        state.example = null;
        invalidate();
      }
    },
  });
  const view = new MechanismView({
    editor, controls: $('#path-mech-controls'), button: $('#play'), slider: $('#input-slider'),
    label: $('#input-label'),
  });
  const edit = new LinkageEditor({ view, panel: $('#path-edit'), task: () => editor.points, prefix: 'path-' });
  const downloads = wireDownloads({
    json: $('#download-json'), svg: $('#download-svg'), csv: $('#download-csv'), dxf: $('#download-dxf'),
  }, () => ({ doc: state.doc, plot: editor.plot, points: editor.points }));
  edit.onChange = (e) => downloads.edited(e);
  app.pathTask = () => editor.points;
  const analysis = new AnalysisView({
    panel: $('#path-analysis'), prefix: 'path-', plot: editor.plot, requests,
    crankAt: (i) => fourBarCrank(state.frames, i), pointAt: (i) => tracedPoint(state.frames, i),
    task: () => editor.points,
  });
  analysis.follow(view.player);
  analysis.redrawWith(editor);

  function invalidate() {
    requests.newTask();
    state.shows += 1;
    if (!state.answer) return;
    state.answer = null;
    state.doc = null;
    view.hide();
    analysis.hide();
    edit.detach();
    delete $('#path-results').dataset.points;
    $('#path-details').hidden = true;
    $('#path-closure-info').hidden = true;
    $('#path-summary').textContent = '';
    clear(table).append(h('tr', { class: 'empty' }, h('td', { colspan: 8 }, 'The task changed: press Find mechanisms.')));
  }

  async function run() {
    if (editor.points.length < 3) return showError('Give at least a few points: click on the canvas, or load a file or an example.');
    const k = Math.round(numberValue($('#path-k'), 5));
    let bounds;
    try { bounds = boundsOptions('path'); } catch (e) { return showError(e.message); }
    const options = { ...closureOption($('#path-closure')), descriptor: $('#path-descriptor').value, k, ...bounds };
    requests.newTask();
    const n = editor.points.length;
    const answer = await requests.call('/api/query/path', { points: editor.points, options }, {
      what: `querying the library for ${n.toLocaleString('en')} points`,
    });
    if (!answer) return;
    clearMessage();
    state.answer = answer;
    editor.setDrawing(false);
    render(answer);
    if (answer.results.length) await select(0);
    pool(answer.results, 4, async (r, i) => {
      const frames = await framesOf(r.mechanism, { quiet: true });
      const cell = table.querySelector(`tr[data-index="${i}"] td.transmission`);
      if (cell && state.answer === answer) cell.textContent = frames ? transmissionText(frames) : 'does not move';
    });
  }

  function render(answer) {
    const q = answer.query;
    $('#path-results').dataset.points = q.points;
    closureBadge($('#path-closure-info'), q.closed, q.closure_detected);
    $('#path-summary').textContent = `${answer.results.length} of ${answer.library.entries.toLocaleString('en')} entries · ${answer.descriptor} · ${num(answer.elapsed_ms, 3)} ms`;
    clear(table);
    if (!answer.results.length) table.append(h('tr', { class: 'empty' }, h('td', { colspan: 8 }, 'No mechanism found.')));
    answer.results.forEach((r, i) => {
      const m = r.mechanism;
      const tr = h('tr', { 'data-rank': r.rank, 'data-index': i, 'data-family': r.family, 'data-fit': r.fit_error, tabindex: 0 },
        h('td', {}, r.rank), h('td', {}, m.type), h('td', {}, r.family), h('td', { class: 'fit' }, pct(r.fit_error)),
        h('td', {}, num(r.shape_error, 3)), h('td', {}, m.grashof || '—'), h('td', { class: 'transmission' }, m.type === 'four-bar' ? '…' : '—'),
        h('td', { class: 'active-bounds' }, activeText(r.design)));
      tr.addEventListener('click', () => select(i));
      tr.addEventListener('keydown', (e) => { if (e.key === 'Enter') select(i); });
      table.append(tr);
    });
  }

  async function select(i) {
    const r = state.answer && state.answer.results[i];
    if (!r) return;
    state.selected = i;
    for (const tr of table.querySelectorAll('tr')) tr.classList.toggle('selected', tr.dataset.index === String(i));
    const cognates = $('#cognates');
    clear(cognates);
    const docs = [r.mechanism, ...(r.cognates || [])];
    if (docs.length > 1) {
      docs.forEach((doc, c) => {
        const b = h('button', { id: `cognate-${c}`, 'data-cognate': c }, c === 0 ? 'mechanism' : `cognate ${c}`);
        b.addEventListener('click', () => showDoc(r, doc, c));
        cognates.append(b);
      });
    }
    await showDoc(r, r.mechanism, 0);
  }

  async function showDoc(r, doc, c) {
    // Only the newest choice is drawn: the frames of an answer or cognate chosen before it,
    // answered later, are dropped (a cached answer and a new request resolve in any order).
    const shown = ++state.shows;
    state.doc = doc;
    state.cognate = c;
    const cognates = $('#cognates');
    delete cognates.dataset.shown;
    for (const b of cognates.children) b.classList.toggle('active', b.dataset.cognate === String(c));
    // A revolute answer is drawn, animated and edited from its general linkage form.
    const frames = doc.linkage ? await linkageFramesOf(doc.linkage, editor.points) : await framesOf(doc);
    if (shown !== state.shows) return;
    state.frames = frames;
    if (!frames) {
      view.hide();
      analysis.hide();
      edit.detach();
      return;
    }
    view.show(doc, frames);
    // Which of the answer's mechanisms the drawing now shows.
    cognates.dataset.shown = String(c);
    if (!analysable(doc)) analysis.hide();
    if (frames.linkage) edit.attach(doc, frames);
    else edit.detach();
    $('#path-details').hidden = false;
    $('#path-selected-name').textContent = `rank ${r.rank} · ${r.family}${c ? ` · cognate ${c}` : ''}`;
    showDims($('#path-dims'), doc, [
      ['fit error', pct(r.fit_error)], ['shape error', num(r.shape_error)],
      ['transmission angle', frames.linkage ? loopsText(frames) : transmissionText(frames)], ['library entry', r.library_entry],
    ]);
    downloads.update(state.answer, doc, frames);
    if (analysable(doc)) await analysis.select(doc);
  }

  /** Reads a task file and answers it, unless the task changed (generation `g`) meanwhile. */
  async function load(text, name, g) {
    if (!requests.live(g)) return;
    let points;
    try {
      points = await readTask(text, name, 'path', requests);
    } catch (e) {
      if (!isDropped(e)) showError(`${name}: ${e.message}`);
      return;
    }
    editor.setPoints(points);
    await run();
  }

  async function loadExample(file) {
    const g = requests.newTask();
    try {
      await load(await fetchExample(file), file, g);
      if (requests.live(g)) state.example = file;
    } catch (err) {
      if (requests.live(g)) showError(err.message);
    }
  }

  fillExamples($('#path-example'), PATH_EXAMPLES);
  $('#path-example').addEventListener('change', (e) => e.target.value && loadExample(e.target.value));
  $('#path-file').addEventListener('change', async (e) => {
    const g = requests.newTask();
    try {
      const { name, text } = await readFile(e.target);
      await load(text, name, g);
    } catch (err) {
      if (requests.live(g)) showError(err.message);
    }
    e.target.value = '';
  });
  $('#path-run').addEventListener('click', run);

  // What a project keeps of this page (project.js).
  app.pages = app.pages || {};
  app.pages.path = {
    plot: editor.plot, player: view.player, analysis,
    task: () => (editor.points.length ? { points: editor.points, ...(state.example ? { example: state.example } : {}) } : null),
    answer: () => (state.answer && state.selected >= 0 ? { index: state.selected, cognate: state.cognate || 0 } : null),
    async restore(task, answer) {
      if (task.points) {
        editor.setPoints(task.points);
        await run();
        if (task.example) state.example = task.example;
      } else await loadExample(task.example);
      const r = answer && state.answer && state.answer.results[answer.index];
      if (!r) return;
      if (answer.index !== state.selected) await select(answer.index);
      const c = answer.cognate || 0;
      const docs = [r.mechanism, ...(r.cognates || [])];
      if (c > 0 && docs[c]) await showDoc(r, docs[c], c);
    },
  };
  return { editor, view, edit };
}
