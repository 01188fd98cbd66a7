// The form's advanced settings: the tracking controller's index and Ipopt's limits. Fields of the
// problem's tracking and solver objects that the form does not show are kept.

import { el } from '../dom.js';
import { defaultsAt, rangeText, schemaAt } from '../schema.js';
import { enumSelect, isObject, num, readNum, setNum } from './fields.js';

export function settingsSection(fields, schema) {
  const index = enumSelect(schema, '/tracking/index', { time: 'time (the paper)' }, { name: 'tracking_index' });
  const iterations = num({ name: 'max_iterations', step: '1', inputmode: 'numeric' });
  const tolerance = num({ name: 'tolerance' });
  const cpu = num({ name: 'max_cpu_seconds' });
  const range = (pointer) => rangeText(schemaAt(schema, pointer));
  const node = el('details', { class: 'advanced' }, el('summary', { text: 'Tracking and solver settings' }),
    el('div', { class: 'grid' },
      fields.field('/tracking/index', 'Tracking index', index),
      fields.field('/solver/max_iterations', 'Max iterations', iterations, range('/solver/max_iterations')),
      fields.field('/solver/tolerance', 'Tolerance', tolerance, range('/solver/tolerance')),
      fields.field('/solver/max_cpu_seconds', 'Max CPU seconds', cpu, `${range('/solver/max_cpu_seconds')}; the server may allow less`)));

  return {
    node,
    fill(problem) {
      index.value = problem?.tracking?.index || schemaAt(schema, '/tracking/index').default;
      const s = { ...defaultsAt(schema, '/solver'), ...(problem?.solver || {}) };
      setNum(iterations, s.max_iterations);
      setNum(tolerance, s.tolerance);
      setNum(cpu, s.max_cpu_seconds);
    },
    build(problem, base) {
      problem.tracking = { ...(isObject(base.tracking) ? base.tracking : {}), index: index.value };
      problem.solver = {
        ...(isObject(base.solver) ? base.solver : {}),
        max_iterations: readNum(iterations), tolerance: readNum(tolerance), max_cpu_seconds: readNum(cpu),
      };
    },
  };
}
