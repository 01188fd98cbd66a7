// Sweeps (POST /api/v1/sweeps): one base problem solved at many points, each point walked on
// rough terrain. The API has no list of sweeps, so the page keeps the ids it submitted or opened
// in localStorage and opens any other by id.
//   #/sweeps          submit a sweep as JSON, open one by id, the recent sweeps
//   #/sweeps/ID       its status (points counted by state, live), its table and its plot

import { api, ApiError } from './api.js';
import { axis, chartCard, downloadText, makeChart, SERIES, withAlpha } from './charts.js';
import { clear, el, formatNumber, formatTime, poll, stateBadge, tableWrap } from './dom.js';
import { examplePicker } from './examples.js';

const POLL_MS = 1500;
const RECENT_KEY = 'rlc-sweeps';
const META_KEY = 'rlc-sweep-labels';
const MAX_RECENT = 20;
const STATES = ['queued', 'solving', 'simulating', 'succeeded', 'unverified', 'failed', 'cancelled'];
const Y_COLUMNS = [
  ['survival', 'survival (share of walkers)'],
  ['mean_steps', 'mean steps'],
  ['objective', 'objective value'],
  ['iterations', 'Ipopt iterations'],
  ['solve_seconds', 'solve time (s)'],
];
const MARKERS = ['circle', 'rect', 'triangle', 'rectRot', 'crossRot', 'star', 'rectRounded'];

export function recentSweeps() {
  try {
    const list = JSON.parse(localStorage.getItem(RECENT_KEY) || '[]');
    return Array.isArray(list) ? list.filter((id) => typeof id === 'string') : [];
  } catch {
    return [];
  }
}

function remember(id) {
  const list = [id, ...recentSweeps().filter((x) => x !== id)].slice(0, MAX_RECENT);
  localStorage.setItem(RECENT_KEY, JSON.stringify(list));
}

function forget(id) {
  localStorage.setItem(RECENT_KEY, JSON.stringify(recentSweeps().filter((x) => x !== id)));
  const meta = sweepMeta();
  delete meta[id];
  localStorage.setItem(META_KEY, JSON.stringify(meta));
}

// What the labels need of a sweep submitted from this page (its base's model and terrain), for
// before any point is solved (the API returns the problem only with a solved point's result).
function sweepMeta() {
  try {
    const meta = JSON.parse(localStorage.getItem(META_KEY) || '{}');
    return meta && typeof meta === 'object' && !Array.isArray(meta) ? meta : {};
  } catch {
    return {};
  }
}

function rememberMeta(id, base) {
  if (!base || typeof base !== 'object') return;
  const meta = sweepMeta();
  const recent = new Set(recentSweeps());
  for (const k of Object.keys(meta)) if (!recent.has(k)) delete meta[k];
  meta[id] = { model: { name: base.model && base.model.name }, terrain: { parameter: base.terrain && base.terrain.parameter, unit: base.terrain && base.terrain.unit } };
  localStorage.setItem(META_KEY, JSON.stringify(meta));
}

// An axis or legend label for an override's JSON pointer, with its unit where the problem (or the
// registry's entry of its model, `models`) says.
export function pointerLabel(pointer, problem, models = []) {
  const parts = pointer.split('/').slice(1).map((p) => p.replace(/~1/g, '/').replace(/~0/g, '~'));
  const terrain = problem && problem.terrain;
  const unit = terrain && terrain.unit ? ` (${terrain.unit})` : '';
  const parameter = terrain && terrain.parameter ? terrain.parameter : 'terrain';
  const key = parts.join('/');
  if (parts[0] === 'terrain' && parts[1] === 'distribution' && parts.length === 3 && parts[2] !== 'type') {
    return `${parameter} ${parts[2]}${unit}`;
  }
  if (key === 'terrain/nominal') return `nominal ${parameter}${unit}`;
  if (key === 'terrain/samples/count') return 'terrain samples';
  if (key === 'transcription/knots') return 'knots';
  if (parts[0] === 'lqr' && (parts[1] === 'Q' || parts[1] === 'R') && parts.length === 3) return `${parts[1]}[${parts[2]}]`;
  if (key === 'lqr/discount') return 'discount';
  if (parts[0] === 'model' && parts[1] === 'input_limits' && parts.length === 3) {
    const u = models.find((m) => m.name === problem?.model?.name)?.input_units?.[0] || '';
    return `input limit ${parts[2] === '0' ? 'low' : 'high'}${u ? ` (${u})` : ''}`;
  }
  if (parts[0] === 'model' && parts[1] === 'parameters' && parts.length === 3) return parts[2];
  if (parts.length === 1) return parts[0];
  return pointer;
}

function valueText(v) {
  return typeof v === 'number' ? formatNumber(v, 6) : typeof v === 'string' ? v : JSON.stringify(v);
}

// The override pointers of a table, in the order of its first row.
export function overridePointers(table) {
  const seen = [];
  for (const row of table.rows) for (const p of Object.keys(row.overrides || {})) if (!seen.includes(p)) seen.push(p);
  return seen;
}

// The plot's series: rows grouped by the values of every override but x, each sorted by x.
// Returns [{key, others: {pointer: value}, data: [{x, y, point}]}].
export function sweepSeries(table, xPointer, yColumn) {
  const groups = new Map();
  for (const row of table.rows) {
    const x = row.overrides ? row.overrides[xPointer] : undefined;
    if (typeof x !== 'number') continue;
    const others = {};
    for (const [p, v] of Object.entries(row.overrides)) if (p !== xPointer) others[p] = v;
    const key = JSON.stringify(Object.entries(others).sort(([a], [b]) => (a < b ? -1 : a > b ? 1 : 0)));
    if (!groups.has(key)) groups.set(key, { key, others, data: [] });
    const y = row[yColumn];
    groups.get(key).data.push({ x, y: typeof y === 'number' ? y : null, point: row.point });
  }
  const series = [...groups.values()];
  for (const s of series) s.data.sort((a, b) => a.x - b.x || a.point - b.point);
  return series;
}

// A sweep's state for people: "partly failed" (some points solved and walked, some not).
export function sweepStateText(state) {
  return state === 'partly_failed' ? 'partly failed' : state;
}

function sweepBadge(state) {
  return el('span', { class: `badge state-${state}`, text: sweepStateText(state) });
}

// The table as CSV: point, one column per override pointer, then the table's columns; the
// overrides' values as JSON where they are not numbers.
export function sweepCsv(table) {
  const pointers = overridePointers(table);
  const columns = table.columns.filter((c) => c !== 'point' && c !== 'overrides');
  const cell = (v) => {
    if (v === null || v === undefined) return '';
    const text = typeof v === 'string' ? v : JSON.stringify(v);
    return /[",\n]/.test(text) ? `"${text.replace(/"/g, '""')}"` : text;
  };
  const rows = [['point', ...pointers, ...columns].map(cell).join(',')];
  for (const row of table.rows) {
    rows.push([row.point, ...pointers.map((p) => row.overrides[p]), ...columns.map((c) => row[c])].map(cell).join(','));
  }
  return `${rows.join('\n')}\n`;
}

export async function mountSweeps(view, ctx, id) {
  return id ? mountSweep(view, ctx, id) : mountSweepIndex(view, ctx, (await ctx.examples()).sweeps);
}

function mountSweepIndex(view, ctx, examples) {
  const text = el('textarea', { id: 'sweep-json-text', rows: 24, spellcheck: 'false', 'aria-label': 'Sweep JSON',
    'aria-describedby': 'sweep-json-errors' });
  // The textarea starts from the catalogue's first sweep (examples/catalog.json).
  let picked = examples[0] || null;
  const show = (entry) => { text.value = entry ? JSON.stringify(entry.sweep, null, 2) : ''; };
  show(picked);
  const picker = examplePicker(examples, (entry) => { picked = entry; show(entry); showErrors([]); },
    { id: 'sweep-example-picker', legend: 'Start from an example sweep' });
  picker.select(picked ? picked.file : '');
  const errors = el('div', { id: 'sweep-json-errors', class: 'field-error', 'aria-live': 'polite', hidden: true });
  const submit = el('button', { type: 'submit', id: 'submit-sweep', text: 'Submit sweep' });
  const reset = el('button', { type: 'button', class: 'secondary', text: 'Reset to the example', hidden: !picked,
    onclick: () => { show(picked); showErrors([]); } });

  function showErrors(list) {
    clear(errors);
    errors.hidden = list.length === 0;
    text.setAttribute('aria-invalid', list.length ? 'true' : 'false');
    if (list.length === 0) return;
    errors.append(el('ul', { class: 'reasons' }, list.map((e) => el('li', { dataset: { pointer: e.pointer } },
      el('code', { text: e.pointer || '(document)' }), ' ', e.message))));
  }

  const form = el('form', { id: 'sweep-form', novalidate: true },
    el('label', { for: 'sweep-json-text', class: 'hint',
      text: 'A base problem, a "grid" of {pointer, values} (every combination) or a list of "points" (override objects), the "simulation" of each point, and optionally a "warm_start" {along: the pointer of one grid axis} that starts each point from the result of its neighbour.' }),
    text, errors, el('div', { class: 'actions' }, submit, reset));
  form.addEventListener('submit', async (event) => {
    event.preventDefault();
    let body;
    try {
      body = JSON.parse(text.value);
    } catch (e) {
      showErrors([{ pointer: '', message: `is not valid JSON: ${e.message}` }]);
      return;
    }
    if (body === null || typeof body !== 'object' || Array.isArray(body)) {
      showErrors([{ pointer: '', message: 'must be an object' }]);
      return;
    }
    submit.disabled = true;
    try {
      const status = await api.submitSweep(body);
      showErrors([]);
      remember(status.id);
      rememberMeta(status.id, body.base);
      ctx.navigate(`#/sweeps/${status.id}`);
    } catch (e) {
      if (e instanceof ApiError && Array.isArray(e.problem.errors) && e.problem.errors.length > 0) {
        showErrors(e.problem.errors.map((x) => {
          const pointer = typeof x.pointer === 'string' ? x.pointer : '';
          const raw = x.detail || x.message || e.message;
          return { pointer, message: pointer && raw.startsWith(`${pointer} `) ? raw.slice(pointer.length + 1) : raw };
        }));
      } else {
        showErrors([{ pointer: '', message: e instanceof ApiError && e.status ? `${e.problem.title || `HTTP ${e.status}`}: ${e.message}` : e.message }]);
      }
    } finally {
      submit.disabled = false;
    }
  });

  const idInput = el('input', { id: 'sweep-open-id', type: 'text', class: 'mono', placeholder: 'sweep id', 'aria-label': 'Sweep id',
    autocomplete: 'off', spellcheck: 'false' });
  const openForm = el('form', { id: 'sweep-open', class: 'toolbar' }, idInput, el('button', { type: 'submit', text: 'Open' }));
  openForm.addEventListener('submit', (event) => {
    event.preventDefault();
    const wanted = idInput.value.trim();
    if (wanted) ctx.navigate(`#/sweeps/${encodeURIComponent(wanted)}`);
  });

  const recentBody = el('tbody');
  const recentTable = el('table', { class: 'jobs', id: 'sweeps-table' },
    el('caption', { class: 'sr-only', text: 'Sweeps submitted or opened in this browser, newest first' }),
    el('thead', {}, el('tr', {}, ['Sweep', 'State', 'Points', ...STATES, 'Submitted', '']
      .map((h, i) => el('th', { scope: 'col', class: i >= 2 && i < 3 + STATES.length ? 'num' : null, text: h })))),
    recentBody);

  view.append(
    el('section', { class: 'card' },
      el('div', { class: 'card-head' }, el('h2', { text: 'Sweeps' }), openForm),
      el('p', { class: 'hint', text: 'The server keeps no list of sweeps: these are the ones submitted or opened in this browser.' }),
      tableWrap(recentTable)),
    el('section', { class: 'card form-card' }, el('h2', { text: 'New sweep' }), picker.node, form));

  async function refreshRecent() {
    const ids = recentSweeps();
    const statuses = await Promise.all(ids.map((x) => api.sweep(x).catch((e) => ({ id: x, missing: e }))));
    clear(recentBody);
    if (ids.length === 0) recentBody.append(el('tr', {}, el('td', { colspan: 4 + STATES.length, class: 'empty', text: 'No sweeps yet in this browser.' })));
    for (const s of statuses) {
      const drop = el('button', { type: 'button', class: 'secondary small', text: 'Forget', 'aria-label': `Forget sweep ${s.id}`,
        onclick: () => { forget(s.id); refreshRecent(); } });
      if (s.missing) {
        recentBody.append(el('tr', { dataset: { sweepId: s.id, state: 'missing' } },
          el('td', { class: 'mono', text: s.id }),
          el('td', { colspan: 2 + STATES.length, text: s.missing.status === 404 ? 'not on this server' : s.missing.message }),
          el('td', {}, drop)));
        continue;
      }
      recentBody.append(el('tr', { dataset: { sweepId: s.id, state: s.state } },
        el('td', {}, el('a', { href: `#/sweeps/${s.id}`, class: 'mono', text: s.id })),
        el('td', {}, sweepBadge(s.state)),
        el('td', { class: 'num', text: s.point_count }),
        STATES.map((k) => el('td', { class: 'num', text: s.counts[k] })),
        el('td', { text: formatTime(s.created_at) }),
        el('td', {}, drop)));
    }
    return statuses.some((s) => !s.missing && s.state === 'running');
  }
  return poll(async () => {
    const running = await refreshRecent();
    return running ? undefined : false;
  }, 3000);
}

function mountSweep(view, ctx, id) {
  const badge = el('span', { id: 'sweep-state' });
  const counts = el('dl', { class: 'summary', id: 'sweep-counts' });
  const note = el('p', { class: 'hint', role: 'status', 'aria-live': 'polite', id: 'sweep-note' });
  const message = el('div', { class: 'error-box', role: 'alert', hidden: true, id: 'sweep-error' });
  const tableBox = el('div');
  const cancelButton = el('button', { type: 'button', class: 'danger', id: 'cancel-sweep', hidden: true, text: 'Cancel sweep' });
  const exportCsv = el('button', { type: 'button', class: 'secondary', id: 'export-sweep-csv', disabled: true, text: 'Table CSV' });
  const ySelect = el('select', { id: 'sweep-y' }, Y_COLUMNS.map(([v, t]) => el('option', { value: v, text: t })));
  const xSelect = el('select', { id: 'sweep-x' });
  const { card: plotCard, canvas } = chartCard('Sweep', 'sweep', {
    description: 'The chosen column against one override, one series per value of the other overrides. Points whose walk has not finished are gaps.',
    height: 380, exportName: `sweep-${id}`,
  });
  plotCard.dataset.figure = 'sweep';
  plotCard.querySelector('.card-head').after(el('div', { class: 'toolbar' },
    el('label', { for: 'sweep-y', text: 'Plot' }), ySelect, el('label', { for: 'sweep-x', text: 'against' }), xSelect));
  plotCard.hidden = true;

  view.append(
    el('section', { class: 'card' },
      el('div', { class: 'card-head' },
        el('div', { class: 'title-row' }, el('h2', {}, 'Sweep ', el('span', { class: 'mono', text: id })), badge),
        el('div', { class: 'toolbar' }, cancelButton, el('a', { class: 'button secondary', href: '#/sweeps', text: 'All sweeps' }))),
      counts, note, message),
    plotCard,
    el('section', { class: 'card' },
      el('div', { class: 'card-head' }, el('h3', { text: 'Result table' }), el('div', { class: 'toolbar' }, exportCsv)),
      tableWrap(tableBox)));

  let table = null;
  let problem = sweepMeta()[id] || null;  // for units: the base if submitted here, else a solved point's problem
  let problemFetched = false;
  let registry = [];  // GET /api/v1/models, for the input's unit
  let pointers = [];

  ySelect.addEventListener('change', plot);
  xSelect.addEventListener('change', plot);
  exportCsv.addEventListener('click', () => {
    if (table) downloadText(sweepCsv(table), `rlc-sweep-${id}.csv`, 'text/csv');
  });
  cancelButton.addEventListener('click', async () => {
    cancelButton.disabled = true;
    cancelButton.textContent = 'Cancelling…';
    try {
      renderStatus(await api.cancelSweep(id));
    } catch (e) {
      message.hidden = false;
      message.textContent = `Cannot cancel the sweep: ${e.message}`;
      cancelButton.disabled = false;
      cancelButton.textContent = 'Cancel sweep';
    }
  });

  function renderStatus(status) {
    clear(badge).append(sweepBadge(status.state));
    document.body.dataset.sweepState = status.state;
    cancelButton.hidden = status.state !== 'running';
    clear(counts);
    counts.append(el('div', { dataset: { count: 'points' } }, el('dt', { text: 'points' }), el('dd', { text: status.point_count })));
    for (const k of STATES) {
      counts.append(el('div', { dataset: { count: k } }, el('dt', { text: k }), el('dd', { text: status.counts[k] })));
    }
    const notDone = status.counts.failed + status.counts.cancelled;
    const outcome = status.state === 'partly_failed' || status.state === 'failed'
      ? ` · ${status.counts.succeeded} of ${status.point_count} points succeeded, ${status.counts.failed} failed` +
        (status.counts.cancelled ? `, ${status.counts.cancelled} cancelled` : '') + ' (the table says why)'
      : status.state === 'unverified'
        ? ` · ${status.counts.unverified} of ${status.point_count} points from unverified solves (the table says which checks failed)`
        : status.state === 'cancelled' ? ` · cancelled: ${status.counts.succeeded} of ${status.point_count} points had succeeded` : '';
    note.textContent = `Submitted ${formatTime(status.created_at)}` + outcome +
      (status.state === 'running' ? ` · updating every ${POLL_MS / 1000} s · ${new Date().toLocaleTimeString()}` : '');
    note.dataset.notDone = notDone;
  }

  function renderTable() {
    const head = ['point', ...pointers.map((p) => pointerLabel(p, problem, registry)), 'state', 'objective value', 'mean steps', 'survival',
      'iterations', 'solve s', 'warm start from', 'solve', 'reason'];
    const numeric = new Set(['point', 'objective value', 'mean steps', 'survival', 'iterations', 'solve s', 'warm start from']);
    const numericPointer = new Set(pointers.filter((p) => table.rows.every((r) => !(p in r.overrides) || typeof r.overrides[p] === 'number')));
    clear(tableBox).append(el('table', { class: 'jobs', id: 'sweep-table' },
      el('caption', { class: 'sr-only', text: `Sweep ${id}: one row per point` }),
      el('thead', {}, el('tr', {}, head.map((h, i) => el('th', {
        scope: 'col', class: numeric.has(h) || (i >= 1 && i <= pointers.length && numericPointer.has(pointers[i - 1])) ? 'num' : null,
        title: i >= 1 && i <= pointers.length ? pointers[i - 1] : null, text: h,
      })))),
      el('tbody', {}, table.rows.map((row) => el('tr', { dataset: { point: row.point, state: row.state } },
        el('td', { class: 'num', text: row.point }),
        pointers.map((p) => el('td', { class: numericPointer.has(p) ? 'num' : null, dataset: { pointer: p }, text: p in row.overrides ? valueText(row.overrides[p]) : '' })),
        el('td', {}, stateBadge(row.state)),
        el('td', { class: 'num', dataset: { column: 'objective' }, text: formatNumber(row.objective, 6) }),
        el('td', { class: 'num', dataset: { column: 'mean_steps' }, text: formatNumber(row.mean_steps, 6) }),
        el('td', { class: 'num', dataset: { column: 'survival' }, text: formatNumber(row.survival, 6) }),
        el('td', { class: 'num', dataset: { column: 'iterations' }, text: formatNumber(row.iterations, 6) }),
        el('td', { class: 'num', dataset: { column: 'solve_seconds' }, text: formatNumber(row.solve_seconds, 3) }),
        el('td', { class: 'num', dataset: { column: 'warm_start_from' }, text: formatNumber(row.warm_start_from, 6) }),
        // A point of a warm-started sweep has no solve until its neighbour has ended.
        el('td', {}, row.solve_id
          ? el('a', { href: `#/solves/${row.solve_id}`, class: 'mono', text: row.solve_id })
          : el('span', { class: 'hint', text: 'waits for its neighbour' })),
        el('td', { class: 'reason', dataset: { column: 'reason' }, text: row.reason || '' }))))));
    exportCsv.disabled = false;
  }

  function plot() {
    const numericPointers = pointers.filter((p) => table.rows.some((r) => typeof r.overrides[p] === 'number'));
    if (numericPointers.length === 0) {
      plotCard.hidden = true;
      return;
    }
    // Rebuilt only when the choices change, so polling does not disturb a focused select.
    const options = JSON.stringify(numericPointers.map((p) => [p, pointerLabel(p, problem, registry)]));
    if (xSelect.dataset.options !== options) {
      const wanted = xSelect.value;
      clear(xSelect).append(...numericPointers.map((p) => el('option', { value: p, text: pointerLabel(p, problem, registry) })));
      xSelect.value = numericPointers.includes(wanted) ? wanted : numericPointers[0];
      xSelect.dataset.options = options;
    }
    plotCard.hidden = false;
    const x = xSelect.value, y = ySelect.value;
    const series = sweepSeries(table, x, y);
    const datasets = series.map((s, i) => {
      const color = SERIES[i % SERIES.length];
      const others = Object.entries(s.others);
      const label = others.length ? others.map(([p, v]) => `${pointerLabel(p, problem, registry)} = ${valueText(v)}`).join(', ') : pointerLabel(x, problem, registry);
      return {
        rlcKey: s.key, label, data: s.data.map(({ x: px, y: py }) => ({ x: px, y: py })),
        showLine: true, spanGaps: false, borderColor: color, backgroundColor: withAlpha(color, 0.35), borderWidth: 2,
        pointStyle: MARKERS[i % MARKERS.length], pointRadius: 6, pointHoverRadius: 8,
        clip: false,  // a survival of 0 or 1 sits on the axis' edge: draw the whole marker
      };
    });
    const yTitle = Y_COLUMNS.find(([v]) => v === y)[1];
    plotCard.querySelector('h3').textContent = `${yTitle} against ${pointerLabel(x, problem, registry)}`;
    canvas.setAttribute('aria-label', `${yTitle} against ${pointerLabel(x, problem, registry)}, ${series.length} series`);
    makeChart('sweep', canvas, {
      type: 'scatter',
      data: { datasets },
      options: {
        scales: {
          x: axis(pointerLabel(x, problem, registry)),
          y: axis(yTitle, y === 'survival' ? { min: 0, max: 1 } : {}),
        },
        plugins: { legend: { position: 'bottom' } },
      },
    });
  }

  async function refresh() {
    const [status, result] = await Promise.all([api.sweep(id), api.sweepResult(id)]);
    if (registry.length === 0) registry = await ctx.models().catch(() => []);
    message.hidden = true;
    remember(id);
    table = result;
    pointers = overridePointers(table);
    if (!problemFetched) {
      const solved = table.rows.find((r) => r.objective !== null);
      if (solved) {
        problemFetched = true;
        try {
          problem = (await api.result(solved.solve_id)).problem;
        } catch (e) {
          console.warn('no problem for the sweep\'s units:', e.message);
        }
      }
    }
    renderStatus(status);
    renderTable();
    plot();
    document.body.dataset.sweepRendered = `${status.state}:${STATES.map((k) => status.counts[k]).join(',')}`;
    return status.state === 'running' ? undefined : false;
  }

  const stop = poll(async () => {
    try {
      return await refresh();
    } catch (e) {
      message.hidden = false;
      message.textContent = e instanceof ApiError && e.status === 404 ? `No sweep with id ${id} on this server.` : `Cannot read the sweep: ${e.message}`;
      if (e instanceof ApiError && e.status === 404) {
        document.body.dataset.sweepState = 'missing';
        return false;
      }
      return undefined;
    }
  }, POLL_MS);
  return () => {
    stop();
    delete document.body.dataset.sweepState;
    delete document.body.dataset.sweepRendered;
  };
}
