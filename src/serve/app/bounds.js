// The design bounds of the path and motion forms: one fieldset per form (ids `PREFIX-bound-*`),
// read into exactly the option names the engine's task layer accepts (`max_link_ratio`,
// `pivots_in`, `grashof`, `min_transmission`, `types`), and each result's active bounds shown.

import { $ } from './util.js';

/** The bounds given in the form `prefix` (`path`, `motion`) as task options, only those
 * filled in; throws an Error naming the field when one cannot be read. */
export function boundsOptions(prefix) {
  const options = {};
  const text = (name) => $(`#${prefix}-bound-${name}`).value.trim();
  const number = (name, label) => {
    const t = text(name);
    if (!t) return undefined;
    const x = Number(t);
    if (!Number.isFinite(x)) throw new Error(`${label} must be a number, got “${t}”.`);
    return x;
  };
  const ratio = number('ratio', 'The longest-to-shortest link ratio');
  if (ratio !== undefined) options.max_link_ratio = ratio;
  const box = text('box');
  if (box) {
    const r = box.split(/[\s,;]+/).map(Number);
    if (r.length !== 4 || r.some((x) => !Number.isFinite(x))) throw new Error('The pivot box takes four numbers: x0, y0, x1, y1.');
    options.pivots_in = r;
  }
  const grashof = [...$(`#${prefix}-bound-grashof`).selectedOptions].map((o) => o.value);
  if (grashof.length) options.grashof = grashof;
  const transmission = number('transmission', 'The least transmission angle');
  if (transmission !== undefined) options.min_transmission = transmission;
  const types = text('types');
  if (types) options.types = types.split(/[\s,;]+/).filter(Boolean);
  return options;
}

/** The option names of a result's active bounds (`design.active`), as the page shows them. */
const LABELS = { max_link_ratio: 'link ratio', pivots_in: 'pivot box', min_transmission: 'transmission' };

/** Text for the bounds a result is at the limit of (its `design.active`), '—' for none. */
export function activeText(design) {
  const active = (design && design.active) || [];
  return active.length ? active.map((a) => LABELS[a] || a).join(', ') : '—';
}
