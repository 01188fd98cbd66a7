// The form's model section: the model by name, its parameters (from the registry, GET
// /api/v1/models) and its input limits.

import { clear, el } from '../dom.js';
import { inputUnit } from '../figures.js';
import { fmt } from '../schema.js';
import { num, readNum, select, setNum } from './fields.js';

export function modelSection(fields, models) {
  const nameSelect = select(models.map((m) => [m.name, m.name]), { name: 'model' });
  const description = el('p', { class: 'hint' });
  const parameterBox = el('div', { class: 'grid' });
  const lower = num({ name: 'input_lower' }), upper = num({ name: 'input_upper' });
  const node = el('fieldset', {}, el('legend', { text: 'Model' }),
    el('div', { class: 'grid' }, fields.field('/model/name', 'Model', nameSelect, '', { live: false })),
    description,
    el('h4', { text: 'Parameters' }), parameterBox,
    el('div', { class: 'grid' },
      fields.field('/model/input_limits/0', 'Input lower limit', lower),
      fields.field('/model/input_limits/1', 'Input upper limit', upper)));

  const current = () => models.find((m) => m.name === nameSelect.value) || models[0];
  const parameterPointer = (p) => `/model/parameters/${p.name}`;

  // The parameter fields of `model`, in place of the previous model's.
  function show(model) {
    fields.forget((key) => key.startsWith('/model/parameters/'));
    clear(parameterBox);
    for (const p of model.parameters) {
      parameterBox.append(fields.field(parameterPointer(p), `${p.name} (${p.unit})`, num({ name: `param_${p.name}` }),
        `${p.description}; > ${fmt(p.exclusive_minimum)} and < ${fmt(p.exclusive_maximum)}; default ${fmt(p.default)}`));
    }
    description.textContent = model.description;
    lower.placeholder = String(model.input_limits[0]);
    upper.placeholder = String(model.input_limits[1]);
    // The limits' unit is the input's (N m for a torque, rad for the SLIP's angle of attack).
    const unit = inputUnit(model.name);
    for (const [input, which] of [[lower, 'lower'], [upper, 'upper']]) {
      input.closest('.field').querySelector('label').textContent = `Input ${which} limit${unit ? ` (${unit})` : ''}`;
    }
  }

  return {
    node,
    select: nameSelect,
    current,
    // Selects the problem's model (when registered) and shows its fields; returns the model.
    choose(problem) {
      const name = problem?.model?.name;
      if (models.some((m) => m.name === name)) nameSelect.value = name;
      const model = current();
      show(model);
      return model;
    },
    fill(problem, model) {
      const given = problem?.model?.parameters || {};
      for (const p of model.parameters) {
        setNum(fields.input(parameterPointer(p)), given[p.name] !== undefined ? given[p.name] : p.default);
      }
      const limits = Array.isArray(problem?.model?.input_limits) ? problem.model.input_limits : model.input_limits;
      setNum(lower, limits[0]);
      setNum(upper, limits[1]);
    },
    build(problem, model) {
      const parameters = {};
      for (const p of model.parameters) parameters[p.name] = readNum(fields.input(parameterPointer(p)));
      problem.model = { name: model.name, parameters, input_limits: [readNum(lower), readNum(upper)] };
    },
  };
}
