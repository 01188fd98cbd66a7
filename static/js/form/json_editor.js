// The two views of the problem the form edits: the fields, and the same problem as JSON text (the
// request body of POST /api/v1/solves). Switching from the text to the fields reads the text;
// fields the form does not show are kept.

import { el } from '../dom.js';
import { isObject } from './fields.js';

// fieldsBox: the fields' panel. text(): the problem as the fields say it, as JSON text (null when
// the fields cannot say it; text() shows why).
// read(problem): the fields take a parsed problem. refuse(message): the text cannot be read.
// switched(): after either switch.
export function jsonEditor(fieldsBox, { text, read, refuse, switched }) {
  const formTab = el('button', { type: 'button', role: 'tab', id: 'tab-form', 'aria-selected': 'true', 'aria-controls': 'problem-form-fields', text: 'Form' });
  const jsonTab = el('button', { type: 'button', role: 'tab', id: 'tab-json', 'aria-selected': 'false', 'aria-controls': 'problem-json', text: 'Edit as JSON' });
  const textarea = el('textarea', { id: 'problem-json-text', rows: 28, spellcheck: 'false', 'aria-label': 'Problem JSON', 'aria-describedby': 'json-errors' });
  const errors = el('div', { id: 'json-errors', class: 'field-error', 'aria-live': 'polite', hidden: true });
  const panel = el('div', { id: 'problem-json', role: 'tabpanel', 'aria-labelledby': 'tab-json', hidden: true },
    el('p', { class: 'hint', text: 'The same problem as JSON (the request body of POST /api/v1/solves). Fields the form does not show are kept.' }),
    textarea, errors);
  const tabs = el('div', { class: 'tabs', role: 'tablist', 'aria-label': 'Problem editor' }, formTab, jsonTab);
  let mode = 'form';

  // Returns false when the text cannot become fields (the mode stays).
  function setMode(next) {
    if (next === mode) return true;
    if (next === 'json') {
      const value = text();
      if (value === null) return false;
      textarea.value = value;
    } else {
      let parsed;
      try {
        parsed = JSON.parse(textarea.value);
      } catch (e) {
        refuse(`is not valid JSON: ${e.message}`);
        return false;
      }
      if (!isObject(parsed)) {
        refuse('must be an object');
        return false;
      }
      read(parsed);
    }
    mode = next;
    fieldsBox.hidden = mode !== 'form';
    panel.hidden = mode !== 'json';
    formTab.setAttribute('aria-selected', String(mode === 'form'));
    jsonTab.setAttribute('aria-selected', String(mode === 'json'));
    switched();
    return true;
  }
  formTab.addEventListener('click', () => setMode('form'));
  jsonTab.addEventListener('click', () => setMode('json'));
  for (const tab of [formTab, jsonTab]) {
    tab.addEventListener('keydown', (e) => {
      if (e.key === 'ArrowRight' || e.key === 'ArrowLeft') {
        const other = tab === formTab ? jsonTab : formTab;
        other.focus();
        other.click();
      }
    });
  }

  return {
    tabs,
    panel,
    errors,
    textarea,
    mode: () => mode,
    // The text again from the fields (after a reset), when the JSON view is shown.
    refresh() {
      const value = mode === 'json' ? text() : null;
      if (value !== null) textarea.value = value;
    },
    // The JSON view's problem: {problem, text}, or {parseError} when the text is not JSON.
    current() {
      try {
        return { problem: JSON.parse(textarea.value), text: textarea.value };
      } catch (e) {
        return { parseError: e.message, text: textarea.value };
      }
    },
  };
}
