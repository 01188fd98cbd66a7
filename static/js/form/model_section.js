// The form's model section: the model by name, and then either its parameters (from the registry,
// GET /api/v1/models) and input limits, or, for a family of kind "description" (planar_robot: a
// robot described by its links or a URDF document), the JSON of its `model` object. What a
// described model is (its states and inputs, units, limits, terrain) comes from
// POST /api/v1/models/describe, asked as it is edited; with the answer, current() says what a
// parameter family's registry entry says.

import { api, ApiError } from '../api.js';
import { clear, el } from '../dom.js';
import { fmt } from '../schema.js';
import { num, readNum, select, setNum } from './fields.js';

const DESCRIBE_AFTER_MS = 400;  // after the last keystroke

// edited(): the described model's JSON was edited and the pause after it is over.
export function modelSection(fields, models, { edited }) {
  const nameSelect = select(models.map((m) => [m.name, m.name]), { name: 'model' });
  const description = el('p', { class: 'hint' });
  const parameterHead = el('h4', { text: 'Parameters' });
  const parameterBox = el('div', { class: 'grid' });
  const lower = num({ name: 'input_lower' }), upper = num({ name: 'input_upper' });
  const limitBox = el('div', { class: 'grid', id: 'input-limit-fields' },
    fields.field('/model/input_limits/0', 'Input lower limit', lower),
    fields.field('/model/input_limits/1', 'Input upper limit', upper));
  const text = el('textarea', { name: 'model_json', rows: 18, spellcheck: 'false' });
  const editor = fields.field('/model', 'Model description (JSON)', text,
    'The robot\'s links (or a URDF document), actuators, feet, relabelling, guard and phase, as in the examples; ' +
    'checked against the model\'s schema as you type, and described by the server.', { live: false });
  const status = el('p', { class: 'hint', id: 'model-status', role: 'status' });
  const node = el('fieldset', {}, el('legend', { text: 'Model' }),
    el('div', { class: 'grid' }, fields.field('/model/name', 'Model', nameSelect, '', { live: false })),
    description, parameterHead, parameterBox, limitBox, editor, status);

  const family = () => models.find((m) => m.name === nameSelect.value) || models[0];
  const isDescribed = (m) => m.kind === 'description';
  const parameterPointer = (p) => `/model/parameters/${p.name}`;
  // The server's description of the editor's JSON (null: not yet, or not a model: `refusal` says
  // why), and why the JSON does not parse (null when it does).
  let described = null, refusal = null, parseError = null;
  let asked = 0, timer = 0;

  function read() {
    try {
      parseError = null;
      return JSON.parse(text.value);
    } catch (e) {
      parseError = `is not valid JSON: ${e.message}`;
      return undefined;
    }
  }

  // The fields of `model`, in place of the previous model's.
  function show(model) {
    const editing = isDescribed(model);
    parameterHead.hidden = parameterBox.hidden = limitBox.hidden = editing;
    editor.hidden = status.hidden = !editing;
    fields.forget((key) => key.startsWith('/model/parameters/'));
    clear(parameterBox);
    description.textContent = model.description;
    if (editing) return;
    for (const p of model.parameters) {
      parameterBox.append(fields.field(parameterPointer(p), `${p.name} (${p.unit})`, num({ name: `param_${p.name}` }),
        `${p.description}; > ${fmt(p.exclusive_minimum)} and < ${fmt(p.exclusive_maximum)}; default ${fmt(p.default)}`));
    }
    lower.placeholder = String(model.input_limits[0]);
    upper.placeholder = String(model.input_limits[1]);
    // The limits' unit is the input's (N m for a torque, rad for the SLIP's angle of attack).
    const unit = model.input_units?.[0] || '';
    for (const [input, which] of [[lower, 'lower'], [upper, 'upper']]) {
      input.closest('.field').querySelector('label').textContent = `Input ${which} limit${unit ? ` (${unit})` : ''}`;
    }
  }

  text.addEventListener('input', () => {
    clearTimeout(timer);
    timer = setTimeout(edited, DESCRIBE_AFTER_MS);
  });

  return {
    node,
    select: nameSelect,
    // The model the other sections are built for: the registry's entry, with a described robot's
    // own states, inputs and terrain once the server has described it.
    current() {
      return isDescribed(family()) && described ? { ...family(), ...described } : family();
    },
    // Whether the chosen family's model is a description, edited as JSON.
    editing: () => isDescribed(family()),
    // Selects the problem's model (when registered) and shows its fields; returns the model.
    choose(problem) {
      const name = problem?.model?.name;
      if (models.some((m) => m.name === name)) nameSelect.value = name;
      if (isDescribed(family())) {
        described = refusal = null;
        text.value = JSON.stringify(problem?.model ?? { name: family().name }, null, 2);
      }
      show(family());
      return this.current();
    },
    // Asks the server what the editor's model is. Resolves true when the answer is the latest
    // (described or refused), false when a newer edit or stop() overtook it.
    async describe() {
      const mine = ++asked;
      status.textContent = 'Describing…';
      const given = read();
      let answer = null, failure = null;
      if (given === undefined) {
        failure = { pointer: '/model', message: parseError };
      } else {
        try {
          answer = await api.describeModel(given);
        } catch (e) {
          const pointer = e instanceof ApiError && e.pointer !== null ? e.pointer : '/model';
          const detail = (e instanceof ApiError && e.problem.errors?.[0]?.detail) || e.message;
          failure = { pointer, message: detail.startsWith(`${pointer} `) ? detail.slice(pointer.length + 1) : detail };
        }
      }
      if (mine !== asked) return false;
      described = answer;
      refusal = failure;
      if (failure) {
        status.textContent = `Not a robot yet: ${failure.pointer} ${failure.message}`;
      } else {
        const coordinates = answer.state_names.slice(0, answer.state_names.length / 2);
        status.textContent = `${coordinates.length} coordinates (${coordinates.join(', ')}), ` +
          `${answer.input_names.length} actuators (${answer.input_names.join(', ')}), terrain ${answer.terrain.parameter} (${answer.terrain.si_unit}).`;
      }
      return true;
    },
    // What is wrong with the editor's model beyond what the schema says: JSON that does not parse
    // (then the schema's errors of /model are moot), or the server's refusal.
    errors() {
      if (!isDescribed(family())) return { replace: false, errors: [] };
      read();
      if (parseError) return { replace: true, errors: [{ pointer: '/model', message: parseError }] };
      return { replace: false, errors: refusal ? [refusal] : [] };
    },
    fill(problem, model) {
      if (isDescribed(model)) return;
      const given = problem?.model?.parameters || {};
      for (const p of model.parameters) {
        setNum(fields.input(parameterPointer(p)), given[p.name] !== undefined ? given[p.name] : p.default);
      }
      const limits = Array.isArray(problem?.model?.input_limits) ? problem.model.input_limits : model.input_limits;
      setNum(lower, limits[0]);
      setNum(upper, limits[1]);
    },
    // A described model is the editor's JSON (undefined when it does not parse).
    build(problem, model) {
      if (isDescribed(model)) {
        problem.model = read();
        return;
      }
      const parameters = {};
      for (const p of model.parameters) parameters[p.name] = readNum(fields.input(parameterPointer(p)));
      problem.model = { name: model.name, parameters, input_limits: [readNum(lower), readNum(upper)] };
    },
    // No description is waited for any more (the form is left).
    stop() {
      clearTimeout(timer);
      asked += 1;
    },
  };
}
