// One solve: its status and Ipopt progress (live while it runs, with a cancel button), and for
// a finished solve the figures: phase portraits (per coordinate and of any two states), control,
// rough-terrain rollouts and the animation of a rollout or of the nominal tape. Exports: the
// result as JSON, the tape as CSV, each plot as PNG.

import { api } from './api.js';
import { axis, chartCard, COLORS, destroyCharts, downloadText, lineDataset, logTick, makeChart, getChart } from './charts.js';
import { clear, el, formatDuration, formatNumber, formatTime, jobBadge, jobDuration, poll, toast } from './dom.js';
import { FLIGHT_LABELS, renderControl, renderFlightPortraits, renderLegAngleLaw, renderPhasePortraits, renderPickedPortrait, renderSamplesTable, tapeCsv } from './figures.js';
import { mountRollouts } from './rollouts.js';
import { mountAnimation } from './animation.js';

const TABS = [
  ['progress', 'Progress'],
  ['phase', 'Phase portraits'],
  ['law', 'Leg-angle law'],
  ['control', 'Control'],
  ['rollouts', 'Rollouts'],
  ['animation', 'Animation'],
];
const FINISHED = new Set(['succeeded', 'failed', 'cancelled']);

// What the phase tab draws, by the view the model declares (the phase data's viewer.phase.view,
// HybridModel::Viewer): each coordinate against its rate as in the paper's Fig. 9, or a point
// mass's flight against its vertical velocity as in Fig. 6.
const PHASE_VIEWS = {
  coordinates(panel, { result, phase, words }) {
    panel.append(el('p', { class: 'hint', text: `Markers as in the paper's Fig. 9: the nominal tape, its part that may hit the ground (from the first ${words.pre_impact} knot), the ${words.pre_impact} states of the terrain samples (red circles), their ${words.post_impact} states (black plus signs) and the knots they are projected onto (green asterisks).` }));
    renderPickedPortrait(panel, phase);
    renderPhasePortraits(panel, phase);
    renderSamplesTable(panel, result, words);
  },
  flight(panel, { result, phase, words }) {
    panel.append(el('p', { class: 'hint', text: 'As in the paper\'s Fig. 6: the nominal flight, its part that may touch down (from the first touchdown knot), the touchdown states of the ground-height samples (red circles), their lift-off states (black plus signs) and the knots they are projected onto (green asterisks; by vertical velocity, i.e. the time since the apex). A robust gait puts every lift-off on the nominal tape.' }));
    renderFlightPortraits(panel, phase);
    renderPickedPortrait(panel, phase, { labels: FLIGHT_LABELS });
    renderSamplesTable(panel, result, words);
  },
};
// The reference laws this viewer draws, by the law's name (the phase data's viewer.laws, each
// with its tab's label; solver/reference_law.h): a model with one gets the law tab.
const LAW_VIEWS = { deadbeat: renderLegAngleLaw };

export function mountSolve(view, ctx, id, initialTab) {
  let job = null;
  let result = null, phase = null;
  // How the model is presented (HybridModel::Viewer): the phase data's once the solve has
  // succeeded, before that its family's in GET /api/v1/models (a described robot's has none).
  let familyViewer = null;
  const viewer = () => phase?.viewer || familyViewer;
  let current = null;
  const built = new Set();
  const cleanups = [];
  // Shared between the rollouts and animation tabs: the simulation shown.
  const shared = { simulation: null, simulationResult: null, listeners: [] };

  const summary = el('dl', { class: 'summary', id: 'solve-summary' });
  const title = el('h2', {}, 'Solve ', el('span', { class: 'mono', text: id }));
  const badge = el('span', { id: 'solve-state' });
  const cancelButton = el('button', { type: 'button', class: 'danger', id: 'cancel-solve', hidden: true, text: 'Cancel solve' });
  const deleteButton = el('button', { type: 'button', class: 'secondary', id: 'delete-solve', hidden: true, text: 'Delete' });
  const resubmit = el('a', { class: 'button secondary', href: `#/new?from=${id}`, hidden: true, text: 'Edit and resubmit' });
  const compareLink = el('a', { class: 'button secondary', href: `#/compare?ids=${id}`, hidden: true, text: 'Compare with…' });
  const exportJson = el('button', { type: 'button', class: 'secondary', id: 'export-json', disabled: true, text: 'Result JSON' });
  const exportCsv = el('button', { type: 'button', class: 'secondary', id: 'export-csv', disabled: true, text: 'Tape CSV' });
  const message = el('div', { class: 'error-box', role: 'alert', hidden: true, id: 'solve-error' });

  const tabList = el('div', { class: 'tabs', role: 'tablist', 'aria-label': 'Solve views' });
  const panels = {};
  const tabButtons = {};
  for (const [key, label] of TABS) {
    const button = el('button', {
      type: 'button', role: 'tab', id: `tab-${key}`, 'aria-controls': `panel-${key}`, 'aria-selected': 'false',
      tabindex: '-1', text: label, dataset: { tab: key }, disabled: key !== 'progress', hidden: key === 'law',
    });
    button.addEventListener('click', () => select(key));
    button.addEventListener('keydown', (e) => {
      const keys = TABS.map((t) => t[0]).filter((k) => !tabButtons[k].disabled && !tabButtons[k].hidden);
      const i = keys.indexOf(key);
      let next = null;
      if (e.key === 'ArrowRight') next = keys[(i + 1) % keys.length];
      if (e.key === 'ArrowLeft') next = keys[(i - 1 + keys.length) % keys.length];
      if (e.key === 'Home') next = keys[0];
      if (e.key === 'End') next = keys[keys.length - 1];
      if (next) {
        e.preventDefault();
        tabButtons[next].focus();
        select(next);
      }
    });
    tabButtons[key] = button;
    tabList.append(button);
    panels[key] = el('div', { role: 'tabpanel', id: `panel-${key}`, 'aria-labelledby': `tab-${key}`, class: 'panel', hidden: true, tabindex: '0' });
  }

  view.append(
    el('section', { class: 'card' },
      el('div', { class: 'card-head' }, el('div', { class: 'title-row' }, title, badge),
        el('div', { class: 'toolbar' }, cancelButton, resubmit, compareLink, deleteButton,
          el('span', { class: 'toolbar-label', text: 'Export:' }), exportJson, exportCsv)),
      summary, message),
    tabList,
    ...Object.values(panels));

  // ---- Progress -------------------------------------------------------------------------------
  const progressNote = el('p', { class: 'hint', id: 'progress-note', role: 'status' });
  const { card: progressCard, canvas: progressCanvas } = chartCard('Ipopt progress', 'progress', {
    description: 'Objective and constraint violation per iteration (log scales). Zero values are not drawn.',
    height: 380,
  });
  progressCard.dataset.figure = 'progress';
  panels.progress.append(progressCard, progressNote,
    el('details', { class: 'card log' }, el('summary', { text: 'Solver log' }), el('pre', { id: 'solve-log' })));
  panels.progress.querySelector('details.log').addEventListener('toggle', async (e) => {
    if (!e.target.open) return;
    try {
      e.target.querySelector('pre').textContent = await api.log(id) || '(empty)';
    } catch (err) {
      e.target.querySelector('pre').textContent = `Cannot load the log: ${err.message}`;
    }
  });
  makeChart('progress', progressCanvas, {
    type: 'scatter',
    data: {
      datasets: [
        lineDataset('objective', 'objective', [], COLORS.blue, { yAxisID: 'y', pointRadius: 0 }),
        lineDataset('constraint_violation', 'constraint violation', [], COLORS.vermillion, { yAxisID: 'y2', pointRadius: 0, borderDash: [5, 3] }),
      ],
    },
    options: {
      scales: {
        x: axis('iteration', { min: 0 }),
        y: { type: 'logarithmic', position: 'left', title: { display: true, text: 'objective' }, ticks: { callback: logTick, autoSkip: false } },
        y2: { type: 'logarithmic', position: 'right', title: { display: true, text: 'constraint violation' }, grid: { drawOnChartArea: false }, ticks: { callback: logTick, autoSkip: false } },
      },
      plugins: { legend: { position: 'bottom' } },
      interaction: { mode: 'nearest', axis: 'x', intersect: false },
    },
  });
  let progressCount = -1;
  function updateProgress(body) {
    const its = body.iterations;
    if (its.length === progressCount) return;
    progressCount = its.length;
    const chart = getChart('progress');
    if (!chart) return;
    const positive = (v) => (v > 0 ? v : null);
    chart.data.datasets[0].data = its.map((p) => ({ x: p.iteration, y: positive(p.objective) }));
    chart.data.datasets[1].data = its.map((p) => ({ x: p.iteration, y: positive(p.constraint_violation) }));
    chart.update('none');
    const last = its[its.length - 1];
    // Ipopt counts iterations from 0: the last one's number is the count the summary shows.
    progressNote.textContent = last
      ? `${last.iteration} iterations; last: objective ${formatNumber(last.objective, 6)}, violation ${formatNumber(last.constraint_violation, 3)}, ${formatNumber(last.elapsed_seconds, 3)} s`
      : 'No iterations yet.';
  }

  // ---- Summary ---------------------------------------------------------------------------------
  function renderSummary() {
    clear(badge).append(jobBadge(job));
    const rows = [
      ...(job.summary?.label ? [['Label', job.summary.label]] : []),
      ['Model', job.model],
      ['Objective', job.objective],
      ['Objective value', job.objective_value !== null ? formatNumber(job.objective_value, 6) : '—'],
      ['Solver status', job.solver_status || '—'],
      ['Iterations', job.progress ? job.progress.iteration : '—'],
      ['Submitted', formatTime(job.created_at)],
      ['Run time', formatDuration(jobDuration(job))],
      ['Attempts', `${job.attempts} of ${job.max_attempts}`],
    ];
    if (result) {
      rows.push(['Integrated objective', result.integrated_objective_value !== null ? formatNumber(result.integrated_objective_value, 6) : '—']);
      rows.push(['Period', `${formatNumber(result.nominal.period, 5)} s`]);
      rows.push(['Terrain', terrainText(result)]);
      rows.push(['Samples, knots', `${result.samples.length}, ${result.tape.t.length - 1}`]);
    }
    clear(summary);
    for (const [k, v] of rows) summary.append(el('div', {}, el('dt', { text: k }), el('dd', { text: String(v) })));
    const active = job.state === 'queued' || job.state === 'running';
    cancelButton.hidden = !active;
    cancelButton.disabled = job.cancel_requested;
    cancelButton.textContent = job.cancel_requested ? 'Cancelling…' : 'Cancel solve';
    deleteButton.hidden = active;
    resubmit.hidden = !(job.state === 'succeeded' || job.state === 'failed');
    compareLink.hidden = job.state !== 'succeeded';
    const unverified = job.verdict && job.verdict.status === 'unverified' ? job.verdict.explanation : '';
    if (job.error || unverified) {
      message.hidden = false;
      message.textContent = job.error || unverified;
    } else {
      message.hidden = true;
    }
    // The model's own tab labels and its law tab.
    const labels = { phase: viewer()?.phase.label, law: lawView()?.label };
    for (const [key, label] of TABS) {
      if (key === 'progress') continue;
      if (key === 'law') tabButtons[key].hidden = !lawView();
      tabButtons[key].textContent = labels[key] || label;
      tabButtons[key].disabled = !(job.state === 'succeeded' && result && phase);
      tabButtons[key].title = job.state === 'succeeded' ? '' : 'available when the solve has succeeded';
    }
    exportJson.disabled = !result;
    exportCsv.disabled = !result;
  }

  // ---- Tabs ------------------------------------------------------------------------------------
  // The first of the model's reference laws that this viewer draws, or undefined.
  function lawView() {
    return viewer()?.laws.find((law) => law.name in LAW_VIEWS);
  }

  function select(key) {
    if (tabButtons[key].disabled || tabButtons[key].hidden) key = 'progress';
    current = key;
    for (const [k] of TABS) {
      const on = k === key;
      tabButtons[k].setAttribute('aria-selected', String(on));
      tabButtons[k].tabIndex = on ? 0 : -1;
      panels[k].hidden = !on;
    }
    history.replaceState(null, '', `#/solves/${id}${key === 'progress' ? '' : '/' + key}`);
    build(key);
    document.body.dataset.tab = key;
  }

  function build(key) {
    if (built.has(key) || key === 'progress') return;
    if (!result || !phase) return;
    built.add(key);
    const panel = panels[key];
    if (key === 'phase') {
      PHASE_VIEWS[phase.viewer.phase.view](panel, { result, phase, words: phase.viewer.words });
    } else if (key === 'law') {
      LAW_VIEWS[lawView().name](panel, result);
    } else if (key === 'control') {
      renderControl(panel, phase);
    } else if (key === 'rollouts') {
      cleanups.push(mountRollouts(panel, { id, result, phase, shared, models: ctx.models }));
    } else if (key === 'animation') {
      cleanups.push(mountAnimation(panel, { id, result, phase, shared }));
    }
  }

  // ---- Actions ---------------------------------------------------------------------------------
  cancelButton.addEventListener('click', async () => {
    cancelButton.disabled = true;
    try {
      job = await api.cancelSolve(id);
      renderSummary();
    } catch (e) {
      toast(`Cannot cancel: ${e.message}`);
      cancelButton.disabled = false;
    }
  });
  deleteButton.addEventListener('click', async () => {
    if (!window.confirm(`Delete solve ${id} and its result?`)) return;
    try {
      await api.deleteSolve(id);
      ctx.navigate('#/');
    } catch (e) {
      toast(`Cannot delete: ${e.message}`);
    }
  });
  exportJson.addEventListener('click', () => {
    if (result) downloadText(JSON.stringify(result, null, 2), `rlc-${id}-result.json`, 'application/json');
  });
  exportCsv.addEventListener('click', () => {
    if (result) downloadText(tapeCsv(result), `rlc-${id}-tape.csv`, 'text/csv');
  });

  // ---- Polling ---------------------------------------------------------------------------------
  let loadedFinal = false;
  const stop = poll(async () => {
    try {
      job = await api.solve(id);
    } catch (e) {
      clear(summary);
      message.hidden = false;
      message.textContent = e.status === 404 ? `There is no solve ${id}.` : `Cannot load solve ${id}: ${e.message}`;
      tabList.hidden = true;
      for (const panel of Object.values(panels)) panel.hidden = true;
      return false;
    }
    if (!familyViewer) familyViewer = (await ctx.models().catch(() => [])).find((m) => m.name === job.model)?.viewer || null;
    updateProgress(await api.progress(id));
    if (FINISHED.has(job.state) && !loadedFinal) {
      loadedFinal = true;
      // Only a succeeded solve has a result (a failed one says why in job.error).
      if (job.state === 'succeeded') [result, phase] = await Promise.all([api.result(id), api.phase(id)]);
    }
    renderSummary();
    if (current === null) select(initialTab && TABS.some((t) => t[0] === initialTab) ? initialTab : 'progress');
    else if (current !== 'progress') build(current);
    document.body.dataset.solveState = job.state;
    return !FINISHED.has(job.state);
  }, 1000);

  return () => {
    stop();
    for (const c of cleanups) c && c();
    destroyCharts();
  };
}

export function terrainText(result) {
  const d = result.problem.terrain.distribution;
  const unit = result.terrain.unit;
  const range = d.type === 'discrete' ? `{${d.values.join(', ')}}` : `[${d.low}, ${d.high}]`;
  return `${d.type} ${range} ${unit}, nominal ${result.terrain.nominal} ${unit}`;
}
