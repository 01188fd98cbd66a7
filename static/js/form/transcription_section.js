// The form's transcription section: knots, foot clearance, the durations' ratio, the coarser meshes
// solved first, pinned states.
// Fields of the problem's transcription that the form does not show are kept.

import { clear, el } from '../dom.js';
import { defaultsAt, rangeText, schemaAt } from '../schema.js';
import { isObject, num, readList, readNum, setNum } from './fields.js';

const PINNED = '/transcription/pinned_states';

export function transcriptionSection(fields, schema, onEdit) {
  const knots = num({ name: 'knots', step: '1', min: '4', inputmode: 'numeric' });
  const clearance = el('input', { type: 'checkbox', name: 'clearance' });
  const margin = num({ name: 'clearance_margin' });
  const ratio = num({ name: 'max_duration_ratio' });
  const meshes = el('input', { type: 'text', name: 'mesh_refinement', placeholder: 'none', inputmode: 'numeric' });
  const pinnedBox = el('div', { class: 'checks' });
  const range = (pointer) => rangeText(schemaAt(schema, pointer));
  const node = el('fieldset', {}, el('legend', { text: 'Transcription' }),
    el('div', { class: 'grid' },
      fields.field('/transcription/knots', 'Knots N', knots, `${range('/transcription/knots')} intervals (the server may allow fewer)`),
      fields.field('/transcription/clearance', 'Foot clearance', clearance, 'enforce that no sample hits the ground early'),
      fields.field('/transcription/clearance_margin', 'Clearance margin', margin, `${range('/transcription/clearance_margin')}, in terrain units (rad, m)`),
      fields.field('/transcription/max_duration_ratio', 'Max duration ratio', ratio, `neighbouring intervals, ${range('/transcription/max_duration_ratio')}`),
      fields.field('/transcription/mesh_refinement', 'Coarser meshes first', meshes,
        'knot counts, increasing and below N, each solution starting the next (e.g. 24 for N = 80): fewer iterations on fine meshes')),
    fields.group(PINNED, 'Pinned states', pinnedBox,
      'held at the initial guess\'s value at the nominal post-impact knot (the SLIP example pins y and ydot, i.e. its apex)'));
  const boxes = () => [...pinnedBox.querySelectorAll('input')];

  return {
    node,
    // A box per state of `model`.
    show(model) {
      clear(pinnedBox);
      for (const name of model.state_names || []) {
        const box = el('input', { type: 'checkbox', id: `pin-${name}`, name: 'pinned_states', value: name });
        box.addEventListener('change', () => onEdit(PINNED));
        pinnedBox.append(el('label', { for: box.id }, box, name));
      }
    },
    fill(problem) {
      const pinned = Array.isArray(problem?.transcription?.pinned_states) ? problem.transcription.pinned_states : [];
      for (const box of boxes()) box.checked = pinned.includes(box.value);
      const t = { ...defaultsAt(schema, '/transcription'), ...(problem?.transcription || {}) };
      setNum(knots, t.knots);
      clearance.checked = t.clearance !== false;
      setNum(margin, t.clearance_margin);
      setNum(ratio, t.max_duration_ratio);
      meshes.value = Array.isArray(t.mesh_refinement) ? t.mesh_refinement.join(', ') : '';
    },
    // `base`: the problem the form edits; `model`'s states name the pinned ones (a described robot
    // not yet described keeps the problem's).
    build(problem, base, model) {
      problem.transcription = {
        ...(isObject(base.transcription) ? base.transcription : {}),
        knots: readNum(knots), clearance: clearance.checked, clearance_margin: readNum(margin), max_duration_ratio: readNum(ratio),
      };
      // Sent only when given, as in the examples.
      const coarser = readList(meshes);
      if (coarser.length > 0) problem.transcription.mesh_refinement = coarser;
      else delete problem.transcription.mesh_refinement;
      // Sent when a state is ticked or the problem had the field; otherwise left out, as in the examples.
      const pinned = boxes().filter((b) => b.checked).map((b) => b.value);
      if (!model.state_names) return;
      if (pinned.length > 0 || Array.isArray(base.transcription?.pinned_states)) problem.transcription.pinned_states = pinned;
      else delete problem.transcription.pinned_states;
    },
  };
}
