// The form's fields by JSON pointer: builders for labelled inputs and groups, reading and writing
// numbers, and showing errors ({pointer, message}) next to the field they name, or in a box of
// their own when no shown field has that pointer.

import { clear, el } from '../dom.js';
import { schemaAt } from '../schema.js';

export const num = (attrs = {}) => el('input', { type: 'number', step: 'any', inputmode: 'decimal', ...attrs });
export const select = (options, attrs = {}) => el('select', attrs, options.map(([value, text]) => el('option', { value, text })));
// A select of the values the served schema allows at `pointer` (its enum, in its order), each
// shown by its label in `labels` (else as it is).
export const enumSelect = (schema, pointer, labels, attrs = {}) =>
  select(schemaAt(schema, pointer).enum.map((value) => [value, labels[value] ?? value]), attrs);
export const setNum = (input, v) => { input.value = v === undefined || v === null ? '' : String(v); };
export const readNum = (input) => (input.value.trim() === '' ? null : Number(input.value));
export const readList = (input) => input.value.split(/[\s,;]+/).filter(Boolean).map((s) => {
  const v = Number(s);
  return Number.isFinite(v) ? v : null;
});

export function isObject(v) {
  return v !== null && typeof v === 'object' && !Array.isArray(v);
}

export class FieldSet {
  // onEdit(pointer): a field the user changed.
  constructor(onEdit) {
    this.fields_ = new Map();  // JSON pointer -> {wrap, input, error, hint}
    this.onEdit_ = onEdit;
    this.count_ = 0;
  }

  // A labelled input for `pointer`. `live` false: the caller reacts to its changes itself.
  field(pointer, label, input, hint = '', { live = true } = {}) {
    const id = `f${++this.count_}`;
    input.id = id;
    input.dataset.pointer = pointer;
    const error = el('p', { class: 'field-error', id: `${id}-error`, 'aria-live': 'polite', hidden: true });
    const hintNode = el('p', { class: 'hint', id: `${id}-hint`, text: hint });
    input.setAttribute('aria-describedby', `${id}-hint ${id}-error`);
    const wrap = el('div', { class: 'field', dataset: { pointer } }, el('label', { for: id, text: label }), input, hintNode, error);
    this.fields_.set(pointer, { wrap, input, error, hint: hintNode });
    if (live) input.addEventListener('change', () => this.onEdit_(pointer));
    return wrap;
  }

  // A group of inputs under one pointer (Q, R, the pinned states): the group shows array-level errors.
  group(pointer, legend, body, hint = '') {
    const error = el('p', { class: 'field-error', 'aria-live': 'polite', hidden: true });
    const wrap = el('fieldset', { class: 'group', dataset: { pointer } }, el('legend', { text: legend }),
      body, hint ? el('p', { class: 'hint', text: hint }) : null, error);
    this.fields_.set(pointer, { wrap, input: wrap.querySelector('input,select'), error });
    return wrap;
  }

  input(pointer) {
    return this.fields_.get(pointer)?.input;
  }

  // Forgets the fields whose pointer `drop` accepts (a model's, before the next model's are built).
  forget(drop) {
    for (const key of [...this.fields_.keys()]) if (drop(key)) this.fields_.delete(key);
  }

  // The shown field for `pointer`, else for the nearest enclosing pointer that has one.
  fieldFor(pointer) {
    for (let p = pointer; p; p = p.slice(0, p.lastIndexOf('/'))) {
      const f = this.fields_.get(p);
      if (f && !f.wrap.hidden && !f.wrap.closest('[hidden]')) return f;
    }
    return null;
  }

  clearErrors() {
    for (const f of this.fields_.values()) {
      f.error.hidden = true;
      f.error.textContent = '';
      f.wrap.classList.remove('invalid');
      if (f.input) f.input.removeAttribute('aria-invalid');
    }
  }

  // Shows each error at its field (one message per field); origin: 'client' | 'server'. Errors
  // with no shown field go to `loose`, as a list (every error, when `toFields` is false).
  // Returns the first field that shows an error.
  show(errors, origin, loose, { only = null, toFields = true } = {}) {
    let first = null;
    const unplaced = [];
    for (const e of errors) {
      // Before a first check, only the errors of (or inside) the fields the user changed.
      if (only && ![...only].some((t) => e.pointer === t || e.pointer.startsWith(`${t}/`))) continue;
      const f = toFields ? this.fieldFor(e.pointer) : null;
      if (!f) {
        unplaced.push(e);
        continue;
      }
      if (!f.error.hidden) continue;
      f.error.textContent = f === this.fields_.get(e.pointer) ? e.message : `${e.pointer}: ${e.message}`;
      f.error.hidden = false;
      f.error.dataset.origin = origin;
      f.wrap.classList.add('invalid');
      if (f.input) f.input.setAttribute('aria-invalid', 'true');
      if (!first) first = f;
    }
    if (unplaced.length > 0) {
      loose.append(el('p', { text: origin === 'server' ? 'The server rejected the problem:' : 'Please fix:' }),
        el('ul', {}, unplaced.map((e) => el('li', {}, el('code', { text: e.pointer || '(document)' }), ' ', e.message))));
      loose.hidden = false;
      loose.dataset.origin = origin;
    }
    return first;
  }
}

// Empties an error box.
export function clearBox(box) {
  box.hidden = true;
  clear(box);
}
