// The form's terrain section: the unit, the nominal terrain, the distribution and its samples.

import { clear, el } from '../dom.js';
import { defaultsAt, fmt, rangeText, schemaAt } from '../schema.js';
import { enumSelect, num, readList, readNum, select, setNum } from './fields.js';

const DEG = 180 / Math.PI;
const DISTRIBUTIONS = ['uniform', 'normal', 'discrete'];

export function terrainSection(fields, schema, onChange) {
  const unit = el('select', { name: 'unit' });
  const nominal = num({ name: 'nominal' });
  const type = select([['uniform', 'uniform'], ['normal', 'normal (truncated)'], ['discrete', 'discrete']], { name: 'distribution' });
  const low = num({ name: 'low' }), high = num({ name: 'high' });
  const mean = num({ name: 'mean' }), stddev = num({ name: 'stddev' });
  const values = el('input', { type: 'text', name: 'values', placeholder: 'e.g. 2, 5, 8', spellcheck: 'false' });
  const probabilities = el('input', { type: 'text', name: 'probabilities', placeholder: 'blank: equal', spellcheck: 'false' });
  const count = num({ name: 'samples', step: '1', min: '1', inputmode: 'numeric' });
  const rule = enumSelect(schema, '/terrain/samples/rule', { equally_spaced: 'equally spaced', gauss_legendre: 'Gauss-Legendre' }, { name: 'rule' });
  const rangeHint = el('p', { class: 'hint', id: 'terrain-range-hint' });
  const at = (key) => `/terrain/distribution/${key}`;
  const distribution = {
    low: fields.field(at('low'), 'Low', low),
    high: fields.field(at('high'), 'High', high),
    mean: fields.field(at('mean'), 'Mean', mean),
    stddev: fields.field(at('stddev'), 'Std. deviation', stddev),
    values: fields.field(at('values'), 'Values', values, 'comma-separated'),
    probabilities: fields.field(at('probabilities'), 'Probabilities', probabilities, 'comma-separated, sum 1; blank for equal'),
  };
  const node = el('fieldset', {}, el('legend', { text: 'Terrain' }),
    el('div', { class: 'grid' },
      fields.field('/terrain/unit', 'Unit', unit),
      fields.field('/terrain/nominal', 'Nominal', nominal, 'the terrain of the nominal cycle'),
      fields.field('/terrain/distribution/type', 'Distribution', type),
      ...Object.values(distribution)),
    rangeHint,
    el('div', { class: 'grid' },
      fields.field('/terrain/samples/count', 'Samples K', count,
        `${rangeText(schemaAt(schema, '/terrain/samples/count'))} terrain samples`),
      fields.field('/terrain/samples/rule', 'Sample rule', rule)));

  let model = null;
  function update() {
    const scale = unit.value === 'deg' ? DEG : 1;
    const t = model.terrain;  // none for a described robot not yet described
    rangeHint.textContent = t ? `${t.parameter} in the model's range [${fmt(t.minimum * scale)}, ${fmt(t.maximum * scale)}] ${unit.value}` : '';
    distribution.low.hidden = distribution.high.hidden = type.value === 'discrete';
    distribution.mean.hidden = distribution.stddev.hidden = type.value !== 'normal';
    distribution.values.hidden = distribution.probabilities.hidden = type.value !== 'discrete';
  }
  type.addEventListener('change', () => { update(); onChange(); });
  unit.addEventListener('change', () => {
    // The terrain's numbers in the new unit.
    const factor = unit.value === 'deg' ? DEG : 1 / DEG;
    for (const input of [nominal, low, high, mean, stddev]) {
      const v = readNum(input);
      if (v !== null && Number.isFinite(v)) input.value = String(Number((v * factor).toPrecision(10)));
    }
    if (values.value.trim()) values.value = readList(values).map((v) => (v === null ? '' : Number((v * factor).toPrecision(10)))).join(', ');
    update();
  });

  return {
    node,
    // The units of `model`'s terrain.
    show(next) {
      model = next;
      clear(unit);
      for (const u of model.terrain?.units || ['m', 'deg', 'rad']) unit.append(el('option', { value: u, text: u }));
    },
    fill(problem) {
      const terrain = problem?.terrain || {};
      const units = [...unit.options].map((o) => o.value);
      unit.value = units.includes(terrain.unit) ? terrain.unit : model.terrain?.si_unit || units[0];
      setNum(nominal, terrain.nominal);
      const d = terrain.distribution || {};
      type.value = DISTRIBUTIONS.includes(d.type) ? d.type : 'uniform';
      setNum(low, d.low);
      setNum(high, d.high);
      setNum(mean, d.mean);
      setNum(stddev, d.stddev);
      values.value = Array.isArray(d.values) ? d.values.join(', ') : '';
      probabilities.value = Array.isArray(d.probabilities) ? d.probabilities.join(', ') : '';
      const samples = { ...defaultsAt(schema, '/terrain/samples'), ...(terrain.samples || {}) };
      setNum(count, samples.count);
      rule.value = samples.rule;
      update();
    },
    build(problem) {
      const d = { type: type.value };
      if (type.value === 'discrete') {
        d.values = readList(values);
        if (probabilities.value.trim() !== '') d.probabilities = readList(probabilities);
      } else {
        d.low = readNum(low);
        d.high = readNum(high);
        if (type.value === 'normal') {
          d.mean = readNum(mean);
          d.stddev = readNum(stddev);
        }
      }
      problem.terrain = {
        parameter: model.terrain?.parameter ?? problem.terrain?.parameter, unit: unit.value, nominal: readNum(nominal), distribution: d,
        samples: { count: readNum(count), rule: rule.value },
      };
    },
  };
}
