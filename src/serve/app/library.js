// The Library page: what the served library holds, and the descriptor comparison drawn as
// top-1 accuracy against noise.

import { $, h, s, clear, num, showError, clearMessage, numberValue, Requests } from './util.js';

const COLOURS = ['#1971c2', '#e8590c', '#2f9e44', '#ae3ec9', '#c92a2a', '#0c8599', '#5c940d', '#862e9c'];

function settingsText(settings) {
  const parts = [];
  for (const [k, v] of Object.entries(settings || {})) {
    if (v && typeof v === 'object' && 'count' in v) parts.push(`${k.replace(/_/g, ' ')}: ${v.count} from ${num(v.from)} to ${num(v.to)}`);
    else parts.push(`${k.replace(/_/g, ' ')}: ${typeof v === 'object' ? JSON.stringify(v) : v}`);
  }
  return parts.join('; ') || '—';
}

export function showLibrary(info) {
  const preset = info.preset || {};
  const dl = clear($('#library-summary'));
  const rows = [
    ['preset', preset.name || '—'], ['description', preset.description || '—'],
    ['entries', info.entries.toLocaleString('en')], ['size', `${num(info.bytes / 1048576, 3)} MiB`],
    ['curve samples', info.samples], ['harmonics', info.harmonics], ['file', info.file || '—'],
    ['format', `${info.format_version} (kinatlas ${info.kinatlas_version})`],
  ];
  for (const [k, v] of rows) dl.append(h('dt', {}, k), h('dd', { 'data-key': k }, String(v)));
  const desc = clear($('#library-descriptors tbody'));
  for (const d of info.descriptors) desc.append(h('tr', { 'data-descriptor': d.name }, h('td', {}, d.name), h('td', {}, d.dims), h('td', {}, d.version)));
  const fam = clear($('#library-families tbody'));
  for (const f of info.families) {
    fam.append(h('tr', { 'data-family': f.name }, h('td', {}, f.name), h('td', {}, f.mechanism), h('td', { class: 'num' }, f.entries.toLocaleString('en')), h('td', { class: 'small-text' }, settingsText(f.settings))));
  }
}

function drawChart(answer) {
  const svg = clear($('#compare-chart'));
  const W = 560, H = 300, L = 48, R = 150, T = 16, B = 40;
  const noise = answer.noise.map((x) => x * 100);
  const xmax = Math.max(...noise, 1e-9);
  const X = (x) => L + ((W - L - R) * x) / xmax;
  const Y = (y) => T + (H - T - B) * (1 - y);
  for (let k = 0; k <= 5; k++) {
    const y = k / 5;
    s('line', { x1: L, y1: Y(y), x2: W - R, y2: Y(y), stroke: '#e6e9ef' }, svg);
    s('text', { x: L - 6, y: Y(y) + 3, 'text-anchor': 'end', 'font-size': 10, fill: '#6b7280', text: `${Math.round(y * 100)}%` }, svg);
  }
  for (const x of noise) {
    s('line', { x1: X(x), y1: T, x2: X(x), y2: H - B, stroke: '#f1f3f5' }, svg);
    s('text', { x: X(x), y: H - B + 14, 'text-anchor': 'middle', 'font-size': 10, fill: '#6b7280', text: num(x, 3) }, svg);
  }
  s('line', { x1: L, y1: H - B, x2: W - R, y2: H - B, stroke: '#adb5bd' }, svg);
  s('line', { x1: L, y1: T, x2: L, y2: H - B, stroke: '#adb5bd' }, svg);
  s('text', { x: (L + W - R) / 2, y: H - 8, 'text-anchor': 'middle', 'font-size': 11, fill: '#495057', text: 'noise (% of the curve size)' }, svg);
  s('text', { x: 12, y: (T + H - B) / 2, 'text-anchor': 'middle', 'font-size': 11, fill: '#495057', transform: `rotate(-90 12 ${(T + H - B) / 2})`, text: 'top-1 accuracy, pooled' }, svg);
  answer.results.forEach((r, i) => {
    const c = COLOURS[i % COLOURS.length];
    const pts = r.pooled.top1_by_noise.map((y, k) => [X(noise[k]), Y(y)]);
    const name = `${r.descriptor}${answer.results.filter((q) => q.descriptor === r.descriptor).length > 1 ? ` (${r.harmonics})` : ''}`;
    const g = s('g', { 'data-descriptor': r.descriptor, 'data-harmonics': r.harmonics, class: 'series' }, svg);
    s('polyline', { points: pts.map((p) => p.join(',')).join(' '), fill: 'none', stroke: c, 'stroke-width': 2 }, g);
    for (const [k, p] of pts.entries()) {
      const dot = s('circle', { cx: p[0], cy: p[1], r: 3, fill: c }, g);
      s('title', { text: `${name}: ${Math.round(r.pooled.top1_by_noise[k] * 100)}% at ${num(noise[k], 3)}% noise` }, dot);
    }
    const ly = T + 8 + i * 16;
    s('line', { x1: W - R + 12, y1: ly, x2: W - R + 30, y2: ly, stroke: c, 'stroke-width': 2 }, svg);
    s('text', { x: W - R + 36, y: ly + 4, 'font-size': 11, fill: '#1f2933', text: name }, svg);
  });
}

const pct = (x) => `${Math.round(x * 1000) / 10}%`;

export function initLibrary() {
  const requests = new Requests($('#compare-progress'));
  $('#compare-run').addEventListener('click', async () => {
    const noise = $('#compare-noise').value.split(/[\s,;]+/).filter(Boolean).map(Number);
    if (!noise.length || noise.some((x) => !Number.isFinite(x) || x < 0)) return showError('Noise levels: a list of percentages, e.g. 0, 1, 2, 5.');
    const harmonics = $('#compare-harmonics').value.split(/[\s,;]+/).filter(Boolean).map(Number);
    if (!harmonics.length || harmonics.some((x) => !Number.isInteger(x) || x < 1)) return showError('Harmonics: whole numbers, e.g. 3 or 3, 5.');
    const options = {
      harmonics,
      cases: Math.round(numberValue($('#compare-cases'), 2)),
      seed: Math.round(numberValue($('#compare-seed'), 1)),
      noise,
    };
    const button = $('#compare-run');
    button.disabled = true;
    requests.newTask();
    const answer = await requests.call('/api/compare', { options }, { what: 'comparing the descriptors' });
    button.disabled = false;
    if (!answer) return;
    clearMessage();
    drawChart(answer);
    const tb = clear($('#compare-table tbody'));
    for (const r of answer.results) {
      tb.append(h('tr', { 'data-descriptor': r.descriptor }, h('td', {}, r.descriptor), h('td', {}, r.harmonics),
        h('td', {}, pct(r.pooled.top1)), h('td', {}, pct(r.closure_aware.top1)), h('td', {}, pct(r.pooled.top10)),
        h('td', {}, num(r.pooled.contrast, 3))));
    }
    $('#compare-chart').dataset.cases = answer.cases;
  });
}
