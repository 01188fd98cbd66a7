// The submit form: the common fields of a problem by section (form/*_section.js: model, terrain,
// objective and weights, transcription, settings), an "edit as JSON" view of the same problem
// (form/json_editor.js), client-side checks against the problem schema the server publishes
// (validate.js), and the server's problem+json errors shown next to the field that
// errors[0].pointer names. A robot described by the user is edited as the JSON of its model
// (form/model_section.js); the sections that depend on what it is (terrain, weights, pinned
// states) are built again once the server has described it.

import { api, ApiError } from './api.js';
import { el } from './dom.js';
import { defaultProblem, exampleProblem } from './defaults.js';
import { examplePicker } from './examples.js';
import { validateProblem } from './validate.js';
import { clearBox, FieldSet } from './form/fields.js';
import { jsonEditor } from './form/json_editor.js';
import { labelSection } from './form/label_section.js';
import { modelSection } from './form/model_section.js';
import { settingsSection } from './form/settings_section.js';
import { terrainSection } from './form/terrain_section.js';
import { transcriptionSection } from './form/transcription_section.js';
import { weightsSection } from './form/weights_section.js';

export async function mountForm(view, ctx, params) {
  const [models, schema] = await Promise.all([ctx.models(), ctx.problemSchema()]);
  if (models.length === 0) throw new Error('the server has no registered models');
  // Only examples of models this server has.
  const examples = (await ctx.examples()).examples.filter((e) => models.some((m) => m.name === e.problem?.model?.name));

  let base = null;        // the problem the form edits; keeps fields the form does not show
  let source = 'defaults';
  if (params.from) {
    try {
      const result = await api.result(params.from);
      base = structuredClone(result.problem);
      source = `solve ${params.from}`;
    } catch (e) {
      source = `defaults (could not load solve ${params.from}: ${e.message})`;
    }
  }
  const first = base && models.find((m) => m.name === base?.model?.name) ? base.model.name : models[0].name;
  if (!base) base = defaultProblem(models.find((m) => m.name === first), examples, schema);
  // The example the form starts from (none when it starts from a solve).
  let picked = params.from ? null : examples.find((e) => e.problem.model.name === first) || null;

  let submitted = false;  // after the first check or submit, every error shows; before, only those of touched fields
  const touched = new Set();
  const fields = new FieldSet((pointer) => {
    touched.add(pointer);
    liveCheck();
  });

  // ---- The form ---------------------------------------------------------------------------
  const label = labelSection(fields, schema);
  const model = modelSection(fields, models, {
    edited: () => {
      touched.add('/model');
      describe(build()).then(liveCheck);
    },
  });
  const terrain = terrainSection(fields, schema, () => liveCheck());
  const weights = weightsSection(fields, schema);
  const transcription = transcriptionSection(fields, schema, (pointer) => {
    touched.add(pointer);
    liveCheck();
  });
  const settings = settingsSection(fields, schema);
  const sections = [label, model, terrain, weights, transcription, settings];

  const generalError = el('div', { class: 'error-box', role: 'alert', hidden: true, id: 'form-error' });
  const submitButton = el('button', { type: 'submit', id: 'submit-solve', text: 'Submit solve' });
  const checkButton = el('button', { type: 'button', class: 'secondary', id: 'check-problem', text: 'Check' });
  const resetButton = el('button', { type: 'button', class: 'secondary', text: 'Reset to defaults' });
  const checkStatus = el('span', { class: 'ok-text', id: 'check-status', role: 'status' });
  const fieldsBox = el('div', { id: 'problem-form-fields', role: 'tabpanel', 'aria-labelledby': 'tab-form' },
    sections.map((s) => s.node));
  const editor = jsonEditor(fieldsBox, {
    text: () => {
      const problem = build();
      if (problem.model !== undefined) return JSON.stringify(problem, null, 2);
      clearErrors();
      showErrors(model.errors().errors, 'client');  // the model editor's JSON does not parse
      return null;
    },
    read: (parsed) => {
      base = parsed;
      fill(parsed);
    },
    refuse: (message) => {
      clearErrors();
      showErrors([{ pointer: '', message }], 'client');
    },
    switched: () => clearErrors(),
  });

  const picker = examplePicker(examples, (entry) => {
    picked = entry;
    base = exampleProblem(entry, models.find((m) => m.name === entry.problem.model.name));
    fill(base);
    editor.refresh();
    sourceNote.textContent = `Starting from examples/${entry.file}.`;
    submitted = false;
    touched.clear();
    clearErrors();
  });
  const sourceNote = el('span', { class: 'hint', id: 'form-source', text: picked ? `Starting from examples/${picked.file}.` : `Starting from ${source}.` });
  const form = el('form', { id: 'problem-form', novalidate: true },
    editor.tabs, generalError, fieldsBox, editor.panel,
    el('div', { class: 'actions' }, submitButton, checkButton, resetButton, checkStatus, sourceNote));

  view.append(el('section', { class: 'card form-card' },
    el('div', { class: 'card-head' }, el('h2', { text: 'New solve' })),
    el('p', { class: 'hint', text: 'One direct-collocation program for the nominal cycle, K one-step trajectories on sampled terrain and the periodic LQR cost-to-go (the paper, eqs. 7-21).' }),
    picker.node,
    form));
  picker.select(picked ? picked.file : '');

  // ---- Problem <-> form -----------------------------------------------------------------------
  // Resolves when a described robot's sections are built for it (at once for other models).
  function fill(problem) {
    const chosen = model.choose(problem);
    for (const s of [terrain, weights, transcription]) s.show(chosen);
    for (const s of sections) s.fill(problem, chosen);
    return model.editing() ? describe(problem) : Promise.resolve();
  }

  // Asks what the edited robot is; then the sections that depend on it are built again, with the
  // values of `keep` (the problem being filled, or the form's own).
  async function describe(keep) {
    if (!(await model.describe())) return;
    const chosen = model.current();
    for (const s of [terrain, weights, transcription]) {
      s.show(chosen);
      s.fill(keep, chosen);
    }
  }

  function build() {
    const chosen = model.current();
    const problem = structuredClone(base);
    model.build(problem, chosen);
    terrain.build(problem, chosen);
    weights.build(problem, chosen);
    settings.build(problem, base);
    transcription.build(problem, base, chosen);
    if (!problem.initial_guess) problem.initial_guess = { type: 'passive' };
    label.build(problem);
    return problem;
  }

  // ---- Errors ---------------------------------------------------------------------------------
  function clearErrors() {
    checkStatus.textContent = '';
    fields.clearErrors();
    clearBox(generalError);
    clearBox(editor.errors);
  }

  // errors: [{pointer, message}]; origin: 'client' | 'server'. Returns the first field shown.
  function showErrors(errors, origin, { only = null } = {}) {
    const json = editor.mode() === 'json';
    return fields.show(errors, origin, json ? editor.errors : generalError, { only, toFields: !json });
  }

  // The schema's errors and the relations between fields (validate.js, for the model as it is
  // described), and what the model editor knows of its model.
  function check(problem) {
    const chosen = model.current();
    const known = models.map((m) => (m.name === chosen.name ? chosen : m));
    const errors = validateProblem(problem, known, schema);
    const own = model.errors();
    if (own.replace) return [...own.errors, ...errors.filter((e) => !e.pointer.startsWith('/model'))];
    const covered = (o) => errors.some((e) => e.pointer === o.pointer || e.pointer.startsWith(`${o.pointer}/`));
    return [...own.errors.filter((o) => !covered(o)), ...errors];
  }

  function liveCheck() {
    clearErrors();
    showErrors(check(build()), 'client', { only: submitted ? null : touched });
  }

  // The problem to send ({problem, text}: text when it comes from the JSON view), or null after
  // showing why not.
  function clientCheck() {
    clearErrors();
    const { problem, text, parseError } = editor.mode() === 'form' ? { problem: build(), text: null } : editor.current();
    if (parseError) {
      showErrors([{ pointer: '', message: `is not valid JSON: ${parseError}` }], 'client');
      return null;
    }
    const errors = editor.mode() === 'form' ? check(problem) : validateProblem(problem, models, schema);
    if (errors.length > 0) {
      const f = showErrors(errors, 'client');
      if (f && f.input) f.input.focus();
      else if (editor.mode() === 'json') editor.textarea.focus();
      return null;
    }
    return { problem, text };
  }

  // ---- Events ---------------------------------------------------------------------------------
  model.select.addEventListener('change', () => {
    base = defaultProblem(model.current(), examples, schema);
    picked = examples.find((e) => e.problem.model.name === model.current().name) || null;
    picker.select(picked ? picked.file : '');
    sourceNote.textContent = picked ? `Starting from examples/${picked.file}.` : 'Starting from defaults.';
    fill(base).then(liveCheck);
  });
  resetButton.addEventListener('click', () => {
    // Back to the example picked (or the model's first), as it is in examples/.
    base = picked && picked.problem.model.name === model.current().name
      ? exampleProblem(picked, model.current()) : defaultProblem(model.current(), examples, schema);
    fill(base);
    editor.refresh();
    submitted = false;
    touched.clear();
    clearErrors();
  });
  checkButton.addEventListener('click', () => {
    submitted = true;
    checkStatus.textContent = clientCheck() ? 'The problem passes the client-side checks.' : '';
  });

  form.addEventListener('submit', async (event) => {
    event.preventDefault();
    submitted = true;
    const checked = clientCheck();
    if (!checked) return;
    submitButton.disabled = true;
    submitButton.textContent = 'Submitting…';
    try {
      const job = await api.submitSolve(checked.text !== null ? checked.text : checked.problem);
      ctx.navigate(`#/solves/${job.id}`);
    } catch (e) {
      clearErrors();
      if (e instanceof ApiError) {
        const pointer = e.pointer;
        const raw = e.problem.errors?.[0]?.detail || e.problem.detail || e.message;
        const message = pointer && raw.startsWith(`${pointer} `) ? raw.slice(pointer.length + 1) : raw;
        const f = showErrors([{ pointer: pointer ?? '', message: pointer === null ? `${e.problem.title || 'Error'}: ${message}` : message }], 'server');
        if (f && f.input) f.input.focus();
      } else {
        showErrors([{ pointer: '', message: e.message }], 'server');
      }
    } finally {
      submitButton.disabled = false;
      submitButton.textContent = 'Submit solve';
    }
  });

  await fill(base);
  return () => model.stop();
}
