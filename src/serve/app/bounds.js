// The design bounds of the path and motion forms: one fieldset per form (ids `PREFIX-bound-*`),
// read into exactly the option names the engine's task layer accepts (`max_link_ratio`,
// `pivots_in`, `grashof`, `min_transmission`, `types`), and each result's active bounds shown.

import { $, h } from './util.js';

const GRASHOF = ['crank-rocker', 'double-crank', 'double-rocker', 'rocker-crank', 'triple-rocker', 'change-point'];

/** What each form's types field suggests. */
const TYPES_HINT = { path: 'four-bar, crank, ...', motion: 'four-bar, six-bar, ...' };

/**
 * The bound fields, one definition for both forms: the id suffix, the label and the
 * control. The ids (`PREFIX-bound-NAME`) are those the project file keeps.
 */
const FIELDS = [
  { name: 'ratio', label: 'Longest / shortest link at most', control: () => h('input', { type: 'number', min: 1, step: 'any', placeholder: 'free' }) },
  { name: 'box', label: 'Fixed pivots in box', control: () => h('input', { type: 'text', placeholder: 'x0, y0, x1, y1' }) },
  {
    name: 'grashof', label: 'Grashof classes',
    control: () => h('select', { multiple: true, size: 3 }, GRASHOF.map((g) => h('option', { value: g }, g))),
  },
  { name: 'transmission', label: 'Least transmission angle (°)', control: () => h('input', { type: 'number', min: 0, max: 90, step: 'any', placeholder: 'free' }) },
  { name: 'types', label: 'Types', control: (prefix) => h('input', { type: 'text', placeholder: TYPES_HINT[prefix] }) },
];

/** Fills the form `prefix`'s empty `#PREFIX-bounds` with its summary and bound fields. */
export function buildBounds(prefix) {
  const box = $(`#${prefix}-bounds`);
  box.append(h('summary', {}, 'Design bounds'));
  for (const f of FIELDS) {
    const control = f.control(prefix);
    control.id = `${prefix}-bound-${f.name}`;
    box.append(h('label', {}, f.label, control));
  }
}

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
