// What the Path and Synthesis pages share: a mechanism's frames from the engine, its
// dimensions as a list, and the downloads of a selected design.

import { h, clear, num, deg, pointText, api, call, showError, setDownload, disableDownload } from './util.js';

const framesCache = new Map();

/** The /api/mechanism/frames document of `doc` (asked once per mechanism), or null. */
export function framesOf(doc, { quiet = false } = {}) {
  const key = JSON.stringify(doc);
  if (!framesCache.has(key)) {
    framesCache.set(key, api('/api/mechanism/frames', { mechanism: doc, frames: 120 }).catch((e) => {
      framesCache.delete(key);
      if (!quiet) showError(e.message, '/api/mechanism/frames');
      return null;
    }));
  }
  return framesCache.get(key);
}

/** A transmission angle range in degrees. */
export function transmissionText(frames) {
  const t = frames && frames.transmission_angle;
  return t ? `${deg(t[0]).toFixed(1)}°–${deg(t[1]).toFixed(1)}°` : '—';
}

/** The dimensions of a mechanism document as a definition list. */
export function showDims(dl, doc, extra = []) {
  clear(dl);
  const rows = [];
  switch (doc.type) {
    case 'four-bar':
      rows.push(['fixed pivot A0', pointText(doc.ground[0])], ['fixed pivot B0', pointText(doc.ground[1])],
        ['crank A0A', num(doc.crank)], ['coupler AB', num(doc.coupler)], ['rocker B0B', num(doc.rocker)],
        ['ground A0B0', num(Math.hypot(doc.ground[1][0] - doc.ground[0][0], doc.ground[1][1] - doc.ground[0][1]))],
        ['coupler point (u, v)', pointText(doc.coupler_point)], ['Grashof', doc.grashof], ['circuit', doc.circuit]);
      break;
    case 'crank':
      rows.push(['pivot', pointText(doc.center)], ['radius', num(doc.radius)]);
      break;
    case 'rocker':
      rows.push(['pivot', pointText(doc.center)], ['radius', num(doc.radius)],
        ['swing', `${num(deg(doc.angles[0]), 4)}° to ${num(deg(doc.angles[1]), 4)}°`]);
      break;
    case 'slider':
      rows.push(['line point', pointText(doc.point)], ['direction', pointText(doc.direction)],
        ['stroke', `${num(doc.extent[0])} to ${num(doc.extent[1])}`]);
      break;
    case 'trammel':
      rows.push(['centre', pointText(doc.center)], ['semi-axes', `${num(doc.semi_axes[0])}, ${num(doc.semi_axes[1])}`],
        ['axis angle', `${num(deg(doc.angle), 4)}°`]);
      break;
    case 'conic-generator':
      rows.push(['conic', doc.conic], ['origin', pointText(doc.origin)], ['angle', `${num(deg(doc.angle), 4)}°`],
        ['scale', num(doc.scale)], ['range', doc.range ? `${num(doc.range[0])} to ${num(doc.range[1])}` : '—']);
      if (doc.beta !== undefined) rows.push(['β', num(doc.beta)]);
      break;
    default:
      rows.push(['type', doc.type]);
  }
  for (const [k, v] of [...rows, ...extra]) dl.append(h('dt', {}, k), h('dd', {}, String(v)));
}

/** A download name with `-edited` before its extension. */
const editedName = (name) => name.replace(/(\.[a-z]+)$/i, '-edited$1');

/**
 * The four download links of a design: the answer as JSON, the drawing as SVG, the curve as
 * CSV and the mechanism with the task's points as DXF (asked of /api/export/dxf when
 * clicked; `state().points`, the task). While the design is
 * edited (`edited(e)`, an edit of LinkageEditor.edited()) they give the edited mechanism:
 * its document as JSON, its curve, its linkage's DXF, each link labelled "edited" (its
 * text, its `data-edited` and its file name).
 */
export function wireDownloads({ json, svg, csv, dxf }, state) {
  const links = [json, svg, csv, dxf];
  const texts = links.map((a) => a.textContent);
  const names = links.map((a) => a.getAttribute('download'));
  let current = { answer: null, doc: null, frames: null };
  let edit = null;
  const refreshSvg = () => {
    if (state().plot && state().doc) setDownload(svg, state().plot.serialize(), 'image/svg+xml');
  };
  for (const kind of ['mousedown', 'focus', 'click']) svg.addEventListener(kind, refreshSvg);
  /** What the DXF is drawn from: the edited linkage, or the design as found. */
  const drawn = () => (edit ? edit.mechanism : state().doc);
  dxf.addEventListener('click', async (e) => {
    const doc = drawn();
    if (!doc) return e.preventDefault();
    const points = state().points || [];
    const body = points.length ? { mechanism: doc, points } : { mechanism: doc };
    const key = JSON.stringify(body);
    if (dxf.dataset.url && dxf.dataset.for === key) return; // ready: the browser downloads it
    e.preventDefault();
    dxf.classList.add('pending');
    const answer = await call('/api/export/dxf', body);
    dxf.classList.remove('pending');
    if (!answer || typeof answer.dxf !== 'string') return;
    if (JSON.stringify(drawn()) !== JSON.stringify(doc)) return;
    setDownload(dxf, answer.dxf, 'application/dxf');
    dxf.dataset.for = key;
    dxf.click();
  });
  const fill = () => {
    const { answer, doc } = current;
    const frames = edit ? edit.frames : current.frames;
    links.forEach((a, k) => {
      a.textContent = edit ? `${texts[k]} (edited)` : texts[k];
      a.setAttribute('download', edit ? editedName(names[k]) : names[k]);
      a.dataset.edited = String(Boolean(edit));
    });
    if (edit) setDownload(json, JSON.stringify(edit.document, null, 2), 'application/json');
    else if (answer) setDownload(json, JSON.stringify(answer, null, 2), 'application/json');
    else disableDownload(json);
    if (frames) {
      const text = 'x,y\n' + frames.curve.map((p) => `${p[0]},${p[1]}`).join('\n') + '\n';
      setDownload(csv, text, 'text/csv');
      refreshSvg();
    } else {
      disableDownload(csv);
      disableDownload(svg);
    }
    disableDownload(dxf);
    delete dxf.dataset.for;
    if (doc) dxf.classList.remove('disabled');
  };
  return {
    /** Sets the links for the answer `answer`, design `doc` and its `frames`. */
    update(answer, doc, frames) {
      current = { answer, doc, frames };
      edit = null;
      fill();
    },
    /** The design's edit (LinkageEditor.edited()), or null for the design as found. */
    edited(e) {
      if (!e && !edit) return;
      if (e && edit && e.frames === edit.frames) return;
      edit = e;
      if (current.doc) fill();
    },
  };
}
