// The figures of a finished solve, drawn from GET /api/v1/solves/{id}/phase and /result:
// phase portraits per joint (the paper's Fig. 9) and the control against time.

import { axis, chartCard, COLORS, lineDataset, makeChart, pointDataset, xy } from './charts.js';
import { el, formatNumber } from './dom.js';

// Units of a state's name, for axis titles (angles and rates for the compass gait).
export function stateUnit(model, name) {
  if (model === 'compass_gait') return name.endsWith('dot') ? 'rad/s' : 'rad';
  return '';
}

function titled(model, name) {
  const unit = stateUnit(model, name);
  return unit ? `${name} (${unit})` : name;
}

function sampleTooltip(unit) {
  return {
    callbacks: {
      label(item) {
        const raw = item.raw || {};
        const at = `(${formatNumber(item.parsed.x)}, ${formatNumber(item.parsed.y)})`;
        return raw.terrain !== undefined
          ? `${item.dataset.label} ${at} on ${formatNumber(raw.terrain)} ${unit}`
          : `${item.dataset.label} ${at}`;
      },
    },
  };
}

// The datasets of one joint's phase portrait, in a fixed order the test relies on by key.
export function phaseDatasets(pair) {
  const projection = [];
  pair.post_impact.forEach((p, n) => {
    const q = pair.projected[n];
    projection.push({ x: p.x, y: p.y }, { x: q.x, y: q.y }, { x: q.x, y: null });
  });
  return [
    lineDataset('nominal', 'nominal tape', xy(pair.nominal.x, pair.nominal.y), COLORS.blue, { order: 2 }),
    lineDataset('may_hit_ground', 'may hit the ground', xy(pair.may_hit_ground.x, pair.may_hit_ground.y),
      'rgba(213, 94, 0, 0.55)', { borderWidth: 7, order: 3 }),
    pointDataset('pre_impact', 'pre-impact states', pair.pre_impact.map((p) => ({ ...p })), COLORS.black, 'crossRot', { order: 0 }),
    pointDataset('post_impact', 'post-impact states', pair.post_impact.map((p) => ({ ...p })), COLORS.green, 'circle', { order: 0 }),
    pointDataset('projected', 'projected knots', pair.projected.map((p) => ({ ...p })), COLORS.purple, 'rect', { order: 0, pointRadius: 7 }),
    lineDataset('projection', 'projection', projection, COLORS.grey, { borderWidth: 1, borderDash: [4, 3], order: 1 }),
  ];
}

export function renderPhasePortraits(container, phase, idPrefix = 'phase') {
  const grid = el('div', { class: 'chart-grid' });
  container.append(grid);
  for (const pair of phase.pairs) {
    const id = `${idPrefix}-${pair.name}`;
    const { card, canvas } = chartCard(`Phase portrait: ${pair.name}`, id, {
      description: `${pair.y_label} against ${pair.x_label}; K = ${pair.pre_impact.length} terrain samples in ${phase.terrain_unit}.`,
      height: 380,
    });
    card.dataset.figure = id;
    grid.append(card);
    makeChart(id, canvas, {
      type: 'scatter',
      data: { datasets: phaseDatasets(pair) },
      options: {
        scales: { x: axis(titled(phase.model, pair.x_label)), y: axis(titled(phase.model, pair.y_label)) },
        plugins: { tooltip: sampleTooltip(phase.terrain_unit), legend: { position: 'bottom' } },
      },
    });
  }
}

export function renderSamplesTable(container, result) {
  const unit = result.terrain.unit;
  container.append(el('section', { class: 'card' },
    el('div', { class: 'card-head' }, el('h3', { text: 'Terrain samples' })),
    el('div', { class: 'table-wrap' }, el('table', { class: 'jobs', id: 'samples-table' },
      el('thead', {}, el('tr', {}, ['terrain', 'probability', 'pre-impact knot', 'projected knot', 'cost', 'integrated cost']
        .map((h) => el('th', { scope: 'col', class: h === 'terrain' ? '' : 'num', text: h === 'terrain' ? `${result.terrain.parameter} (${unit})` : h })))),
      el('tbody', {}, result.samples.map((s) => el('tr', { class: s.nominal ? 'nominal' : '' },
        el('td', { text: `${formatNumber(s.value)}${s.nominal ? ' (nominal)' : ''}` }),
        el('td', { class: 'num', text: formatNumber(s.probability) }),
        el('td', { class: 'num', text: s.pre_impact_knot }),
        el('td', { class: 'num', text: s.projected_knot }),
        el('td', { class: 'num', text: formatNumber(s.cost) }),
        el('td', { class: 'num', text: formatNumber(s.integrated_cost) }))))))));
}

export function renderControl(container, phase, result, id = 'control') {
  const inputName = result.model.input_names[0] || 'u';
  const { card, canvas } = chartCard(`Control: ${inputName} against time`, id, {
    description: `The tape's control at its knots (linear between them); the nominal cycle runs from ` +
      `${formatNumber(phase.nominal_cycle.start)} s to ${formatNumber(phase.nominal_cycle.end)} s (dashed). ` +
      `Input limits [${result.model.input_limits.join(', ')}].`,
    height: 360,
  });
  card.dataset.figure = id;
  container.append(card);
  const u = xy(phase.control.t, phase.control.u);
  let lo = Infinity, hi = -Infinity;
  for (const v of phase.control.u) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
  const pad = 0.05 * (hi - lo || 1);
  const vertical = (t) => [{ x: t, y: lo - pad }, { x: t, y: hi + pad }];
  makeChart(id, canvas, {
    type: 'scatter',
    data: {
      datasets: [
        lineDataset('u', inputName, u, COLORS.blue, { pointRadius: 3, pointStyle: 'circle' }),
        lineDataset('cycle_start', 'nominal post-impact', vertical(phase.nominal_cycle.start), COLORS.green, { borderDash: [6, 4], borderWidth: 1.5 }),
        lineDataset('cycle_end', 'nominal pre-impact', vertical(phase.nominal_cycle.end), COLORS.vermillion, { borderDash: [6, 4], borderWidth: 1.5 }),
      ],
    },
    options: {
      scales: { x: axis('t (s)'), y: axis(result.model.name === 'compass_gait' ? `${inputName} (N m)` : inputName) },
      plugins: { legend: { position: 'bottom' } },
    },
  });
}

// The tape as CSV: knot, t, states, inputs, and the upper triangle of S.
export function tapeCsv(result) {
  const names = result.model.state_names, inputs = result.model.input_names;
  const n = names.length;
  const header = ['knot', 't', ...names, ...inputs];
  for (let i = 0; i < n; ++i) for (let j = i; j < n; ++j) header.push(`S_${names[i]}_${names[j]}`);
  const rows = [header.join(',')];
  const tape = result.tape;
  for (let k = 0; k < tape.t.length; ++k) {
    const row = [k, tape.t[k], ...tape.x[k], ...tape.u[k]];
    for (let i = 0; i < n; ++i) for (let j = i; j < n; ++j) row.push(tape.S[k][i][j]);
    rows.push(row.map((v) => (typeof v === 'number' ? String(v) : v)).join(','));
  }
  return rows.join('\n') + '\n';
}
