// The example picker of New solve: every example of examples/catalog.json (GET /api/v1/examples)
// with one line on what it shows and one on what to expect, so that a solve's outcome (the
// paper's cycle falls on rough terrain here; the survival cycle walks) is known before it runs.

import { el } from './dom.js';

// examples: the catalogue's entries; onPick(entry) when one is chosen. Returns {node, select(file)}:
// select marks an entry as the starting point without calling onPick ("" for none). The Sweeps
// view uses it for the catalogue's sweeps (its own id and legend).
export function examplePicker(examples, onPick, { id: pickerId = 'example-picker', legend = 'Start from an example' } = {}) {
  const list = el('div', { class: 'example-list' });
  const boxes = new Map();
  for (const entry of examples) {
    const id = `${pickerId}-${entry.file.replace(/\.json$/, '')}`;
    const radio = el('input', { type: 'radio', name: pickerId, id, value: entry.file });
    radio.addEventListener('change', () => { if (radio.checked) onPick(entry); });
    boxes.set(entry.file, radio);
    list.append(el('label', { for: id, class: 'example', dataset: { example: entry.file } },
      radio,
      el('span', { class: 'example-text' },
        el('strong', { text: entry.title }),
        el('span', { class: 'example-shows', text: entry.shows }),
        el('span', { class: 'example-expect', text: `What to expect: ${entry.expect}` }),
        el('code', { class: 'example-file', text: `examples/${entry.file}` }))));
  }
  const node = el('fieldset', { id: pickerId, class: 'examples' }, el('legend', { text: legend }), list);
  node.hidden = examples.length === 0;
  return {
    node,
    select(file) {
      for (const [f, radio] of boxes) radio.checked = f === file;
    },
  };
}
