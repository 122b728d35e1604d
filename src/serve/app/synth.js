// The Synthesis page: chapter 6's four-bar synthesis by Fourier coefficients, its designs
// ranked by structural error, the selected one drawn and animated.

import { $, h, clear, num, pct, deg, showError, clearMessage, closureOption, numberValue, Requests, isDropped } from './util.js';
import { TaskEditor, readTask, readFile, fetchExample, fillExamples, PATH_EXAMPLES } from './task.js';
import { MechanismView } from './mech.js';
import { LinkageEditor } from './edit.js';
import { framesOf, transmissionText, showDims, wireDownloads } from './design.js';
import { closureBadge } from './path.js';
import { AnalysisView, fourBarCrank, tracedPoint } from './analysis.js';

const FULL_ROTATION = ['crank-rocker', 'double-crank'];

/**
 * The circuits a synthesized four-bar may run on, most likely first. A design names its
 * assembly branch and input range rather than a circuit: a fully rotating crank has one
 * circuit per branch (plus first); a rocking crank one per interval of input angles, the
 * positive one first.
 */
function circuitsOf(r) {
  if (FULL_ROTATION.includes(r.mechanism.grashof)) return r.branch === 'minus' ? [1, 0] : [0, 1];
  const mid = r.input_angle.start + r.input_angle.range / 2;
  const wrapped = Math.atan2(Math.sin(mid), Math.cos(mid));
  return wrapped >= 0 ? [0, 1] : [1, 0];
}

/** An angle in [0, 2π). */
function wrapAngle(a) {
  const t = ((a % (2 * Math.PI)) + 2 * Math.PI) % (2 * Math.PI);
  return t > 2 * Math.PI - 1e-6 ? 0 : t;
}

/** The design's four-bar as a mechanism document on its circuit, and its frames. */
async function designFrames(r) {
  for (const circuit of circuitsOf(r)) {
    const doc = { ...r.mechanism, circuit };
    const frames = await framesOf(doc, { quiet: true });
    if (frames) return { doc, frames };
  }
  return { doc: { ...r.mechanism, circuit: circuitsOf(r)[0] }, frames: null };
}

export function initSynth(app) {
  const state = { answer: null, doc: null, selected: -1 };
  const table = $('#synth-results tbody');
  // The page's task: a new file, example, drawing or synthesis drops the answers on their way.
  const requests = new Requests($('#synth-progress'));
  const editor = new TaskEditor({
    svg: $('#synth-canvas'), drawButton: $('#synth-draw'), clearButton: $('#synth-clear'),
    fitButton: $('#synth-fit'), count: $('#synth-count'), cursor: $('#synth-cursor'),
    onChange: (kind) => {
      if (kind === 'draw') view.hide();
      if (kind === 'points') {
        state.example = null;
        invalidate();
      }
    },
  });
  const view = new MechanismView({
    editor, controls: $('#synth-mech-controls'), button: $('#synth-play'), slider: $('#synth-input-slider'),
    label: $('#synth-input-label'), prefix: 'synth-',
  });
  const analysis = new AnalysisView({
    panel: $('#synth-analysis'), prefix: 'synth-', plot: editor.plot, requests,
    crankAt: (i) => fourBarCrank(view.frames, i), pointAt: (i) => tracedPoint(view.frames, i),
    task: () => editor.points,
  });
  analysis.follow(view.player);
  analysis.redrawWith(editor);
  const edit = new LinkageEditor({ view, panel: $('#synth-edit'), task: () => editor.points, prefix: 'synth-' });
  const downloads = wireDownloads({
    json: $('#synth-download-json'), svg: $('#synth-download-svg'), csv: $('#synth-download-csv'), dxf: $('#synth-download-dxf'),
  }, () => ({ doc: state.doc, plot: editor.plot, points: editor.points }));
  edit.onChange = (e) => downloads.edited(e);

  function invalidate() {
    requests.newTask();
    if (!state.answer) return;
    state.answer = null;
    state.doc = null;
    view.hide();
    analysis.hide();
    edit.detach();
    $('#synth-details').hidden = true;
    $('#synth-closure-info').hidden = true;
    $('#synth-summary').textContent = '';
    clear(table).append(h('tr', { class: 'empty' }, h('td', { colspan: 8 }, 'The task changed: press Synthesize.')));
  }

  async function run() {
    if (editor.points.length < 3) return showError('Give at least a few points: click on the canvas, or load a file or an example.');
    const options = {
      ...closureOption($('#synth-closure')),
      timing: $('#synth-timing').value,
      harmonics: Math.round(numberValue($('#synth-harmonics'), 3)),
      kmax: numberValue($('#synth-kmax'), 5),
      method: $('#synth-method').value,
      k: Math.round(numberValue($('#synth-k'), 5)),
      seed: Math.round(numberValue($('#synth-seed'), 1)),
    };
    const range = numberValue($('#synth-range'), null);
    if (range !== null) options.range = range;
    requests.newTask();
    const answer = await requests.call('/api/synth/fourbar', { points: editor.points, options }, {
      what: `synthesizing (${options.method})`,
    });
    if (!answer) return;
    clearMessage();
    state.answer = answer;
    editor.setDrawing(false);
    render(answer);
    if (answer.results.length) await select(0);
    for (const [i, r] of answer.results.entries()) {
      const { frames } = await designFrames(r);
      const cell = table.querySelector(`tr[data-index="${i}"] td.transmission`);
      if (cell && state.answer === answer) cell.textContent = frames ? transmissionText(frames) : 'does not move';
    }
  }

  function render(answer) {
    const t = answer.task;
    closureBadge($('#synth-closure-info'), t.closure.closed, t.closure.detected);
    $('#synth-summary').textContent = `${answer.results.length} · ${answer.method} · ${t.timing} timing · ${t.harmonics} harmonics · ${answer.evaluations.toLocaleString('en')} evaluations · ${num(answer.elapsed_ms, 3)} ms`;
    clear(table);
    if (!answer.results.length) table.append(h('tr', { class: 'empty' }, h('td', { colspan: 8 }, 'No feasible design found.')));
    answer.results.forEach((r, i) => {
      const tr = h('tr', { 'data-rank': r.rank, 'data-index': i, 'data-fit': r.fit_error, tabindex: 0 },
        h('td', {}, r.rank), h('td', {}, r.branch), h('td', {}, num(r.structural_error, 3)), h('td', { class: 'fit' }, pct(r.fit_error)),
        h('td', {}, num(r.timing_error, 3)), h('td', {}, r.mechanism.grashof), h('td', {}, `${num(deg(r.input_angle.range), 4)}°`),
        h('td', { class: 'transmission' }, '…'));
      tr.addEventListener('click', () => select(i));
      tr.addEventListener('keydown', (e) => { if (e.key === 'Enter') select(i); });
      table.append(tr);
    });
  }

  async function select(i) {
    const answer = state.answer;
    const r = answer && answer.results[i];
    if (!r) return;
    state.selected = i;
    for (const tr of table.querySelectorAll('tr')) tr.classList.toggle('selected', tr.dataset.index === String(i));
    const { doc, frames } = await designFrames(r);
    if (state.answer !== answer || state.selected !== i) return;
    state.doc = doc;
    if (!frames) {
      view.hide();
      analysis.hide();
      edit.detach();
      return showError(`design ${r.rank} does not move on either circuit`);
    }
    view.show(doc, frames);
    if (r.mechanism.linkage) edit.offer(doc, r.mechanism.linkage);
    else edit.detach();
    $('#synth-details').hidden = false;
    $('#synth-selected-name').textContent = `rank ${r.rank} · branch ${r.branch}`;
    const p = r.parameters;
    showDims($('#synth-dims'), doc, [
      ['structural error I', num(r.structural_error, 3)], ['fit error', pct(r.fit_error)], ['timing error', num(r.timing_error, 3)],
      ['input', `φ0 ${num(deg(wrapAngle(r.input_angle.start)), 4)}°, range ${num(deg(r.input_angle.range), 4)}°`],
      ['ratios l2/l1, l3/l1, l4/l1', r.ratios.map((x) => num(x, 4)).join(', ')],
      ['coupler point r, α', `${num(p.r)}, ${num(deg(p.alpha), 4)}°`],
      ['transmission angle', transmissionText(frames)],
    ]);
    downloads.update(state.answer, doc, frames);
    await analysis.select(doc);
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

  fillExamples($('#synth-example'), PATH_EXAMPLES);
  $('#synth-example').addEventListener('change', (e) => e.target.value && loadExample(e.target.value));
  $('#synth-file').addEventListener('change', async (e) => {
    const g = requests.newTask();
    try {
      const { name, text } = await readFile(e.target);
      await load(text, name, g);
    } catch (err) {
      if (requests.live(g)) showError(err.message);
    }
    e.target.value = '';
  });
  $('#synth-from-path').addEventListener('click', () => {
    const pts = app.pathTask ? app.pathTask() : [];
    if (!pts.length) return showError('The Path page has no task yet.');
    editor.setPoints(pts);
  });
  $('#synth-run').addEventListener('click', run);

  // What a project keeps of this page (project.js).
  app.pages = app.pages || {};
  app.pages.synthesis = {
    plot: editor.plot, player: view.player, analysis,
    task: () => (editor.points.length ? { points: editor.points, ...(state.example ? { example: state.example } : {}) } : null),
    answer: () => (state.answer && state.selected >= 0 ? { index: state.selected } : null),
    async restore(task, answer) {
      if (task.points) {
        editor.setPoints(task.points);
        await run();
        if (task.example) state.example = task.example;
      } else await loadExample(task.example);
      if (answer && state.answer && state.answer.results[answer.index] && answer.index !== state.selected) await select(answer.index);
    },
  };
  return { editor, view, edit };
}
