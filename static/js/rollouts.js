// Rough-terrain rollouts of a finished solve (the paper's Figs. 10 and 11): a form that posts
// POST /api/v1/simulations with "record", the recorded phase trajectories drawn over the nominal
// tape, and the steps-to-fall histogram.

import { api, ApiError, listAll } from './api.js';
import { axis, chartCard, COLORS, lineDataset, makeChart, SERIES, withAlpha, xy } from './charts.js';
import { clear, el, formatNumber, formatTime, poll } from './dom.js';
import { fmt } from './validate.js';
import { fallReasonText, stateTitle } from './figures.js';

// Server limits (server/api.h ApiLimits defaults); the server reports its own if they differ.
const MAX_WALKERS = 500;
const MAX_SIMULATED_STEPS = 5000000;

export function terrainRange(problem) {
  const d = problem.terrain.distribution;
  if (d.type === 'discrete') return [Math.min(...d.values), Math.max(...d.values)];
  return [d.low, d.high];
}

export function mountRollouts(panel, { id, result, phase, shared, models }) {
  const unit = result.terrain.unit;
  const words = phase.viewer.words;  // the model's (HybridModel::Viewer)
  const [lo, hi] = terrainRange(result.problem);
  const fields = {};
  const num = (name, label, value, hint, pointer, attrs = {}) => {
    const input = el('input', { type: 'number', step: 'any', id: `sim-${name}`, name, value: String(value), ...attrs });
    const error = el('p', { class: 'field-error', id: `sim-${name}-error`, hidden: true });
    input.setAttribute('aria-describedby', `sim-${name}-hint sim-${name}-error`);
    fields[pointer] = { input, error };
    return el('div', { class: 'field', dataset: { pointer } }, el('label', { for: input.id, text: label }), input,
      el('p', { class: 'hint', id: `sim-${name}-hint`, text: hint }), error);
  };
  const indexSelect = el('select', { id: 'sim-index', name: 'index' },
    el('option', { value: 'time', text: 'time' }), el('option', { value: 'phase', text: 'phase' }));
  indexSelect.value = result.tracking.index;
  const indexError = el('p', { class: 'field-error', hidden: true });
  fields['/index'] = { input: indexSelect, error: indexError };
  const runButton = el('button', { type: 'submit', id: 'run-simulation', text: 'Run simulation' });
  const formError = el('div', { class: 'error-box', role: 'alert', hidden: true, id: 'simulation-error' });
  const status = el('p', { class: 'hint', role: 'status', id: 'simulation-status', 'aria-live': 'polite' });
  const previous = el('select', { id: 'previous-simulations', 'aria-label': 'Earlier simulations of this solve' });
  const output = el('div', { id: 'rollout-output' });

  const form = el('form', { id: 'simulation-form', novalidate: true },
    el('div', { class: 'grid' },
      num('walkers', 'Walkers', 20, `1 to ${MAX_WALKERS}`, '/walkers', { step: '1', min: '1' }),
      num('steps', 'Steps', 100, 'per walker', '/steps', { step: '1', min: '1' }),
      num('seed', 'Seed', 1, '>= 0', '/seed', { step: '1', min: '0' }),
      num('low', `Terrain low (${unit})`, lo, 'uniform on [low, high]', '/terrain/low'),
      num('high', `Terrain high (${unit})`, hi, '', '/terrain/high'),
      el('div', { class: 'field' }, el('label', { for: 'sim-index', text: 'Tracking index' }), indexSelect, el('p', { class: 'hint', text: 'how the controller reads the tape' }), indexError),
      num('record-walkers', 'Record walkers', 3, '0 to 20 trajectories kept', '/record/walkers', { step: '1', min: '0', max: '20' }),
      num('record-steps', 'Record steps', 20, '0 to 200 steps each', '/record/steps', { step: '1', min: '0', max: '200' })),
    formError,
    el('div', { class: 'actions' }, runButton, status));

  fields['/terrain'] = fields['/terrain/low'];  // range errors name the whole terrain object

  panel.append(
    el('section', { class: 'card' },
      el('div', { class: 'card-head' }, el('h3', { text: 'Rough-terrain rollouts' }),
        el('div', { class: 'toolbar' }, el('label', { for: 'previous-simulations', class: 'toolbar-label', text: 'Show:' }), previous)),
      el('p', { class: 'hint', text: `Walkers track the tape with the time-varying LQR controller on ${words.terrain} drawn per step; recorded walkers' trajectories are drawn over the nominal tape (the paper's Figs. 10 and 11)${phase.viewer.recording ? `. ${phase.viewer.recording}` : ''}.` }),
      form),
    output);

  const read = (pointer) => {
    const v = fields[pointer].input.value.trim();
    return v === '' ? null : Number(v);
  };

  let spec = null;
  models().then((list) => { spec = list.find((m) => m.name === result.model.name)?.terrain || null; }).catch(() => {});

  function check(body) {
    const errors = [];
    const int = (v) => typeof v === 'number' && Number.isInteger(v);
    if (!int(body.walkers) || body.walkers < 1 || body.walkers > MAX_WALKERS) errors.push(['/walkers', `must be an integer in [1, ${MAX_WALKERS}]`]);
    if (!int(body.steps) || body.steps < 1) errors.push(['/steps', 'must be an integer >= 1']);
    else if (int(body.walkers) && body.walkers * body.steps > MAX_SIMULATED_STEPS) errors.push(['/steps', `must be >= 1 with walkers x steps <= ${MAX_SIMULATED_STEPS}`]);
    if (!int(body.seed) || body.seed < 0) errors.push(['/seed', 'must be a non-negative integer']);
    const { low, high } = body.terrain;
    if (!Number.isFinite(low)) errors.push(['/terrain/low', 'must be a number']);
    if (!Number.isFinite(high)) errors.push(['/terrain/high', 'must be a number']);
    if (Number.isFinite(low) && Number.isFinite(high)) {
      if (!(low < high)) errors.push(['/terrain/low', 'must be < high']);
      else if (spec) {
        const scale = unit === 'deg' ? Math.PI / 180 : 1;
        if (low * scale < spec.minimum || high * scale > spec.maximum) {
          errors.push(['/terrain', `must lie in the model's ${spec.parameter} range [${fmt(spec.minimum / scale)}, ${fmt(spec.maximum / scale)}] ${unit}`]);
        }
      }
    }
    if (!int(body.record.walkers) || body.record.walkers < 0 || body.record.walkers > 20) errors.push(['/record/walkers', 'must be an integer in [0, 20]']);
    if (!int(body.record.steps) || body.record.steps < 0 || body.record.steps > 200) errors.push(['/record/steps', 'must be an integer in [0, 200]']);
    return errors;
  }

  function showErrors(errors, origin) {
    for (const f of Object.values(fields)) {
      f.error.hidden = true;
      f.error.textContent = '';
      f.input.removeAttribute('aria-invalid');
    }
    formError.hidden = true;
    clear(formError);
    let firstInput = null;
    for (const [pointer, message] of errors) {
      let p = pointer, f = null;
      while (p && !(f = fields[p])) p = p.slice(0, p.lastIndexOf('/'));
      if (f && f.error.hidden) {
        f.error.textContent = message;
        f.error.hidden = false;
        f.error.dataset.origin = origin;
        f.input.setAttribute('aria-invalid', 'true');
        firstInput = firstInput || f.input;
      } else if (!f) {
        formError.hidden = false;
        formError.append(el('p', {}, el('code', { text: pointer || '(document)' }), ' ', message));
      }
    }
    if (firstInput) firstInput.focus();
  }

  let stopPoll = null;
  form.addEventListener('submit', async (event) => {
    event.preventDefault();
    const body = {
      solve_id: id, walkers: read('/walkers'), steps: read('/steps'), seed: read('/seed'),
      terrain: { low: read('/terrain/low'), high: read('/terrain/high') }, index: indexSelect.value,
      record: { walkers: read('/record/walkers'), steps: read('/record/steps') },
    };
    const errors = check(body);
    showErrors(errors, 'client');
    if (errors.length) return;
    runButton.disabled = true;
    status.textContent = 'Submitting…';
    let sim;
    try {
      sim = await api.submitSimulation(body);
    } catch (e) {
      runButton.disabled = false;
      status.textContent = '';
      if (e instanceof ApiError && e.pointer !== null) {
        const raw = e.problem.errors?.[0]?.detail || e.message;
        showErrors([[e.pointer, raw.startsWith(`${e.pointer} `) ? raw.slice(e.pointer.length + 1) : raw]], 'server');
      } else {
        showErrors([['', e.message]], 'server');
      }
      return;
    }
    if (stopPoll) stopPoll();
    stopPoll = poll(async () => {
      const job = await api.simulation(sim.id);
      status.textContent = `Simulation ${job.id}: ${job.state}`;
      if (job.state === 'queued' || job.state === 'running') return true;
      runButton.disabled = false;
      if (job.state === 'succeeded') {
        await show(job);
        await refreshPrevious(job.id);
      } else {
        showErrors([['', `the simulation ${job.state}${job.error ? ': ' + job.error : ''}`]], 'server');
      }
      return false;
    }, 500);
  });

  async function refreshPrevious(selectedId) {
    // The server applies solve_id after cutting the page, so follow the cursors.
    const items = await listAll(api.listSimulations, { solve_id: id, state: 'succeeded', limit: 100 });
    clear(previous);
    previous.append(el('option', { value: '', text: items.length ? 'an earlier simulation…' : 'no earlier simulations' }));
    for (const job of items) {
      previous.append(el('option', { value: job.id, text: `${job.id} · ${formatTime(job.created_at)} · mean ${formatNumber(job.objective_value)} steps` }));
    }
    previous.value = selectedId || shared.simulation?.id || '';
  }
  previous.addEventListener('change', async () => {
    if (!previous.value) return;
    try {
      await show(await api.simulation(previous.value));
    } catch (e) {
      status.textContent = `Cannot load simulation ${previous.value}: ${e.message}`;
    }
  });

  async function show(job) {
    const sim = await api.simulationResult(job.id);
    shared.simulation = job;
    shared.simulationResult = sim;
    for (const listener of shared.listeners) listener();
    renderOutput(sim, job);
  }

  // The form shows the settings of the simulation on display.
  function syncForm(sim) {
    const set = (pointer, v) => { if (v !== undefined && v !== null) fields[pointer].input.value = String(v); };
    set('/walkers', sim.walker_count);
    set('/steps', sim.steps);
    set('/seed', sim.seed);
    set('/terrain/low', sim.terrain?.low);
    set('/terrain/high', sim.terrain?.high);
    if (sim.index) indexSelect.value = sim.index;
  }

  function renderOutput(sim, job) {
    syncForm(sim);
    clear(output);
    const reasons = {};
    for (const w of sim.walkers) {
      if (!w.survived) {
        const reason = fallReasonText(words, w.fall_reason);
        reasons[reason] = (reasons[reason] || 0) + 1;
      }
    }
    output.append(el('section', { class: 'card', id: 'rollout-summary', dataset: { simulationId: job.id } },
      el('div', { class: 'card-head' }, el('h3', { text: `Simulation ${job.id}` })),
      el('p', {}, `${sim.survivors} of ${sim.walker_count} walkers survived ${sim.steps} steps on ${sim.terrain.distribution} ` +
        `[${fmt(sim.terrain.low)}, ${fmt(sim.terrain.high)}] ${sim.terrain.unit} (seed ${sim.seed}, ${sim.index} index); ` +
        `mean ${formatNumber(sim.mean_steps)} steps, median ${formatNumber(sim.median_steps)}.`),
      Object.keys(reasons).length
        ? el('ul', { class: 'reasons' }, Object.entries(reasons).map(([r, n]) => el('li', { text: `${n} × ${r}` })))
        : null));
    const grid = el('div', { class: 'chart-grid' });
    output.append(grid);
    const nx = result.model.state_names.length;
    const recorded = sim.walkers.map((w, index) => ({ w, index })).filter(({ w }) => w.trajectory.length > 0);
    phase.pairs.forEach((pair, i) => {
      const idChart = `rollout-${pair.name}`;
      const { card, canvas } = chartCard(`Rollouts: ${pair.name}`, idChart, {
        description: `${recorded.length} recorded walker${recorded.length === 1 ? '' : 's'} (gaps at ${words.resets}) over the nominal tape.`,
        height: 380,
      });
      card.dataset.figure = idChart;
      grid.append(card);
      const datasets = [lineDataset('nominal', 'nominal tape', xy(pair.nominal.x, pair.nominal.y), COLORS.black, { borderWidth: 3, order: 0 })];
      recorded.forEach(({ w, index }, r) => {
        const color = SERIES[r % SERIES.length];
        datasets.push(lineDataset(`walker-${index}`, `walker ${index + 1} (${w.steps} steps)`, walkerPoints(w, i, i + nx / 2),
          withAlpha(color, 0.75), { borderWidth: 1.3, order: 1 }));
      });
      makeChart(idChart, canvas, {
        type: 'scatter',
        data: { datasets },
        options: {
          scales: {
            x: axis(stateTitle(phase, pair.x_label)),
            y: axis(stateTitle(phase, pair.y_label)),
          },
          plugins: { legend: { position: 'bottom' } },
        },
      });
    });
    const { card, canvas } = chartCard('Steps to fall', 'histogram', {
      description: `Walkers per number of steps before a fall; the last bar counts the walkers that survived all ${sim.steps} steps.`,
      height: 320,
    });
    card.dataset.figure = 'histogram';
    grid.append(card);
    const h = histogram(sim);
    makeChart('histogram', canvas, {
      type: 'bar',
      data: {
        labels: h.labels,
        datasets: [{
          rlcKey: 'steps_to_fall', rlcSteps: sim.walkers.map((w) => w.steps), rlcBins: h.bins,
          label: 'walkers', data: h.counts,
          backgroundColor: h.bins.map((b) => (b.survived ? COLORS.green : COLORS.vermillion)),
          borderWidth: 0,
        }],
      },
      options: {
        scales: {
          x: { title: { display: true, text: 'steps before the fall' } },
          y: { beginAtZero: true, title: { display: true, text: 'walkers' }, ticks: { precision: 0 } },
        },
        plugins: { legend: { display: false } },
      },
    });
  }

  refreshPrevious().then(async () => {
    // Show the newest earlier simulation straight away.
    if (!shared.simulationResult && previous.options.length > 1) {
      previous.selectedIndex = 1;
      await show(await api.simulation(previous.value));
    } else if (shared.simulationResult) {
      renderOutput(shared.simulationResult, shared.simulation);
    }
  }).catch((e) => { status.textContent = `Cannot list the simulations: ${e.message}`; });

  return () => { if (stopPoll) stopPoll(); };
}

// One walker's recorded steps as x-y points of states i and j, with a gap after each step.
export function walkerPoints(walker, i, j) {
  const points = [];
  walker.trajectory.forEach((step, s) => {
    if (s > 0) {
      const prev = points[points.length - 1];
      points.push({ x: prev.x, y: null });
    }
    for (const x of step.x) points.push({ x: x[i], y: x[j] });
  });
  return points;
}

// Bins of the steps walkers took before falling; survivors in their own last bin.
export function histogram(sim) {
  const total = sim.steps;
  const width = total <= 60 ? 1 : Math.ceil(total / 30);
  const bins = [];
  for (let lo = 0; lo < total; lo += width) bins.push({ lo, hi: Math.min(lo + width, total) - 1, survived: false });
  bins.push({ lo: total, hi: total, survived: true });
  const counts = bins.map(() => 0);
  for (const w of sim.walkers) {
    if (w.survived) counts[counts.length - 1] += 1;
    else counts[Math.min(Math.floor(w.steps / width), bins.length - 2)] += 1;
  }
  const labels = bins.map((b) => (b.survived ? `survived ${total}` : b.lo === b.hi ? String(b.lo) : `${b.lo}–${b.hi}`));
  return { bins, counts, labels };
}
