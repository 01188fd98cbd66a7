// The form's objective and LQR weights: what the program minimises, the diagonals of Q (one per
// state) and R (one per input), and the discount of the cost-to-go at the jump.

import { clear, el } from '../dom.js';
import { rangeText, schemaAt } from '../schema.js';
import { enumSelect, num, readNum, setNum } from './fields.js';

export function weightsSection(fields, schema) {
  const objective = enumSelect(schema, '/objective', {
    expected_cost_to_go: 'expected cost-to-go (robust, the paper)',
    worst_case_cost_to_go: 'worst-case cost-to-go',
    effort: 'effort (energy-optimal)',
  }, { name: 'objective' });
  const qBox = el('div', { class: 'weights' }), rBox = el('div', { class: 'weights' });
  const discount = num({ name: 'discount', placeholder: '1' });
  const each = (pointer) => `each in ${rangeText(schemaAt(schema, pointer))}`;
  const node = el('fieldset', {}, el('legend', { text: 'Objective and weights' }),
    el('div', { class: 'grid wide' }, fields.field('/objective', 'Objective', objective)),
    el('div', { class: 'weight-groups' },
      fields.group('/lqr/Q', 'Q (state weights, diagonal)', el('div', { class: 'grid small' }, qBox), each('/lqr/Q/0')),
      fields.group('/lqr/R', 'R (input weights, diagonal)', el('div', { class: 'grid small' }, rBox), each('/lqr/R/0'))),
    el('div', { class: 'grid' },
      fields.field('/lqr/discount', 'Discount', discount,
        `${rangeText(schemaAt(schema, '/lqr/discount'))}, per step at the jump; blank: 1 (none). A gait with a neutral mode (the SLIP's energy) needs < 1`)));
  const q = (i) => fields.input(`/lqr/Q/${i}`), r = (i) => fields.input(`/lqr/R/${i}`);
  // A described robot not yet described has no states and inputs to weigh.
  const states = (model) => model.state_names || [], inputs = (model) => model.input_names || [];

  return {
    node,
    // One weight per state and per input of `model`.
    show(model) {
      fields.forget((key) => /^\/lqr\/[QR]\/\d+$/.test(key));
      clear(qBox);
      states(model).forEach((name, i) => qBox.append(fields.field(`/lqr/Q/${i}`, name, num({ name: `Q${i}` }))));
      clear(rBox);
      inputs(model).forEach((name, i) => rBox.append(fields.field(`/lqr/R/${i}`, name, num({ name: `R${i}` }))));
    },
    fill(problem, model) {
      objective.value = problem?.objective || schemaAt(schema, '/objective').default;
      const givenQ = problem?.lqr?.Q || [], givenR = problem?.lqr?.R || [];
      states(model).forEach((_, i) => setNum(q(i), givenQ[i] ?? 1));
      inputs(model).forEach((_, i) => setNum(r(i), givenR[i] ?? 1));
      setNum(discount, problem?.lqr?.discount);
    },
    build(problem, model) {
      // Until then the problem's own weights are kept.
      problem.lqr = model.state_names
        ? { Q: states(model).map((_, i) => readNum(q(i))), R: inputs(model).map((_, i) => readNum(r(i))) }
        : { Q: problem.lqr?.Q, R: problem.lqr?.R };
      if (discount.value.trim() !== '') problem.lqr.discount = readNum(discount);
      problem.objective = objective.value;
    },
  };
}
