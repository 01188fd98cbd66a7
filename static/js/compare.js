// Several solves on the same axes (for example the passive, effort and robust cycles): their
// nominal tapes and post-impact states per joint, and their controls against the time since the
// nominal post-impact knot.

import { api, listAll } from './api.js';
import { axis, chartCard, lineDataset, makeChart, pointDataset, SERIES, withAlpha, xy } from './charts.js';
import { el, formatNumber, formatTime, tableWrap } from './dom.js';
import { inputDisplay, stateTitle, withUnit } from './figures.js';
import { labelText, SameModelSelection, terrainRangeText, weightsText } from './summary.js';

const MAX_COMPARED = SERIES.length;

export async function mountCompare(view, ctx, ids) {
  const succeeded = await listAll(api.listSolves, { state: 'succeeded', limit: 100 }, 5);
  const chosen = new Set(ids);

  const picker = el('div', { class: 'picker', id: 'compare-picker', role: 'group', 'aria-label': 'Solves to compare' });
  const refusal = el('p', { class: 'field-error', id: 'compare-picker-refused', role: 'alert', hidden: true });
  const selection = new SameModelSelection();
  for (const job of succeeded) {
    const box = el('input', { type: 'checkbox', id: `cmp-${job.id}`, value: job.id, dataset: { solveId: job.id } });
    if (chosen.has(job.id) && !selection.tick(job.id, job.model)) box.checked = true;
    // A solve of another model than the ticked ones is refused as it is ticked.
    box.addEventListener('change', () => {
      let refused = null;
      if (box.checked) refused = selection.tick(job.id, job.model);
      else selection.untick(job.id);
      if (refused) box.checked = false;
      refusal.textContent = refused || '';
      refusal.hidden = !refused;
    });
    const s = job.summary || {};
    const label = labelText(s);
    picker.append(el('label', { for: box.id, class: 'pick' }, box,
      el('span', { class: 'mono', text: job.id }), label ? el('strong', { text: ` ${label}` }) : null,
      ` ${job.model} · ${job.objective} · ${formatNumber(job.objective_value, 4)} · Q ${weightsText(s.Q)} · R ${weightsText(s.R)}` +
      ` · K ${s.samples ?? '—'} · ${terrainRangeText(s)} · ${formatTime(job.created_at)}`));
  }
  if (succeeded.length === 0) picker.append(el('p', { class: 'hint', text: 'No succeeded solves yet.' }));
  const showButton = el('button', { type: 'button', id: 'compare-show', text: 'Show on the same axes' });
  showButton.addEventListener('click', () => {
    const picked = [...picker.querySelectorAll('input:checked')].map((b) => b.value).slice(0, MAX_COMPARED);
    ctx.navigate(`#/compare?ids=${picked.join(',')}`);
  });
  const output = el('div', { id: 'compare-output' });
  view.append(
    el('section', { class: 'card' },
      el('div', { class: 'card-head' }, el('h2', { text: 'Compare solves' }), showButton),
      el('p', { class: 'hint', text: `Tick up to ${MAX_COMPARED} succeeded solves of the same model.` }),
      refusal, picker),
    output);

  if (ids.length === 0) return () => {};
  const loaded = await Promise.all(ids.slice(0, MAX_COMPARED).map(async (id) => {
    const [job, result, phase] = await Promise.all([api.solve(id), api.result(id), api.phase(id)]);
    return { id, summary: job.summary || {}, result, phase };
  }));
  const models = new Set(loaded.map((s) => s.result.model.name));
  if (models.size > 1) {
    output.append(el('div', { class: 'error-box', role: 'alert', text: `These solves are of different models (${[...models].join(', ')}); pick solves of one model.` }));
    return () => {};
  }

  output.append(el('section', { class: 'card' }, tableWrap(el('table', { class: 'jobs', id: 'compare-table' },
    el('thead', {}, el('tr', {}, ['', 'solve', 'label', 'objective', 'value', 'integrated', 'period (s)', 'K', 'knots', 'Q', 'R', 'terrain']
      .map((h) => el('th', { scope: 'col', text: h })))),
    el('tbody', {}, loaded.map((s, i) => el('tr', { dataset: { solveId: s.id } },
      el('td', {}, el('span', { class: 'swatch', style: `background:${SERIES[i]}` })),
      el('td', {}, el('a', { href: `#/solves/${s.id}`, class: 'mono', text: s.id })),
      el('td', { dataset: { column: 'label' }, text: labelText(s.summary) }),
      el('td', { text: s.result.objective }),
      el('td', { class: 'num', text: formatNumber(s.result.objective_value, 5) }),
      el('td', { class: 'num', text: formatNumber(s.result.integrated_objective_value, 5) }),
      el('td', { class: 'num', text: formatNumber(s.result.nominal.period, 5) }),
      el('td', { class: 'num', text: s.result.samples.length }),
      el('td', { class: 'num', text: s.result.tape.t.length - 1 }),
      el('td', { dataset: { column: 'Q' }, text: weightsText(s.summary.Q) }),
      el('td', { dataset: { column: 'R' }, text: weightsText(s.summary.R) }),
      el('td', { dataset: { column: 'terrain' }, text: terrainRangeText(s.summary) }))))))));

  const grid = el('div', { class: 'chart-grid' });
  output.append(grid);
  const words = loaded[0].phase.viewer.words;
  loaded[0].phase.pairs.forEach((pair, p) => {
    const id = `compare-${pair.name}`;
    const { card, canvas } = chartCard(`Phase portraits: ${pair.name}`, id, {
      description: `Each solve's nominal tape (line) and ${words.post_impact} states (circles).`, height: 400,
    });
    card.dataset.figure = id;
    grid.append(card);
    const datasets = [];
    loaded.forEach((s, i) => {
      const q = s.phase.pairs[p];
      datasets.push(lineDataset(`nominal-${s.id}`, `${s.id} ${s.result.objective}`, xy(q.nominal.x, q.nominal.y), SERIES[i]));
      datasets.push(pointDataset(`post-${s.id}`, `${s.id} ${words.post_impact}`, q.post_impact.map((v) => ({ ...v })), SERIES[i], 'circle', { pointRadius: 5 }));
    });
    makeChart(id, canvas, {
      type: 'scatter',
      data: { datasets },
      options: {
        scales: { x: axis(stateTitle(loaded[0].phase, pair.x_label)), y: axis(stateTitle(loaded[0].phase, pair.y_label)) },
        plugins: { legend: { position: 'bottom', labels: { filter: (item) => !item.text.endsWith(words.post_impact) } } },
      },
    });
  });
  // The first input (the built-in models have one), as the Control tab shows it.
  const first = loaded[0].phase.control.inputs[0];
  const display = inputDisplay(first.unit);
  const { card, canvas } = chartCard('Controls', 'compare-control', {
    description: `Each solve's ${loaded[0].phase.control.inputs.length > 1 ? `first input (${first.name})` : 'control'} against the time since its nominal ${words.post_impact} knot.`, height: 360,
  });
  card.dataset.figure = 'compare-control';
  grid.append(card);
  makeChart('compare-control', canvas, {
    type: 'scatter',
    data: {
      datasets: loaded.map((s, i) => lineDataset(`control-${s.id}`, `${s.id} ${s.result.objective}`,
        xy(s.phase.control.t.map((t) => t - s.phase.nominal_cycle.start), s.phase.control.u.map((u) => u * display.scale)), SERIES[i],
        { pointRadius: 2, pointStyle: 'circle', backgroundColor: withAlpha(SERIES[i], 0.6) })),
    },
    options: {
      scales: { x: axis(`t − t(${words.post_impact} knot) (s)`), y: axis(withUnit(first.name, display.unit)) },
      plugins: { legend: { position: 'bottom' } },
    },
  });
  return () => {};
}
