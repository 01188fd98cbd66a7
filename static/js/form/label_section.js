// The form's label: an optional name for the solve, shown in the lists and in Compare.

import { el } from '../dom.js';

export function labelSection(fields, schema) {
  const limit = schema.properties.label.maxLength;  // the server's, in characters
  const label = el('input', { type: 'text', name: 'label', maxlength: String(limit), spellcheck: 'false',
    placeholder: 'e.g. paper, K = 5' });
  const node = el('div', { class: 'grid wide' }, fields.field('/label', 'Label (optional)', label,
    `a name for this solve in the lists and in Compare; up to ${limit} characters, stored with the problem`));
  return {
    node,
    fill(problem) {
      label.value = typeof problem?.label === 'string' ? problem.label : '';
    },
    build(problem) {
      if (label.value.trim() !== '') problem.label = label.value.trim();
      else delete problem.label;
    },
  };
}
