// The figures of a finished solve, drawn from GET /api/v1/solves/{id}/phase and /result:
// phase portraits per joint (the paper's Fig. 9), for the SLIP runner the flight-phase portrait
// (Fig. 6) and the leg-angle law against the deadbeat law (Fig. 7), and the control against time.

import { axis, chartCard, COLORS, lineDataset, makeChart, pointDataset, SERIES, xy } from './charts.js';
import { el, formatNumber, tableWrap } from './dom.js';

// An axis title: the name with its unit, both as the model says them (the phase data's
// state_names and state_units, control.inputs; the registry's input_units).
export function withUnit(name, unit) {
  return unit ? `${name} (${unit})` : name;
}

export function stateTitle(phase, name) {
  return withUnit(name, phase.state_units[phase.state_names.indexOf(name)]);
}

// How an input of the given unit is shown: an angle (the SLIP's angle of attack) in degrees, as
// in the paper's Fig. 7; others as they are. {unit, scale}: shown value = scale x value.
export function inputDisplay(unit) {
  if (unit === 'rad') return { unit: 'deg', scale: 180 / Math.PI };
  return { unit, scale: 1 };
}

// A model's events are said in its own words, which the model declares (HybridModel::Viewer) and
// the phase data carry as viewer.words: {impact, pre_impact, post_impact, resets, terrain} (a
// walker's impact is the runner's touchdown, its post-impact state the runner's lift-off).

// A fall reason of the simulator (which speaks of impacts) in the model's words.
export function fallReasonText(words, reason) {
  if (typeof reason !== 'string') return reason;
  return reason.replace(/\bimpact\b/g, words.impact);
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

// The datasets of one joint's phase portrait, in a fixed order the test relies on by key, with the
// paper's markers (Fig. 9): pre-impact states red circles, post-impact states black plus signs,
// the knots they are projected onto green asterisks. labels renames the series (the SLIP's
// impact is a touchdown, its post-impact state a lift-off).
export function phaseDatasets(pair, labels = {}) {
  const name = { nominal: 'nominal tape', may_hit_ground: 'may hit the ground', pre_impact: 'pre-impact states',
    post_impact: 'post-impact states', projected: 'projected knots', ...labels };
  const projection = [];
  pair.post_impact.forEach((p, n) => {
    const q = pair.projected[n];
    projection.push({ x: p.x, y: p.y }, { x: q.x, y: q.y }, { x: q.x, y: null });
  });
  return [
    lineDataset('nominal', name.nominal, xy(pair.nominal.x, pair.nominal.y), COLORS.blue, { order: 2 }),
    lineDataset('may_hit_ground', name.may_hit_ground, xy(pair.may_hit_ground.x, pair.may_hit_ground.y),
      'rgba(213, 94, 0, 0.55)', { borderWidth: 7, order: 3 }),
    pointDataset('pre_impact', name.pre_impact, pair.pre_impact.map((p) => ({ ...p })), COLORS.vermillion, 'circle', { order: 0 }),
    pointDataset('post_impact', name.post_impact, pair.post_impact.map((p) => ({ ...p })), COLORS.black, 'cross', { order: 0, pointRadius: 8 }),
    pointDataset('projected', name.projected, pair.projected.map((p) => ({ ...p })), COLORS.green, 'star', { order: 0, pointRadius: 8 }),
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
        scales: { x: axis(stateTitle(phase, pair.x_label)), y: axis(stateTitle(phase, pair.y_label)) },
        plugins: { tooltip: sampleTooltip(phase.terrain_unit), legend: { position: 'bottom' } },
      },
    });
  }
}

// One state's series across the phase data's pairs (each pair holds two states): the nominal
// tape, its part that may hit the ground, and per sample the pre-impact, post-impact and
// projected values. Lets any two states be drawn against each other.
function stateSeries(phase, name) {
  for (const pair of phase.pairs) {
    const c = pair.x_label === name ? 'x' : pair.y_label === name ? 'y' : null;
    if (!c) continue;
    const values = (points) => points.map((p) => p[c]);
    return {
      nominal: pair.nominal[c], may_hit_ground: pair.may_hit_ground[c],
      pre_impact: values(pair.pre_impact), post_impact: values(pair.post_impact), projected: values(pair.projected),
      terrain: pair.pre_impact.map((p) => p.terrain),
    };
  }
  throw new Error(`the phase data have no state "${name}"`);
}

// A pair-shaped portrait of state b (vertical) against state a (horizontal), for phaseDatasets.
export function portrait(phase, a, b) {
  const h = stateSeries(phase, a), v = stateSeries(phase, b);
  const points = (key) => h[key].map((x, n) => ({ x, y: v[key][n], terrain: h.terrain[n] }));
  return {
    name: `${b}-${a}`, x_label: a, y_label: b,
    nominal: { x: h.nominal, y: v.nominal }, may_hit_ground: { x: h.may_hit_ground, y: v.may_hit_ground },
    pre_impact: points('pre_impact'), post_impact: points('post_impact'), projected: points('projected'),
  };
}

// A phase portrait of any two states the user picks (by default the first coordinate against its
// rate), with the same series as the per-coordinate portraits.
export function renderPickedPortrait(container, phase, { id = 'phase-pick', labels = {} } = {}) {
  const names = phase.state_names;
  const choose = (axisName, value) => {
    const node = el('select', { id: `${id}-${axisName}`, name: `${id}-${axisName}` },
      names.map((n) => el('option', { value: n, text: stateTitle(phase, n) })));
    node.value = value;
    return node;
  };
  const xSelect = choose('x', names[0]), ySelect = choose('y', names[names.length / 2]);
  const { card, canvas } = chartCard('Phase portrait of your choice', id, {
    description: `Any state against any other: the nominal tape and the K = ${phase.pairs[0].pre_impact.length} terrain samples' states.`,
    height: 380,
  });
  card.dataset.figure = id;
  card.querySelector('.card-head').after(el('div', { class: 'toolbar' },
    el('label', { for: xSelect.id, class: 'toolbar-label', text: 'Horizontal' }), xSelect,
    el('label', { for: ySelect.id, class: 'toolbar-label', text: 'Vertical' }), ySelect));
  container.append(card);
  const draw = () => {
    const pair = portrait(phase, xSelect.value, ySelect.value);
    card.querySelector('h3').textContent = `Phase portrait: ${ySelect.value} against ${xSelect.value}`;
    makeChart(id, canvas, {
      type: 'scatter',
      data: { datasets: phaseDatasets(pair, labels) },
      options: {
        scales: { x: axis(stateTitle(phase, xSelect.value), minimumSpan(pair.nominal.x)), y: axis(stateTitle(phase, ySelect.value), minimumSpan(pair.nominal.y)) },
        plugins: { tooltip: sampleTooltip(phase.terrain_unit), legend: { position: 'bottom' } },
      },
    });
  };
  xSelect.addEventListener('change', draw);
  ySelect.addEventListener('change', draw);
  draw();
}

// The paper's Fig. 6 for the SLIP runner: the flight seen in (ydot, y) and (ydot, xdot), the
// vertical velocity being the flight's phase (-ydot/g is the time since the apex). Every sample's
// post-take-off state should sit on the nominal tape, at the knot it is projected onto.
export const FLIGHT_PORTRAITS = [['ydot', 'y'], ['ydot', 'xdot']];
export const FLIGHT_LABELS = {
  may_hit_ground: 'may touch down', pre_impact: 'touchdown states', post_impact: 'lift-off states',
};

export function renderFlightPortraits(container, phase, idPrefix = 'fig6') {
  const grid = el('div', { class: 'chart-grid' });
  container.append(grid);
  for (const [a, b] of FLIGHT_PORTRAITS) {
    const pair = portrait(phase, a, b);
    const id = `${idPrefix}-${b}`;
    const { card, canvas } = chartCard(`Flight phase (Fig. 6): ${b} against ${a}`, id, {
      description: `The nominal flight, the touchdown and lift-off states of K = ${pair.pre_impact.length} ground heights (m) and the knots the lift-offs are projected onto.`,
      height: 380,
    });
    card.dataset.figure = id;
    grid.append(card);
    makeChart(id, canvas, {
      type: 'scatter',
      data: { datasets: phaseDatasets(pair, FLIGHT_LABELS) },
      options: {
        scales: { x: axis(stateTitle(phase, a), minimumSpan(pair.nominal.x)), y: axis(stateTitle(phase, b), minimumSpan(pair.nominal.y)) },
        plugins: { tooltip: sampleTooltip(phase.terrain_unit), legend: { position: 'bottom' } },
      },
    });
  }
}

// Axis options that keep a nearly constant series (the flight's xdot, constant up to the
// solver's tolerance) from being stretched over the whole plot: a span of at least 2% of its size.
function minimumSpan(values) {
  let lo = Infinity, hi = -Infinity;
  for (const v of values) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
  const mid = (lo + hi) / 2, span = 0.02 * Math.max(Math.abs(mid), 1e-3);
  return hi - lo >= span ? {} : { suggestedMin: mid - span / 2, suggestedMax: mid + span / 2 };
}

// The paper's Fig. 7: the optimised leg-angle law (the tape's angle of attack at the time since
// the apex) against the deadbeat law of the same apex, both from the result's deadbeat block, in
// degrees; the samples' touchdowns mark where the program actually constrains the law.
export function legAngleData(result) {
  const d = result.deadbeat;
  const deg = (a) => (a * 180) / Math.PI;
  const g = result.model.parameters.gravity;
  const ydot = result.model.state_names.indexOf('ydot');
  const touchdowns = result.samples.map((s) => ({
    x: -s.pre_impact_state[ydot] / g, y: deg(result.tape.u[s.pre_impact_knot][0]), terrain: s.value,
  }));
  let worst = 0;
  d.optimised_angle.forEach((a, i) => {
    if (Math.abs(a - d.deadbeat_angle[i]) > Math.abs(d.optimised_angle[worst] - d.deadbeat_angle[worst])) worst = i;
  });
  return {
    deadbeat: xy(d.time_since_apex, d.deadbeat_angle.map(deg)),
    optimised: xy(d.time_since_apex, d.optimised_angle.map(deg)),
    touchdowns,
    worst: { time: d.time_since_apex[worst], difference_deg: d.max_difference_deg },
  };
}

export function renderLegAngleLaw(container, result, id = 'fig7') {
  const d = result.deadbeat;
  if (!d || !Array.isArray(d.time_since_apex) || d.time_since_apex.length === 0) {
    container.append(el('section', { class: 'card' }, el('p', { id: `${id}-missing`, text: 'This result has no deadbeat law to compare with (results of older rlc versions lack it).' })));
    return;
  }
  const data = legAngleData(result);
  const { card, canvas } = chartCard('Leg-angle law against the deadbeat law (Fig. 7)', id, {
    description: `The angle of attack from vertical against the time since the apex, for the apex ` +
      `${formatNumber(d.deadbeat.apex_height)} m at ${formatNumber(d.deadbeat.apex_speed)} m/s (Ernst, Geyer and Blickhan's deadbeat law), ` +
      `over the ground heights the problem samples from.`,
    height: 380,
  });
  card.dataset.figure = id;
  card.append(el('p', { id: `${id}-max-difference`, class: 'callout' },
    `Largest difference: ${formatNumber(d.max_difference_deg, 3)} deg (at ${formatNumber(data.worst.time, 3)} s after the apex).`));
  container.append(card);
  makeChart(id, canvas, {
    type: 'scatter',
    data: {
      datasets: [
        lineDataset('deadbeat', 'deadbeat law', data.deadbeat, COLORS.vermillion, { borderWidth: 5, order: 2 }),
        lineDataset('optimised', 'optimised law (tape)', data.optimised, COLORS.blue, { borderWidth: 2, borderDash: [6, 4], order: 1 }),
        pointDataset('touchdowns', 'sampled touchdowns', data.touchdowns, COLORS.black, 'circle', { order: 0 }),
      ],
    },
    options: {
      scales: { x: axis('time since apex (s)'), y: axis('angle of attack (deg)') },
      plugins: {
        legend: { position: 'bottom' },
        tooltip: {
          callbacks: {
            label(item) {
              const raw = item.raw || {};
              const at = `${formatNumber(item.parsed.x)} s, ${formatNumber(item.parsed.y)} deg`;
              return raw.terrain !== undefined ? `${item.dataset.label}: ${at} (ground ${formatNumber(raw.terrain)} m)` : `${item.dataset.label}: ${at}`;
            },
          },
        },
      },
    },
  });
  container.append(el('section', { class: 'card' },
    el('div', { class: 'card-head' }, el('h3', { text: 'Deadbeat points' })),
    tableWrap(el('table', { class: 'jobs', id: 'deadbeat-table' },
      el('thead', {}, el('tr', {}, ['ground height (m)', 'time since apex (s)', 'deadbeat angle (deg)']
        .map((h) => el('th', { scope: 'col', class: 'num', text: h })))),
      el('tbody', {}, thin(d.deadbeat.points, 11).map((p) => el('tr', {},
        el('td', { class: 'num', text: formatNumber(p.height) }),
        el('td', { class: 'num', text: formatNumber(p.time_since_apex) }),
        el('td', { class: 'num', text: formatNumber(p.angle_deg, 5) }))))))));
}

// At most n entries, evenly picked, first and last included (the law has ~40 points).
function thin(items, n) {
  if (items.length <= n) return items;
  return Array.from({ length: n }, (_, i) => items[Math.round((i * (items.length - 1)) / (n - 1))]);
}

export function renderSamplesTable(container, result, words) {
  const unit = result.terrain.unit;
  container.append(el('section', { class: 'card' },
    el('div', { class: 'card-head' }, el('h3', { text: 'Terrain samples' })),
    tableWrap(el('table', { class: 'jobs', id: 'samples-table' },
      el('thead', {}, el('tr', {}, ['terrain', 'probability', `${words.pre_impact} knot`, 'projected knot', 'cost', 'integrated cost']
        .map((h) => el('th', { scope: 'col', class: h === 'terrain' ? '' : 'num', text: h === 'terrain' ? `${result.terrain.parameter} (${unit})` : h })))),
      el('tbody', {}, result.samples.map((s) => el('tr', { class: s.nominal ? 'nominal' : '' },
        el('td', { text: `${formatNumber(s.value)}${s.nominal ? ' (nominal)' : ''}` }),
        el('td', { class: 'num', text: formatNumber(s.probability) }),
        el('td', { class: 'num', text: s.pre_impact_knot }),
        el('td', { class: 'num', text: s.projected_knot }),
        el('td', { class: 'num', text: formatNumber(s.cost) }),
        el('td', { class: 'num', text: formatNumber(s.integrated_cost) }))))))));
}

// Every input against time as the model names it (the first keyed "u", the others "u1", "u2"...),
// in its unit (an angle in degrees).
export function renderControl(container, phase, id = 'control') {
  const inputs = phase.control.inputs.map((input) => ({ ...input, ...inputDisplay(input.unit) }));
  const words = phase.viewer.words;
  const what = inputs.length === 1 ? inputs[0].name : `${inputs.length} inputs`;
  const limits = inputs.map((u) => `${inputs.length > 1 ? `${u.name} ` : ''}[${u.limits.map((v) => formatNumber(v * u.scale, 4)).join(', ')}]${u.unit ? ` ${u.unit}` : ''}`);
  const { card, canvas } = chartCard(`Control: ${what} against time`, id, {
    description: `The tape's control at its knots (linear between them); the nominal cycle runs from ` +
      `${formatNumber(phase.nominal_cycle.start)} s to ${formatNumber(phase.nominal_cycle.end)} s (dashed). ` +
      `Input limits ${limits.join(', ')}.`,
    height: 360,
  });
  card.dataset.figure = id;
  container.append(card);
  const shown = inputs.map((u) => u.values.map((v) => v * u.scale));
  let lo = Infinity, hi = -Infinity;
  for (const values of shown) for (const v of values) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
  const pad = 0.05 * (hi - lo || 1);
  const vertical = (t) => [{ x: t, y: lo - pad }, { x: t, y: hi + pad }];
  const units = [...new Set(inputs.map((u) => u.unit))];
  makeChart(id, canvas, {
    type: 'scatter',
    data: {
      datasets: [
        ...inputs.map((u, i) => lineDataset(i === 0 ? 'u' : `u${i}`, u.name, xy(phase.control.t, shown[i]),
          SERIES[i % SERIES.length], { pointRadius: 3, pointStyle: 'circle' })),
        lineDataset('cycle_start', `nominal ${words.post_impact}`, vertical(phase.nominal_cycle.start), COLORS.green, { borderDash: [6, 4], borderWidth: 1.5 }),
        lineDataset('cycle_end', `nominal ${words.pre_impact}`, vertical(phase.nominal_cycle.end), COLORS.vermillion, { borderDash: [6, 4], borderWidth: 1.5 }),
      ],
    },
    options: {
      scales: { x: axis('t (s)'), y: axis(withUnit(inputs.length === 1 ? inputs[0].name : 'input', units.length === 1 ? units[0] : '')) },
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
