// The Motion page (chapter 8's designer): a motion task, the error map of every constraint
// family, a body point's trajectory, spectrum and constraints, two pins assembled into a
// mechanism and animated through the motion, and the ranked mechanisms of the query.

import { $, h, s, clear, num, deg, pointText, showError, clearMessage, closureOption, numberValue, Requests, isDropped } from './util.js';
import { Plot, bbox, validBox } from './plot.js';
import { readTask, readFile, fetchExample, fillExamples, poseEntry, MOTION_EXAMPLES } from './task.js';
import { Player, ground, link, joint, block, guideLine, ellipse } from './mech.js';
import { framesOf } from './design.js';
import { boundsOptions, activeText, buildBounds } from './bounds.js';
import { AnalysisView } from './analysis.js';

const FAMILY_ORDER = ['circle', 'arc', 'line', 'ellipse', 'parabola', 'hyperbola', 'four-bar', 'four-bar-portion'];

// Viridis, sampled: low errors dark, high errors light.
const VIRIDIS = ['#440154', '#482878', '#3e4989', '#31688e', '#26828e', '#1f9e89', '#35b779', '#6ece58', '#b5de2b', '#fde725'];

function hexRgb(hex) {
  const v = parseInt(hex.slice(1), 16);
  return [(v >> 16) & 255, (v >> 8) & 255, v & 255];
}
const STOPS = VIRIDIS.map(hexRgb);

/** The colour of `t` in [0, 1]. */
export function colour(t) {
  const x = Math.min(1, Math.max(0, t)) * (STOPS.length - 1);
  const i = Math.min(STOPS.length - 2, Math.floor(x));
  const f = x - i;
  return STOPS[i].map((c, k) => Math.round(c + (STOPS[i + 1][k] - c) * f));
}

const DEGENERATE = [160, 166, 173];
const UNDEFINED = [206, 212, 218];

/** A point of the body glyph's outline `q` drawn at pose `p` [x, y, theta]. */
function place(p, q) {
  const c = Math.cos(p[2]), sn = Math.sin(p[2]);
  return [p[0] + c * q[0] - sn * q[1], p[1] + sn * q[0] + c * q[1]];
}

function fixedText(c) {
  if (c.body_line) {
    if (c.family === 'point') return `through ${pointText(c.point)}`;
    if (c.family === 'circle') return `tangent to circle ${pointText(c.center)}, r ${num(c.radius)}`;
    if (c.family === 'ellipse') return `tangent to ellipse ${pointText(c.center)}, ${num(c.semi_axes[0])} × ${num(c.semi_axes[1])}`;
  }
  switch (c.family) {
    case 'circle': return `centre ${pointText(c.center)}, r ${num(c.radius)}`;
    case 'arc': return `centre ${pointText(c.center)}, r ${num(c.radius)}, ${num(deg(c.angles[0]), 3)}°–${num(deg(c.angles[1]), 3)}°`;
    case 'line': return `through ${pointText(c.point)}, along ${pointText(c.direction, 3)}`;
    case 'ellipse': return `centre ${pointText(c.center)}, axes ${num(c.semi_axes[0])} × ${num(c.semi_axes[1])}, ${num(deg(c.angle), 3)}°`;
    case 'four-bar': return c.mechanism ? `coupler curve of the four-bar ${pointText(c.mechanism.ground[0])}–${pointText(c.mechanism.ground[1])}` : 'four-bar coupler curve';
    default: return '';
  }
}

function constraintLabel(c) {
  if (c.body_line) {
    const [cb, sb, l] = c.body_line;
    return `${c.family} line (β ${num(deg(Math.atan2(sb, cb)), 3)}°, l ${num(l, 3)})`;
  }
  return `${c.family} @ ${pointText(c.body_point, 3)}`;
}

/** Draws the fixed part of a constraint: its circle, arc, line, ellipse or coupler curve. */
function drawFixed(plot, g, c, fourBarFrames) {
  if (c.body_line) {
    if (c.family === 'circle') s('circle', { cx: plot.X(c.center[0]), cy: plot.Y(c.center[1]), r: plot.len(c.radius), class: 'guide' }, g);
    if (c.family === 'ellipse') ellipse(plot, g, c.center, c.semi_axes, c.angle);
    return;
  }
  if (c.family === 'circle') s('circle', { cx: plot.X(c.center[0]), cy: plot.Y(c.center[1]), r: plot.len(c.radius), class: 'guide' }, g);
  else if (c.family === 'arc') {
    const [a0, a1] = c.angles;
    const pts = Array.from({ length: 49 }, (_, k) => {
      const a = a0 + ((a1 - a0) * k) / 48;
      return [c.center[0] + c.radius * Math.cos(a), c.center[1] + c.radius * Math.sin(a)];
    });
    s('polyline', { points: plot.points(pts), class: 'guide' }, g);
  } else if (c.family === 'line') guideLine(plot, g, c.point, c.direction);
  else if (c.family === 'ellipse') ellipse(plot, g, c.center, c.semi_axes, c.angle);
  else if (c.family === 'four-bar' && fourBarFrames) {
    s('polyline', { points: plot.points([...fourBarFrames.curve, fourBarFrames.curve[0]]), class: 'curve faint' }, g);
  }
}

export function initMotion(app) {
  buildBounds('motion');
  const state = {
    input: null, options: null, answer: null, poses: null, controls: null,
    pins: [null, null], point: null, anim: null, name: null, example: null, picks: new Map(),
  };
  // The page's task: a new file, example or query drops the answers still on their way.
  const requests = new Requests($('#motion-progress'));
  let animations = 0;
  const plot = new Plot($('#motion-canvas'));
  for (const name of ['grid', 'region', 'poses', 'under', 'trajectory', 'mech', 'over']) plot.layer(name);
  plot.fit({ x0: -5, y0: -3, x1: 5, y1: 3 }, 0);
  plot.drawGrid();

  const player = new Player({
    button: $('#motion-play'), slider: $('#motion-slider'), label: $('#motion-frame-label'),
    onFrame: (i) => drawFrame(i), period: 5000,
    describe: (i, n) => `pose ${i + 1} / ${n}`,
  });

  function redraw() {
    plot.drawGrid();
    drawTask();
    drawPointOverlay();
    if (state.anim) {
      drawStatic();
      drawFrame(player.frame);
    }
    analysis.drawBand();
  }

  // A result whose mechanism carries a linkage is analysed as a path answer is; the cursor
  // follows the poses through the linkage's joints tracked in the motion's frames.
  const analysis = new AnalysisView({
    panel: $('#motion-analysis'), prefix: 'motion-', plot, requests,
    crankAt: (i) => {
      const t = state.anim && state.anim.tracks;
      const f = t && state.anim.moving.frames[i];
      return f ? [t.crank[0](f), t.crank[1](f)] : null;
    },
    pointAt: (i) => {
      const t = state.anim && state.anim.tracks;
      const f = t && state.anim.moving.frames[i];
      return f ? t.point(f) : null;
    },
  });
  analysis.follow(player);
  plot.enableZoom(redraw);
  plot.svg.addEventListener('pointermove', (e) => {
    const w = plot.eventWorld(e);
    $('#motion-cursor').textContent = `${num(w[0], 4)}, ${num(w[1], 4)}`;
  });
  $('#motion-fit').addEventListener('click', () => fitView());

  /** What the loaded rows are, by the B-spline choice. */
  function taskWord() {
    if ($('#motion-bspline').checked) return 'control positions';
    if ($('#motion-interpolate').checked) return 'positions to interpolate';
    return 'poses';
  }

  // The poses are control positions or positions to interpolate, not both.
  for (const [id, other] of [['#motion-bspline', '#motion-interpolate'], ['#motion-interpolate', '#motion-bspline']]) {
    $(id).addEventListener('change', () => {
      if ($(id).checked) $(other).checked = false;
    });
  }

  function motionOptions() {
    const o = { ...closureOption($('#motion-closure')) };
    const samples = Math.round(numberValue($('#motion-bspline-n'), 100));
    if ($('#motion-bspline').checked) o.bspline = samples;
    else if ($('#motion-interpolate').checked) o.interpolate = samples;
    return o;
  }

  function fitView() {
    const origins = (state.poses || state.input || []).map((p) => [p[0], p[1]]);
    let b = bbox(origins);
    if (state.answer) {
      const r = state.answer.region;
      b = bbox([[r[0], r[1]], [r[2], r[3]]], b);
    }
    if (state.anim) {
      const span = Math.max(b.x1 - b.x0, b.y1 - b.y0);
      const cx = (b.x0 + b.x1) / 2, cy = (b.y0 + b.y1) / 2;
      const near = state.anim.fixedPoints.filter((p) => Math.hypot(p[0] - cx, p[1] - cy) < 2.5 * span);
      b = bbox(near, b);
    }
    if (validBox(b)) plot.fit(b, 0.06);
    redraw();
  }

  // ---- the task ----

  function glyphSize() {
    const scale = state.answer && state.answer.query.scale;
    if (scale) return 0.22 * scale;
    const b = bbox((state.poses || state.input || []).map((p) => [p[0], p[1]]));
    return validBox(b) ? 0.08 * Math.max(b.x1 - b.x0, b.y1 - b.y0, 1e-9) : 0.5;
  }

  /** The body glyph (an arrow along the body x-axis) at pose `p`. */
  function glyph(g, p, cls, attrs = {}) {
    const d = glyphSize();
    const pts = [[0, -0.35 * d], [d, 0], [0, 0.35 * d]].map((q) => place(p, q));
    return s('polygon', { points: plot.points(pts), class: cls, ...attrs }, g);
  }

  function drawTask() {
    const g = clear(plot.layer('poses'));
    const rg = clear(plot.layer('region'));
    if (state.answer) {
      const r = state.answer.region;
      s('rect', { x: plot.X(r[0]), y: plot.Y(r[3]), width: plot.len(r[2] - r[0]), height: plot.len(r[3] - r[1]), class: 'region', id: 'motion-region-box' }, rg);
    }
    const poses = state.poses || [];
    if (poses.length > 1) s('polyline', { points: plot.points(poses.map((p) => [p[0], p[1]])), class: 'origin-path' }, g);
    const step = Math.max(1, Math.ceil(poses.length / 40));
    for (let i = 0; i < poses.length; i += step) {
      const [x, y, theta] = poses[i];
      glyph(g, poses[i], 'body', { 'data-pose': i, 'data-x': x, 'data-y': y, 'data-theta': theta });
    }
    for (const p of state.controls || []) glyph(g, p, 'body control');
  }

  /** Reads a task file and answers it, unless the task changed (generation `g`) meanwhile. */
  async function load(text, name, example, g) {
    if (!requests.live(g)) return;
    let rows;
    try {
      rows = await readTask(text, name, 'motion', requests);
    } catch (e) {
      if (!isDropped(e)) showError(`${name}: ${e.message}`);
      return;
    }
    if (example) {
      $('#motion-bspline').checked = Boolean(example.bspline);
      $('#motion-interpolate').checked = Boolean(example.interpolate);
      if (example.bspline || example.interpolate) $('#motion-bspline-n').value = example.bspline || example.interpolate;
      $('#motion-lines').checked = Boolean(example.lines);
    }
    useRows(rows, name, example ? example.file : null);
    await run();
  }

  /** The task's rows, read from `name` (an example's file, or null). */
  function useRows(rows, name, example) {
    state.input = rows;
    state.name = name;
    state.example = example;
    $('#motion-count').textContent = `${rows.length} ${taskWord()} · ${name}`;
    clearAnswer();
  }

  /** A new task: the old answer's maps, tables and mechanism go; the new task is drawn. */
  function clearAnswer() {
    state.answer = null;
    state.options = null;
    state.point = null;
    state.pins = [null, null];
    state.mapInfo = null;
    stopAnimation();
    const controls = $('#motion-bspline').checked;
    state.poses = controls ? null : state.input;
    state.controls = controls ? state.input : null;
    $('#motion-point').hidden = true;
    $('#motion-mechanism').hidden = true;
    updatePins();
    const maps = clear($('#motion-maps'));
    for (const key of ['poses', 'region', 'grid']) delete maps.dataset[key];
    $('#maps-info').textContent = '';
    const changed = 'The task changed: press Find mechanisms.';
    clear($('#motion-identified tbody')).append(h('tr', { class: 'empty' }, h('td', { colspan: 6 }, changed)));
    clear($('#motion-results tbody')).append(h('tr', { class: 'empty' }, h('td', { colspan: 9 }, changed)));
    $('#motion-summary').textContent = '';
    $('#motion-lines-card').hidden = true;
    fitView();
  }

  async function run() {
    if (!state.input) return showError('Load a motion: a file of poses or an example.');
    const mo = motionOptions();
    const options = {
      ...mo,
      grid: Math.round(numberValue($('#motion-grid'), 40)),
      descriptor: $('#motion-descriptor').value,
      k: Math.round(numberValue($('#motion-k'), 10)),
      lines: $('#motion-lines').checked,
      maps: true,
    };
    try { Object.assign(options, boundsOptions('motion')); } catch (e) { return showError(e.message); }
    const region = $('#motion-region').value.trim();
    if (region) {
      const r = region.split(/[\s,;]+/).map(Number);
      if (r.length !== 4 || r.some((x) => !Number.isFinite(x))) return showError('The region takes four numbers: x0, y0, x1, y1.');
      options.region = r;
    }
    const input = state.input;
    requests.newTask();
    const answer = await requests.call('/api/query/motion', { poses: input, options }, {
      what: `computing the ${options.grid} × ${options.grid} error maps and querying the library`,
    });
    if (!answer) return;
    // The motion as the engine samples it (a B-spline's poses).
    let sampled = null;
    if (mo.bspline || mo.interpolate) {
      try {
        sampled = await requests.api('/api/motion/point', { poses: input, options: mo, point: [0, 0] }, {
          what: 'sampling the B-spline motion',
        });
      } catch (e) {
        if (isDropped(e)) return;
        showError(e.message, '/api/motion/point');
      }
    }
    clearMessage();
    state.answer = answer;
    state.options = mo;
    state.pins = [null, null];
    state.point = null;
    stopAnimation();
    // Control positions are drawn apart; positions to interpolate lie on the motion.
    state.controls = sampled && mo.bspline ? input : null;
    state.poses = sampled ? sampled.poses : input;
    $('#motion-point').hidden = true;
    $('#motion-mechanism').hidden = true;
    updatePins();
    renderMaps(answer);
    renderIdentified(answer);
    renderResults(answer);
    renderLines(answer);
    fitView();
  }

  // ---- error maps ----

  function renderMaps(answer) {
    const maps = answer.maps;
    const box = clear($('#motion-maps'));
    const [x0, y0, x1, y1] = maps.region;
    const n = maps.grid;
    const families = [...FAMILY_ORDER.filter((f) => f in maps.errors), ...Object.keys(maps.errors).filter((f) => !FAMILY_ORDER.includes(f))];
    let lo = Infinity, hi = -Infinity;
    for (const f of families) for (const v of maps.errors[f]) if (v !== null && v > 0 && Number.isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
    if (!(hi > lo)) { lo = lo / 10 || 1e-6; hi = hi * 10 || 1; }
    const L0 = Math.log10(lo), L1 = Math.log10(hi);
    const t = (v) => (Math.log10(Math.max(v, lo)) - L0) / (L1 - L0);
    $('#maps-info').textContent = `${n} × ${n} · ${maps.descriptor} · log scale`;
    // Which task the maps answer, for whoever reads the page.
    box.dataset.poses = answer.query.poses;
    box.dataset.region = maps.region.join(' ');
    box.dataset.grid = n;
    const best = {};
    for (const id of answer.identified) best[id.family] = id;
    state.mapInfo = { x0, y0, x1, y1, n, families };

    for (const family of families) {
      const errors = maps.errors[family];
      const canvas = h('canvas', { id: `map-${family}`, width: n, height: n, 'data-family': family, class: 'map' });
      const ctx = canvas.getContext('2d');
      const img = ctx.createImageData(n, n);
      let min = Infinity;
      for (let iy = 0; iy < n; iy++) {
        for (let ix = 0; ix < n; ix++) {
          const i = iy * n + ix;
          const v = errors[i];
          const rgb = maps.degenerate[i] ? DEGENERATE : v === null || !Number.isFinite(v) ? UNDEFINED : colour(t(v));
          if (v !== null && Number.isFinite(v)) min = Math.min(min, v);
          const o = ((n - 1 - iy) * n + ix) * 4;
          img.data[o] = rgb[0]; img.data[o + 1] = rgb[1]; img.data[o + 2] = rgb[2]; img.data[o + 3] = 255;
        }
      }
      ctx.putImageData(img, 0, 0);
      const wrap = h('div', { class: 'map-wrap', 'data-family': family }, canvas);
      const cellAt = (e) => {
        const r = canvas.getBoundingClientRect();
        const ix = Math.min(n - 1, Math.max(0, Math.floor(((e.clientX - r.left) / r.width) * n)));
        const iy = Math.min(n - 1, Math.max(0, n - 1 - Math.floor(((e.clientY - r.top) / r.height) * n)));
        return { ix, iy, x: x0 + ((x1 - x0) * ix) / (n - 1), y: y0 + ((y1 - y0) * iy) / (n - 1) };
      };
      const hover = h('div', { class: 'map-hover', hidden: true, style: `width:${100 / n}%;height:${100 / n}%` });
      wrap.append(hover);
      wrap.addEventListener('mousemove', (e) => {
        const c = cellAt(e);
        const i = c.iy * n + c.ix;
        hover.hidden = false;
        hover.style.left = `${(c.ix / n) * 100}%`;
        hover.style.top = `${((n - 1 - c.iy) / n) * 100}%`;
        const v = errors[i];
        const what = maps.degenerate[i] ? 'degenerate' : v === null ? 'undefined' : num(v, 4);
        $('#map-readout').textContent = `${family} at (${num(c.x, 4)}, ${num(c.y, 4)}): ${what}`;
      });
      wrap.addEventListener('mouseleave', () => {
        hover.hidden = true;
        $('#map-readout').innerHTML = '&nbsp;';
      });
      wrap.addEventListener('click', (e) => {
        if (e.target.classList.contains('map-best')) return;
        const c = cellAt(e);
        inspect([c.x, c.y], e.shiftKey);
      });
      const id = best[family];
      if (id && id.map && id.map.body_point) {
        const [bx, by] = id.map.body_point;
        const ix = Math.round(((bx - x0) / (x1 - x0)) * (n - 1));
        const iy = Math.round(((by - y0) / (y1 - y0)) * (n - 1));
        const marker = h('div', {
          class: 'map-best', id: `map-${family}-best`, title: `best ${family} point ${pointText(id.map.body_point)}`,
          'data-x': bx, 'data-y': by, 'data-ix': ix, 'data-iy': iy,
          style: `left:${((ix + 0.5) / n) * 100}%;top:${((n - 1 - iy + 0.5) / n) * 100}%`,
        });
        marker.addEventListener('click', (e) => inspect([bx, by], e.shiftKey));
        wrap.append(marker);
      }
      wrap.append(h('div', { class: 'map-marks' }));
      const title = h('div', { class: 'map-title' }, h('strong', {}, family), h('span', { class: 'muted' }, Number.isFinite(min) ? `min ${num(min, 3)}` : 'no values'));
      box.append(h('div', { class: 'map-card', 'data-family': family }, title, wrap));
    }
    drawColourBar(L0, L1);
  }

  function drawColourBar(L0, L1) {
    const c = $('#map-colorbar');
    const ctx = c.getContext('2d');
    for (let x = 0; x < c.width; x++) {
      const [r, g, b] = colour(x / (c.width - 1));
      ctx.fillStyle = `rgb(${r},${g},${b})`;
      ctx.fillRect(x, 0, 1, c.height);
    }
    const ticks = clear($('#map-colorbar-ticks'));
    const first = Math.ceil(L0 - 1e-9), last = Math.floor(L1 + 1e-9);
    const every = Math.max(1, Math.ceil((last - first + 1) / 7));
    for (let e = first; e <= last; e += every) {
      ticks.append(h('span', { style: `left:${((e - L0) / (L1 - L0)) * 100}%` }, `1e${e}`.replace('-', '−')));
    }
    c.title = `log colour scale from ${num(10 ** L0, 3)} to ${num(10 ** L1, 3)}; grey: degenerate or undefined`;
  }

  /** Marks the inspected point and the pins on every map. */
  function updateMapMarkers() {
    if (!state.mapInfo) return;
    const { x0, y0, x1, y1 } = state.mapInfo;
    for (const marks of document.querySelectorAll('#motion-maps .map-marks')) {
      clear(marks);
      const mark = (p, cls, text) => {
        if (!p) return;
        const fx = (p[0] - x0) / (x1 - x0), fy = (p[1] - y0) / (y1 - y0);
        if (fx < 0 || fx > 1 || fy < 0 || fy > 1) return;
        marks.append(h('span', { class: cls, style: `left:${fx * 100}%;top:${(1 - fy) * 100}%` }, text || ''));
      };
      mark(state.point && state.point.body_point, 'map-pick');
      mark(state.pins[0], 'map-pin', '1');
      mark(state.pins[1], 'map-pin', '2');
    }
  }

  // ---- one body point ----

  async function inspect(p, asPin) {
    const answer = state.answer;
    if (!answer) return;
    const doc = await requests.call('/api/motion/point', { poses: state.input, options: state.options, point: p }, {
      what: 'inspecting the body point', slot: 'point',
    });
    if (!doc || state.answer !== answer) return;
    state.point = doc;
    $('#motion-point').hidden = false;
    $('#point-coords').textContent = pointText(doc.body_point);
    drawSpectrum(doc.spectrum);
    const tb = clear($('#point-constraints tbody'));
    if (!doc.constraints.length) tb.append(h('tr', { class: 'empty' }, h('td', { colspan: 4 }, 'No constraint converges from this point.')));
    for (const c of doc.constraints) {
      tb.append(h('tr', { 'data-family': c.family, 'data-error': c.error },
        h('td', {}, c.family), h('td', {}, num(c.error, 3)), h('td', {}, fixedText(c)), h('td', {}, pointText(c.body_point))));
    }
    drawPointOverlay();
    updateMapMarkers();
    if (asPin) setPin(state.pins[0] ? 1 : 0, doc.body_point);
  }

  function drawSpectrum(spectrum) {
    const svg = clear($('#spectrum'));
    const a = spectrum.amplitudes || [];
    const [k0] = spectrum.harmonics;
    const W = 340, H = 120, pad = 18;
    const max = Math.max(...a, 1e-300);
    const bw = (W - 2 * pad) / Math.max(1, a.length);
    s('line', { x1: pad, y1: H - pad, x2: W - pad, y2: H - pad, stroke: '#adb5bd' }, svg);
    a.forEach((v, i) => {
      const hgt = ((H - 2 * pad) * v) / max;
      const k = k0 + i;
      const bar = s('rect', { x: pad + i * bw + 1.5, y: H - pad - hgt, width: bw - 3, height: Math.max(0.5, hgt), fill: k === 0 ? '#adb5bd' : '#1971c2', 'data-harmonic': k }, svg);
      s('title', { text: `harmonic ${k}: ${num(v, 4)}` }, bar);
      if (k % 2 === 0) s('text', { x: pad + (i + 0.5) * bw, y: H - 4, 'text-anchor': 'middle', 'font-size': 9, fill: '#6b7280', text: k }, svg);
    });
    s('text', { x: pad, y: 11, 'font-size': 9, fill: '#6b7280', text: `amplitude (max ${num(max, 3)})` }, svg);
  }

  /** The inspected point's trajectory and constraint curves on the task drawing. */
  function drawPointOverlay() {
    const g = clear(plot.layer('trajectory'));
    const d = state.point;
    if (!d) return;
    for (const c of d.constraints) drawFixed(plot, g, c, null);
    const closed = state.answer && state.answer.query.closed;
    s('polyline', { points: plot.points(closed ? [...d.trajectory, d.trajectory[0]] : d.trajectory), class: 'trajectory', id: 'point-trajectory' }, g);
  }

  // ---- pins and the assembled mechanism ----

  function setPin(k, p) {
    state.pins[k] = [p[0], p[1]];
    updatePins();
    updateMapMarkers();
    if (state.pins[0] && state.pins[1]) assemble();
  }

  function updatePins() {
    $('#pin1').textContent = state.pins[0] ? pointText(state.pins[0]) : '—';
    $('#pin2').textContent = state.pins[1] ? pointText(state.pins[1]) : '—';
  }

  $('#pin1-set').addEventListener('click', () => state.point && setPin(0, state.point.body_point));
  $('#pin2-set').addEventListener('click', () => state.point && setPin(1, state.point.body_point));
  $('#pins-clear').addEventListener('click', () => {
    state.pins = [null, null];
    updatePins();
    updateMapMarkers();
  });

  async function assemble() {
    const answer = state.answer;
    const doc = await requests.call('/api/motion/assemble', { poses: state.input, options: state.options, points: state.pins }, {
      what: 'assembling the pins', slot: 'assemble',
    });
    if (!doc || state.answer !== answer) return;
    for (const tr of document.querySelectorAll('#motion-results tr')) tr.classList.remove('selected');
    return animate({
      constraints: doc.constraints, result: doc, title: `${doc.type} from the pins`,
      verification: doc.verification, error: doc.error, type: doc.type, source: 'assembled',
    });
  }

  /** How closely noisy poses fix the pivots: one Cramér–Rao standard deviation. */
  function spreadText(s) {
    const pm = (x) => `±${num(x, 3)}`;
    if (s.ground) return `pivots ${s.ground.map(pm).join(', ')} (one standard deviation)`;
    return `crank pivot ${pm(s.crank_pivot)}, slider line ${pm(s.slider_point)} across, ${pm(deg(s.slider_direction))}° (one standard deviation)`;
  }

  function showVerification(a) {
    $('#motion-mechanism').hidden = false;
    $('#motion-mechanism').dataset.type = a.type;
    $('#motion-mechanism').dataset.source = a.source;
    $('#motion-mechanism-title').textContent = `${a.title} · error ${num(a.error, 3)}`;
    const v = a.verification;
    const dl = clear($('#verification'));
    const rows = [['constraints', a.constraints.map(constraintLabel).join(' + ')]];
    if (v) {
      rows.push(['position deviation', `${num(v.position_deviation, 3)} (of the motion size)`],
        ['orientation deviation', `${num(deg(v.orientation_deviation), 3)}°`],
        ['unassembled poses', v.unassembled], ['branch changes', v.branch_changes],
        ['change point', v.change_point ? 'yes' : 'no']);
    }
    if (a.spread) rows.push(['pivot spread', spreadText(a.spread)]);
    rows.push(['drawn', a.note]);
    for (const [k, val] of rows) dl.append(h('dt', {}, k), h('dd', { 'data-key': k }, String(val)));
  }

  function stopAnimation() {
    player.pause();
    state.anim = null;
    analysis.hide();
    $('#motion-mech-controls').hidden = true;
    clear(plot.layer('under'));
    clear(plot.layer('mech'));
    $('#motion-view-title').textContent = 'Task';
  }

  /** Shows the engine's frames of the answer `a.result` (its mechanism through the task). */
  async function animate(a) {
    player.pause();
    const answer = state.answer;
    const mine = ++animations;
    const current = () => state.answer === answer && animations === mine;
    const moving = await requests.call('/api/motion/frames', { poses: state.input, options: state.options, result: a.result }, {
      what: 'assembling the mechanism at every pose', slot: 'frames',
    });
    if (!moving || !current()) return;
    a.moving = moving;
    const missing = moving.frames.filter((f) => f === null).length;
    if (!a.note) a.note = missing ? `${missing} poses do not assemble` : 'reassembled at every pose';
    a.fourBars = await Promise.all(a.constraints.map((c) => (c.family === 'four-bar' && c.mechanism ? framesOf(c.mechanism, { quiet: true }) : null)));
    if (!current()) return;
    a.fixedPoints = [];
    for (const f of moving.frames) {
      if (!f) continue;
      for (const j of f.joints) if (j.kind === 'pivot' || j.kind === 'swivel') a.fixedPoints.push(j.at);
      break;
    }
    state.anim = a;
    $('#motion-view-title').textContent = a.title;
    $('#motion-mech-controls').hidden = false;
    showVerification(a);
    fitView();
    plot.svg.scrollIntoView({ block: 'nearest' });
    player.frame = 0;
    player.setCount(moving.frames.length);
    player.set(0);
    player.play();
    const mechanism = a.result && a.result.mechanism;
    a.tracks = mechanism && mechanism.linkage ? linkageTracks(mechanism.linkage, moving.frames) : null;
    if (a.tracks) await analysis.select(mechanism);
    else analysis.hide();
  }

  /**
   * How a linkage's crank joints and traced point are found in each of the motion's frames:
   * the frame where the linkage's joints lie on the frame's joints is its configuration; a
   * joint there is followed by name, any other point (the traced point on the body) by its
   * body coordinates at that frame's pose.
   */
  function linkageTracks(linkage, frames) {
    const j = linkage.joints;
    const near = (f, p) => {
      let best = null, d = Infinity;
      for (const q of f.joints) {
        const e = Math.hypot(q.at[0] - p[0], q.at[1] - p[1]);
        if (e < d) { d = e; best = q; }
      }
      return { joint: best, distance: d };
    };
    let ref = null, score = Infinity;
    for (const f of frames) {
      if (!f) continue;
      const e = j.reduce((sum, p) => sum + near(f, p).distance, 0);
      if (e < score) { score = e; ref = f; }
    }
    if (!ref) return null;
    const xs = j.map((p) => p[0]), ys = j.map((p) => p[1]);
    const size = Math.hypot(Math.max(...xs) - Math.min(...xs), Math.max(...ys) - Math.min(...ys)) || 1;
    const track = (p) => {
      const n = near(ref, p);
      if (n.joint && n.distance <= 1e-6 * size) {
        const name = n.joint.name;
        return (f) => { const q = f.joints.find((x) => x.name === name); return q ? q.at : null; };
      }
      // Body coordinates at the reference pose.
      const [x, y, th] = ref.pose, c = Math.cos(th), sn = Math.sin(th);
      const u = [c * (p[0] - x) + sn * (p[1] - y), -sn * (p[0] - x) + c * (p[1] - y)];
      return (f) => place(f.pose, u);
    };
    return { crank: linkage.crank.map((k) => track(j[k])), point: track(j[linkage.point]) };
  }

  function drawStatic() {
    const g = clear(plot.layer('under'));
    const a = state.anim;
    a.constraints.forEach((c, k) => drawFixed(plot, g, c, a.fourBars[k]));
    // Each body pin's path through the frames.
    const first = a.moving.frames.find((f) => f);
    for (const pin of first ? first.joints.filter((j) => j.kind === 'pin') : []) {
      const path = a.moving.frames.map((f) => f && f.joints.find((j) => j.name === pin.name).at);
      s('polyline', { points: plot.points(path), class: 'trajectory', 'stroke-opacity': 0.35 }, g);
    }
  }

  /** The drawing class of each part of a mechanism the engine names. */
  const LINK_CLASS = {
    crank: 'crank', rocker: 'rocker', dyad: 'crank thin', generator: 'crank thin', guide: 'bar thin',
    'four-bar-crank': 'crank thin', 'four-bar-rocker': 'rocker thin',
  };

  /** A joint's world position as data attributes. */
  const where = (j) => ({ 'data-joint': j.name, 'data-kind': j.kind, 'data-x': j.at[0], 'data-y': j.at[1] });

  function drawFrame(i) {
    const g = clear(plot.layer('mech'));
    const a = state.anim;
    if (!a) return;
    const frame = a.moving.frames[i];
    const task = state.poses && state.poses[i];
    if (!frame) {
      if (task) glyph(g, task, 'body missing', { id: 'motion-body', 'data-frame': i, 'data-assembled': 'false' });
      const [x, y] = task ? plot.P([task[0], task[1]]) : [20, 20];
      s('text', { x: x + 10, y: y - 10, class: 'label warn', text: 'does not assemble here' }, g);
      return;
    }
    const at = Object.fromEntries(frame.joints.map((j) => [j.name, j.at]));
    for (const l of a.moving.links) {
      const pts = l.joints.map((n) => at[n]);
      if (l.part === 'body') s(pts.length === 2 ? 'polyline' : 'polygon', { points: plot.points(pts), class: 'plate', id: 'motion-plate', 'data-link': l.part }, g);
      else if (l.part === 'four-bar-coupler') s('polygon', { points: plot.points(pts), class: 'plate', 'fill-opacity': 0.1, 'data-link': l.part }, g);
      else link(plot, g, pts[0], pts[1], LINK_CLASS[l.part] || 'bar', { 'data-link': l.part });
    }
    const pins = [];
    for (const j of frame.joints) {
      if (j.kind === 'pivot') {
        ground(plot, g, j.at);
        joint(plot, g, j.at, 4.5, 'joint', where(j));
      } else if (j.kind === 'hinge') joint(plot, g, j.at, 3.5, 'joint', where(j));
      else if (j.kind === 'slider') block(plot, g, j.at, j.direction, where(j));
      else if (j.kind === 'swivel') {
        ground(plot, g, j.at);
        block(plot, g, j.at, j.direction, where(j));
        joint(plot, g, j.at, 3.5);
      } else if (j.kind === 'line') {
        // The body line around its foot, reaching past the blocks and pins it passes through.
        const L = 1.5 * (state.answer ? state.answer.query.scale : 1);
        const d = j.direction;
        const ts = frame.joints.filter((q) => q.constraint === j.constraint && q !== j && q.kind !== 'pivot')
          .map((q) => (q.at[0] - j.at[0]) * d[0] + (q.at[1] - j.at[1]) * d[1]);
        const t0 = Math.min(-L, ...ts.map((t) => t - 0.3 * L)), t1 = Math.max(L, ...ts.map((t) => t + 0.3 * L));
        link(plot, g, [j.at[0] + d[0] * t0, j.at[1] + d[1] * t0], [j.at[0] + d[0] * t1, j.at[1] + d[1] * t1], 'bar thin',
          { 'data-body-line': j.constraint, ...where(j), 'data-dx': d[0], 'data-dy': d[1] });
      } else if (j.kind === 'pin') pins.push(j);
    }
    const pose = frame.pose;
    const body = glyph(g, pose, 'body current', { id: 'motion-body', 'data-frame': i, 'data-assembled': 'true' });
    body.dataset.x = pose[0];
    body.dataset.y = pose[1];
    body.dataset.theta = pose[2];
    for (const j of pins) joint(plot, g, j.at, 4.5, 'pin', { ...where(j), 'data-pin': j.constraint + 1 });
  }

  // ---- the query's answers ----

  function renderIdentified(answer) {
    const tb = clear($('#motion-identified tbody'));
    for (const id of answer.identified) {
      const point = (id.refined && id.refined.body_point) || (id.map && id.map.body_point);
      const buttons = h('td', { class: 'actions' });
      if (point) {
        const mk = (text, f, attrs) => {
          const b = h('button', { class: 'small', 'data-family': id.family, ...attrs }, text);
          b.addEventListener('click', f);
          buttons.append(b);
        };
        mk('inspect', () => inspect(point), { 'data-action': 'inspect' });
        mk('pin 1', () => setPin(0, point), { 'data-pin': 1 });
        mk('pin 2', () => setPin(1, point), { 'data-pin': 2 });
      }
      tb.append(h('tr', { 'data-family': id.family },
        h('td', {}, id.family),
        h('td', {}, id.map ? pointText(id.map.body_point) : '—'),
        h('td', {}, id.map ? num(id.map.alignment_error, 3) : '—'),
        h('td', {}, id.refined ? pointText(id.refined.body_point) : 'did not converge'),
        h('td', {}, id.refined ? num(id.refined.error, 3) : '—'),
        buttons));
    }
  }

  function renderResults(answer) {
    const tb = clear($('#motion-results tbody'));
    state.picks = new Map();
    $('#motion-summary').textContent = `${answer.results.length} · ${answer.query.poses} poses, ${answer.query.closed ? 'closed' : 'open'} · ${num(answer.elapsed_ms, 3)} ms`;
    if (!answer.results.length) tb.append(h('tr', { class: 'empty' }, h('td', { colspan: 9 }, 'No mechanism found.')));
    answer.results.forEach((r) => {
      const v = r.verification;
      // `passed` is the engine's verdict on its verification; the ones that failed rank last.
      const verdict = r.passed
        ? h('span', { class: 'badge verdict', 'data-passed': 'true' }, 'passed')
        : h('span', { class: 'badge verdict failed', 'data-passed': 'false', title: (r.failures || []).join(', ') },
          `failed: ${(r.failures || []).join(', ')}`);
      const tr = h('tr', { 'data-rank': r.rank, 'data-type': r.type, 'data-passed': String(Boolean(r.passed)), tabindex: 0 },
        h('td', {}, r.rank), h('td', {}, r.type, ' ', verdict), h('td', {}, num(r.error, 3)),
        h('td', {}, r.constraints.map(constraintLabel).join(' + ')),
        h('td', {}, num(v.position_deviation, 3)), h('td', {}, `${num(deg(v.orientation_deviation), 3)}°`),
        h('td', {}, v.unassembled), h('td', {}, `${v.branch_changes}${v.change_point ? ' (change point)' : ''}`),
        h('td', { class: 'active-bounds' }, activeText(r.design)));
      const pick = () => {
        for (const row of tb.querySelectorAll('tr')) row.classList.toggle('selected', row === tr);
        return animate({
          constraints: r.constraints, result: r, title: `rank ${r.rank} · ${r.type}`,
          verification: v, error: r.error, type: r.type, source: 'result', spread: r.spread,
        });
      };
      state.picks.set(r.rank, pick);
      tr.addEventListener('click', pick);
      tr.addEventListener('keydown', (e) => { if (e.key === 'Enter') pick(); });
      tb.append(tr);
    });
  }

  function renderLines(answer) {
    const card = $('#motion-lines-card');
    const lines = answer.lines;
    card.hidden = !lines;
    if (!lines) return;
    const tb = clear($('#motion-lines-table tbody'));
    const list = lines.constraints || [];
    if (!list.length) tb.append(h('tr', { class: 'empty' }, h('td', { colspan: 7 }, 'No line constraint found.')));
    list.forEach((c, i) => {
      const [cb, sb, l] = c.body_line;
      const tr = h('tr', { 'data-rank': c.rank || i + 1, 'data-family': c.family, tabindex: 0 },
        h('td', {}, c.rank || i + 1), h('td', {}, c.family), h('td', {}, num(c.error, 3)),
        h('td', {}, `β ${num(deg(Math.atan2(sb, cb)), 4)}°, l ${num(l, 4)}`), h('td', {}, fixedText(c)),
        h('td', {}, c.generator ? c.generator.type : '—'), h('td', {}, (c.methods || []).join(', ')));
      tr.addEventListener('click', () => {
        for (const row of tb.querySelectorAll('tr')) row.classList.toggle('selected', row === tr);
        animate({
          constraints: [c], result: { constraints: [c] }, title: `line constraint ${c.rank || i + 1} · ${c.family}`,
          verification: null,
          error: c.error, type: 'line-constraint', source: 'line', note: 'body line at the task poses',
        });
      });
      tb.append(tr);
    });
  }

  // ---- inputs ----

  fillExamples($('#motion-example'), MOTION_EXAMPLES);
  $('#motion-example').addEventListener('change', async (e) => {
    const ex = MOTION_EXAMPLES.find((x) => x.file === e.target.value);
    if (!ex) return;
    const g = requests.newTask();
    try {
      await load(await fetchExample(ex.file), ex.file, ex, g);
    } catch (err) {
      if (requests.live(g)) showError(err.message);
    }
  });
  $('#motion-file').addEventListener('change', async (e) => {
    const g = requests.newTask();
    try {
      const { name, text } = await readFile(e.target);
      await load(text, name, null, g);
    } catch (err) {
      if (requests.live(g)) showError(err.message);
    }
    e.target.value = '';
  });
  $('#motion-run').addEventListener('click', run);
  poseEntry($('#motion-by-hand'), (text) => load(text, 'poses typed by hand', null, requests.newTask()));

  // What a project keeps of this page (project.js).
  app.pages = app.pages || {};
  app.pages.motion = {
    plot, player, analysis,
    task: () => (state.input ? { poses: state.input, name: state.name, ...(state.example ? { example: state.example } : {}) } : null),
    answer() {
      const tr = $('#motion-results tr.selected');
      if (tr && state.anim) return { rank: Number(tr.dataset.rank) };
      if (state.anim && state.anim.source === 'assembled') return { pins: state.pins };
      return null;
    },
    async restore(task, answer) {
      const ex = MOTION_EXAMPLES.find((x) => x.file === task.example);
      if (task.poses) {
        useRows(task.poses, task.name || 'the project', ex ? ex.file : null);
        await run();
      } else if (ex) {
        await load(await fetchExample(ex.file), ex.file, ex, requests.newTask());
      } else throw new Error(`task: no example "${task.example}"`);
      if (!answer || !state.answer) return;
      if (answer.rank && state.picks.has(answer.rank)) await state.picks.get(answer.rank)();
      else if (answer.pins && answer.pins[0] && answer.pins[1]) {
        state.pins = answer.pins.map((p) => [p[0], p[1]]);
        updatePins();
        updateMapMarkers();
        await assemble();
      }
    },
  };
}
