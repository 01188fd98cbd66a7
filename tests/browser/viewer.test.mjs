// End-to-end test of the browser viewer (static/) against the real rlc server, in Debian's
// headless Chromium driven by playwright-core (no browser download).
//
//   node --test tests/browser/viewer.test.mjs        (or scripts/test-browser.sh)
//
// Environment:
//   RLC_BINARY          the rlc binary (default build/release/server/rlc)
//   RLC_CHROMIUM        the browser (default /usr/bin/chromium)
//   RLC_SCREENSHOT_DIR  where the screenshots of each view go (default artifacts/screenshots)
//
// It picks examples on New solve, submits a small version of the paper's example through the
// form, waits for it, opens each figure, runs a small simulation, does the same for a small SLIP
// runner (its Figs. 6 and 7 and its animation), opens a failed solve, submits a three-point sweep
// (one point fails) from the Sweeps view, cancels another, and checks that every plot
// holds exactly the data the API returns (read from the Chart.js instances the page exposes as
// window.rlcCharts), that the page asks nothing of any host but the server, and that the console
// shows no errors.

import { after, before, describe, it } from 'node:test';
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import net from 'node:net';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';
import { chromium } from 'playwright-core';

const here = path.dirname(fileURLToPath(import.meta.url));
const repo = path.resolve(here, '..', '..');
const binary = process.env.RLC_BINARY ? path.resolve(process.env.RLC_BINARY) : path.join(repo, 'build/release/server/rlc');
const browserPath = process.env.RLC_CHROMIUM || '/usr/bin/chromium';
const shotDir = process.env.RLC_SCREENSHOT_DIR ? path.resolve(process.env.RLC_SCREENSHOT_DIR) : path.join(repo, 'artifacts/screenshots');

const LAPTOP = { width: 1440, height: 900 };

let tmp, server, serverLog = '', base, context, page;
const consoleErrors = [];
const foreignRequests = [];
let expectedRejections = 0;  // 4xx responses the test provokes on purpose (Chromium logs them)
const state = {};

async function freePort() {
  return new Promise((resolve, reject) => {
    const s = net.createServer();
    s.unref();
    s.on('error', reject);
    s.listen(0, '127.0.0.1', () => {
      const { port } = s.address();
      s.close(() => resolve(port));
    });
  });
}

async function getJson(urlPath) {
  const response = await fetch(base + urlPath);
  assert.ok(response.ok, `GET ${urlPath}: HTTP ${response.status}`);
  return response.json();
}

async function postJson(urlPath, body) {
  const response = await fetch(base + urlPath, {
    method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(body),
  });
  assert.ok(response.ok, `POST ${urlPath}: HTTP ${response.status} ${await response.clone().text()}`);
  return response.json();
}

async function shot(name) {
  await page.screenshot({ path: path.join(shotDir, `${name}.png`), fullPage: true });
}

// A chart's data as plain JSON: datasets by key with their points.
async function chartData(id) {
  await page.waitForFunction((chartId) => window.rlcCharts && window.rlcCharts[chartId], id, { timeout: 15000 });
  return page.evaluate((chartId) => {
    const chart = window.rlcCharts[chartId];
    const point = (p) => {
      if (p === null || typeof p !== 'object') return p;
      const out = { x: p.x, y: p.y };
      if (p.terrain !== undefined) out.terrain = p.terrain;
      return out;
    };
    return {
      type: chart.config.type,
      labels: chart.data.labels,
      datasets: chart.data.datasets.map((d) => ({ key: d.rlcKey, label: d.label, data: d.data.map(point), steps: d.rlcSteps, bins: d.rlcBins,
        pointStyle: d.pointStyle, color: d.borderColor })),
      drawn: chart.getDatasetMeta(0).data.length,
      titles: Object.fromEntries(Object.entries(chart.options.scales || {}).map(([k, a]) => [k, a.title && a.title.text])),
      width: chart.width,
      height: chart.height,
    };
  }, id);
}

function dataset(chart, key) {
  const d = chart.datasets.find((s) => s.key === key);
  assert.ok(d, `chart has a dataset "${key}" (has ${chart.datasets.map((s) => s.key).join(', ')})`);
  return d.data;
}

const xy = (xs, ys) => xs.map((x, i) => ({ x, y: ys[i] }));

async function openTab(name) {
  await page.click(`#tab-${name}`);
  await page.waitForFunction((tab) => document.body.dataset.tab === tab, name);
}

async function download(trigger) {
  const [file] = await Promise.all([page.waitForEvent('download', { timeout: 15000 }), trigger()]);
  const filePath = await file.path();
  return { name: file.suggestedFilename(), bytes: fs.readFileSync(filePath) };
}

function assertPng(bytes, what) {
  assert.deepEqual([...bytes.subarray(0, 8)], [0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a], `${what} is a PNG`);
  const width = bytes.readUInt32BE(16), height = bytes.readUInt32BE(20);
  assert.ok(width > 100 && height > 100, `${what} is ${width}x${height}`);
}

async function waitForSolveState(id, wanted, timeout = 90000) {
  await page.waitForFunction(([solveId, s]) => location.hash.startsWith(`#/solves/${solveId}`) && document.body.dataset.solveState === s,
    [id, wanted], { timeout });
}

// The paper's example (examples/compass_gait_robust.json) made small enough for a test.
function smallExample() {
  const example = JSON.parse(fs.readFileSync(path.join(repo, 'examples/compass_gait_robust.json'), 'utf8'));
  example.transcription.knots = 20;
  example.terrain.samples.count = 3;
  return example;
}

// examples/slip_robust.json made small (12 knots, 3 samples: about 350 iterations, 9 s of CPU;
// at 16 knots it takes twice that).
function slipSmall() {
  const example = JSON.parse(fs.readFileSync(path.join(repo, 'examples/slip_robust.json'), 'utf8'));
  example.transcription.knots = 12;
  example.terrain.samples.count = 3;
  return example;
}

// A three-point sweep for the test: the robust and the worst-case cycle of a small compass gait
// (20 knots, 3 samples: seconds each; the effort cycle would take a minute of CPU), each walked
// by 3 walkers for 10 steps, and the robust one cut off after 3 iterations (it fails at once, so
// the sweep is partly failed).
function tinySweep() {
  return {
    base: smallExample(),
    points: [{ '/terrain/distribution/high': 8, '/objective': 'expected_cost_to_go', '/solver/max_iterations': 3000 },
             { '/terrain/distribution/high': 8, '/objective': 'worst_case_cost_to_go', '/solver/max_iterations': 3000 },
             { '/terrain/distribution/high': 8, '/objective': 'expected_cost_to_go', '/solver/max_iterations': 3 }],
    simulation: { walkers: 3, steps: 10, seed: 1 },
  };
}

// The catalogue of examples as the server serves it (examples/catalog.json with each file).
function catalogue() {
  const index = JSON.parse(fs.readFileSync(path.join(repo, 'examples/catalog.json'), 'utf8'));
  const read = (file) => JSON.parse(fs.readFileSync(path.join(repo, 'examples', file), 'utf8'));
  return {
    examples: index.examples.map((e) => ({ ...e, problem: read(e.file) })),
    sweeps: index.sweeps.map((e) => ({ ...e, sweep: read(e.file) })),
  };
}

// Each mutation of the example is rejected by the server (422) and by the client, naming the same field.
async function bothReject(cases, example, validateProblem, models) {
  for (const [name, mutate] of Object.entries(cases)) {
    const problem = example();
    mutate(problem);
    const response = await fetch(`${base}/api/v1/solves`, {
      method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(problem),
    });
    assert.equal(response.status, 422, `${name}: the server rejects it`);
    const serverPointer = (await response.json()).errors[0].pointer;
    const client = validateProblem(problem, models);
    assert.ok(client.length > 0, `${name}: the client rejects it too`);
    assert.equal(client[0].pointer, serverPointer, `${name}: both name the same field`);
  }
}

// One state's values in the phase data (each pair holds two states), for the series `key`.
function stateSeries(phase, name, key) {
  for (const pair of phase.pairs) {
    if (pair.x_label === name) return Array.isArray(pair[key]) ? pair[key].map((p) => p.x) : pair[key].x;
    if (pair.y_label === name) return Array.isArray(pair[key]) ? pair[key].map((p) => p.y) : pair[key].y;
  }
  throw new Error(`no state ${name} in the phase data`);
}

// Runs a simulation from the Rollouts tab and checks its phase plots against the API's result.
async function runSimulation(settings, result, phase) {
  await openTab('rollouts');
  for (const [field, value] of Object.entries(settings)) await page.fill(`#sim-${field}`, String(value));
  const [response] = await Promise.all([
    page.waitForResponse((r) => r.url().endsWith('/api/v1/simulations') && r.request().method() === 'POST'),
    page.click('#run-simulation'),
  ]);
  const id = (await response.json()).id;
  await page.waitForSelector(`#rollout-summary[data-simulation-id="${id}"]`, { timeout: 60000 });
  const sim = await getJson(`/api/v1/simulations/${id}/result`);
  const recorded = sim.walkers.map((w, i) => [w, i]).filter(([w]) => w.trajectory.length > 0);
  assert.equal(recorded.length, settings['record-walkers']);
  const nx = result.model.state_names.length;
  for (const [p, pair] of phase.pairs.entries()) {
    const chart = await chartData(`rollout-${pair.name}`);
    assert.deepEqual(dataset(chart, 'nominal'), xy(pair.nominal.x, pair.nominal.y));
    for (const [walker, index] of recorded) {
      // Each recorded step's states in order, with a gap (y null) at each impact.
      const expected = [];
      walker.trajectory.forEach((step, s) => {
        if (s > 0) expected.push({ x: expected[expected.length - 1].x, y: null });
        for (const x of step.x) expected.push({ x: x[p], y: x[p + nx / 2] });
      });
      assert.deepEqual(dataset(chart, `walker-${index}`), expected);
    }
  }
  return { id, sim, recorded, body: response.request().postDataJSON() };
}

describe('rlc viewer in headless Chromium', { timeout: 240000 }, () => {
  before(async () => {
    assert.ok(fs.existsSync(binary), `the rlc binary ${binary} exists (build it, or set RLC_BINARY)`);
    assert.ok(fs.existsSync(browserPath), `${browserPath} exists (apt-get install chromium, or set RLC_CHROMIUM)`);
    fs.mkdirSync(shotDir, { recursive: true });
    tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'rlc-browser-'));
    const port = await freePort();
    base = `http://127.0.0.1:${port}`;
    server = spawn(binary, ['serve', '--bind', '127.0.0.1', '--port', String(port), '--db', path.join(tmp, 'rlc.db'),
      '--workers', '2', '--static', path.join(repo, 'static')], { stdio: ['ignore', 'pipe', 'pipe'] });
    server.stdout.on('data', (d) => { serverLog += d; });
    server.stderr.on('data', (d) => { serverLog += d; });
    const deadline = Date.now() + 20000;
    for (;;) {
      try {
        if ((await fetch(`${base}/healthz`)).ok) break;
      } catch { /* not up yet */ }
      if (server.exitCode !== null || Date.now() > deadline) throw new Error(`rlc serve did not start:\n${serverLog}`);
      await new Promise((r) => setTimeout(r, 100));
    }
    context = await chromium.launchPersistentContext(path.join(tmp, 'chromium-profile'), {
      executablePath: browserPath,
      headless: true,
      args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
        '--disable-background-networking', '--disable-component-update', '--disable-sync'],
      viewport: LAPTOP,
      acceptDownloads: true,
    });
    // The page must need nothing but the server: refuse (and record) any other host.
    await context.route('**/*', (route) => {
      const url = route.request().url();
      if (url.startsWith(base) || url.startsWith('data:') || url.startsWith('blob:')) return route.continue();
      foreignRequests.push(url);
      return route.abort();
    });
    page = context.pages()[0] || await context.newPage();
    page.on('console', (message) => {
      if (message.type() !== 'error') return;
      const text = message.text();
      if (expectedRejections > 0 && /status of 422/.test(text)) {
        expectedRejections -= 1;
        return;
      }
      consoleErrors.push(`${text} (${message.location().url || '?'})`);
    });
    page.on('pageerror', (error) => consoleErrors.push(`uncaught: ${error.message}`));
  });

  after(async () => {
    if (context) await context.close();
    if (server && server.exitCode === null) {
      server.kill('SIGTERM');
      await new Promise((resolve) => {
        const timer = setTimeout(() => { server.kill('SIGKILL'); resolve(); }, 8000);
        server.on('exit', () => { clearTimeout(timer); resolve(); });
      });
    }
    if (tmp) fs.rmSync(tmp, { recursive: true, force: true });
  });

  it('checks problems on the client as the server does (static/js/validate.js)', async () => {
    const { validateProblem: validate } = await import(pathToFileURL(path.join(repo, 'static/js/validate.js')).href);
    const { models } = await getJson('/api/v1/models');
    // The client checks against the schema the server publishes, as the viewer does.
    const schema = await getJson('/api/v1/schemas/problem');
    const validateProblem = (problem, list) => validate(problem, list, schema);
    assert.deepEqual(validateProblem(smallExample(), models), [], 'the example passes');
    const cases = {
      'model.name = "nope"': (p) => { p.model.name = 'nope'; },
      'model.parameters.mass_hip = 0': (p) => { p.model.parameters = { mass_hip: 0 }; },
      'model.parameters.gravity = 100': (p) => { p.model.parameters = { gravity: 100 }; },
      'model.parameters.center_of_mass_leg = 1.5': (p) => { p.model.parameters = { center_of_mass_leg: 1.5 }; },
      'model.parameters.foo = 1': (p) => { p.model.parameters = { foo: 1 }; },
      'model.input_limits = [30, -30]': (p) => { p.model.input_limits = [30, -30]; },
      'terrain.unit = "grad"': (p) => { p.terrain.unit = 'grad'; },
      'terrain.parameter = "height"': (p) => { p.terrain.parameter = 'height'; },
      'distribution.type = "poisson"': (p) => { p.terrain.distribution.type = 'poisson'; },
      'distribution.low = 9': (p) => { p.terrain.distribution.low = 9; },
      'distribution.high = 40': (p) => { p.terrain.distribution.high = 40; },
      'normal without stddev': (p) => { p.terrain.distribution = { type: 'normal', low: 2, high: 8, mean: 5 }; },
      'normal far mean': (p) => { p.terrain.distribution = { type: 'normal', low: 2, high: 8, mean: 25, stddev: 1 }; },
      'discrete probabilities sum 0.9': (p) => { p.terrain.distribution = { type: 'discrete', values: [2, 5, 8], probabilities: [0.3, 0.3, 0.3] }; },
      'discrete value 45': (p) => { p.terrain.distribution = { type: 'discrete', values: [2, 5, 45] }; },
      'samples.count = 0': (p) => { p.terrain.samples.count = 0; },
      'samples.rule = "random"': (p) => { p.terrain.samples.rule = 'random'; },
      'terrain.nominal = 50': (p) => { p.terrain.nominal = 50; },
      'terrain.nominal = "5"': (p) => { p.terrain.nominal = '5'; },
      'lqr.Q of 3': (p) => { p.lqr.Q = [1, 1, 1]; },
      'lqr.Q[1] = -1': (p) => { p.lqr.Q[1] = -1; },
      'lqr.R = [0]': (p) => { p.lqr.R = [0]; },
      'no lqr': (p) => { delete p.lqr; },
      'tracking.index = "space"': (p) => { p.tracking.index = 'space'; },
      'objective = "speed"': (p) => { p.objective = 'speed'; },
      'knots = 2': (p) => { p.transcription.knots = 2; },
      'knots = 20.5': (p) => { p.transcription.knots = 20.5; },
      'clearance = "yes"': (p) => { p.transcription.clearance = 'yes'; },
      'clearance_margin = 2': (p) => { p.transcription.clearance_margin = 2; },
      'max_duration = 20': (p) => { p.transcription.max_duration = 20; },
      'max_duration_ratio = 0.5': (p) => { p.transcription.max_duration_ratio = 0.5; },
      'mesh_refinement = 12': (p) => { p.transcription.mesh_refinement = 12; },
      'mesh_refinement = [3]': (p) => { p.transcription.mesh_refinement = [3]; },
      'mesh_refinement = [10, 8]': (p) => { p.transcription.mesh_refinement = [10, 8]; },
      'mesh_refinement = [12, 20] (not below knots)': (p) => { p.transcription.mesh_refinement = [12, 20]; },
      'solver.tolerance = 0': (p) => { p.solver.tolerance = 0; },
      'solver.max_iterations = 0': (p) => { p.solver.max_iterations = 0; },
      'solver.ipopt.max_iter': (p) => { p.solver.ipopt = { max_iter: 5 }; },
      'initial_guess.type = "warm"': (p) => { p.initial_guess.type = 'warm'; },
      'unknown root field': (p) => { p.colour = 'red'; },
      'label of 201 characters': (p) => { p.label = '\u00e9'.repeat(201); },
      'label = 7': (p) => { p.label = 7; },
    };
    await bothReject(cases, smallExample, validateProblem, models);
    // The SLIP example and its new fields: the discount, pinned states, the apex rule.
    assert.deepEqual(validateProblem(slipSmall(), models), [], 'the SLIP example passes');
    const uniform = slipSmall();
    uniform.transcription.durations = 'uniform_body';
    assert.deepEqual(validateProblem(uniform, models), [], 'durations "uniform_body" passes');
    const slipCases = {
      'lqr.discount = 0': (p) => { p.lqr.discount = 0; },
      'lqr.discount = 1.5': (p) => { p.lqr.discount = 1.5; },
      'lqr.discount = "0.5"': (p) => { p.lqr.discount = '0.5'; },
      'tracking.discount without Q and R': (p) => { p.tracking.discount = 0.5; },
      'tracking.discount = 2': (p) => { p.tracking = { index: 'time', Q: [0, 1, 1, 1], R: [1], discount: 2 }; },
      'pinned_states = "y"': (p) => { p.transcription.pinned_states = 'y'; },
      'pinned_states = ["y", "z"]': (p) => { p.transcription.pinned_states = ['y', 'z']; },
      'pinned_states = [1]': (p) => { p.transcription.pinned_states = [1]; },
      'pinned_states = ["y", "y"]': (p) => { p.transcription.pinned_states = ['y', 'y']; },
      'input_headroom = 1': (p) => { p.transcription.input_headroom = 1; },
      'input_headroom = -0.1': (p) => { p.transcription.input_headroom = -0.1; },
      'durations = "fixed"': (p) => { p.transcription.durations = 'fixed'; },
      'apex_height = 0.4 (below half the leg)': (p) => { p.model.parameters = { apex_height: 0.4 }; },
      'slip parameter length_leg': (p) => { p.model.parameters = { length_leg: 1 }; },
      'terrain.unit = "deg" for slip': (p) => { p.terrain.unit = 'deg'; },
      'height beyond half a leg': (p) => { p.terrain.distribution.high = 0.6; },
      'lqr.R of 2 entries': (p) => { p.lqr.R = [1, 1]; },
    };
    await bothReject(slipCases, slipSmall, validateProblem, models);
    assert.deepEqual((await getJson('/api/v1/solves')).items, [], 'nothing was stored');
  });

  it('starts on the empty list of solves', async () => {
    await page.goto(`${base}/`);
    await page.waitForSelector('#solves-table td.empty');
    assert.equal(await page.locator('#solves-table tbody tr[data-solve-id]').count(), 0);
  });

  it('offers the examples with what each shows and what to expect, and starts from the paper\'s', async () => {
    await page.click('nav a[data-nav="new"]');
    await page.waitForSelector('#problem-form');
    const { examples } = catalogue();
    assert.deepEqual((await getJson('/api/v1/examples')).examples, examples, 'the API serves the catalogue');
    const shown = await page.$$eval('#example-picker label.example', (labels) => labels.map((l) => ({
      file: l.dataset.example, title: l.querySelector('strong').textContent,
      shows: l.querySelector('.example-shows').textContent, expect: l.querySelector('.example-expect').textContent,
      checked: l.querySelector('input').checked,
    })));
    assert.deepEqual(shown.map((e) => e.file), examples.map((e) => e.file));
    shown.forEach((e, i) => {
      assert.equal(e.title, examples[i].title);
      assert.equal(e.shows, examples[i].shows);
      assert.equal(e.expect, `What to expect: ${examples[i].expect}`);
      assert.equal(e.checked, i === 0, `${e.file} is ${i === 0 ? '' : 'not '}the starting point`);
    });
    assert.match(shown[0].expect, /0 of 20 walkers/, 'the paper\'s example says that its walkers fall');
    assert.match(await page.textContent('#form-source'), /examples\/compass_gait_robust\.json/);
    // Each example fills the form with exactly its file (and the registry's parameter defaults).
    const { models } = await getJson('/api/v1/models');
    for (const example of [examples[1], examples[4], examples[0]]) {
      await page.check(`#example-picker input[value="${example.file}"]`);
      await page.click('#tab-json');
      const expected = structuredClone(example.problem);
      const registry = models.find((m) => m.name === expected.model.name);
      expected.model.parameters = Object.fromEntries(registry.parameters.map((p) => [p.name, p.default]));
      assert.deepEqual(JSON.parse(await page.inputValue('#problem-json-text')), expected, example.file);
      await page.click('#tab-form');
      assert.equal(await page.inputValue('[data-pointer="/model/name"] select'), expected.model.name);
      // The input limits carry the input's unit.
      const unit = expected.model.name === 'slip' ? 'rad' : 'N m';
      assert.equal(await page.textContent('[data-pointer="/model/input_limits/0"] label'), `Input lower limit (${unit})`);
      assert.equal(await page.textContent('[data-pointer="/model/input_limits/1"] label'), `Input upper limit (${unit})`);
    }
    await shot('00-examples');
  });

  it('edits a described robot as the JSON of its model, checked as it is typed, Q and R from its description', async () => {
    const { examples } = catalogue();
    const example = (file) => examples.find((e) => e.file === file).problem;
    const status = async (pattern) => page.waitForFunction((p) => new RegExp(p).test(document.querySelector('#model-status').textContent), pattern.source);
    const labels = (pointer) => page.$$eval(`[data-pointer="${pointer}"] .field label`, (l) => l.map((x) => x.textContent));
    const links = example('compass_gait_links.json');
    await page.check('#example-picker input[value="compass_gait_links.json"]');
    await status(/^2 coordinates \(stance, swing\), 1 actuators \(hip_torque\), terrain slope \(rad\)/);
    assert.equal(await page.inputValue('[data-pointer="/model/name"] select'), 'planar_robot');
    assert.deepEqual(JSON.parse(await page.inputValue('[data-pointer="/model"] textarea')), links.model);
    assert.equal(await page.isVisible('#input-limit-fields'), false, 'a described robot has no parameter fields');
    assert.deepEqual(await labels('/lqr/Q'), ['stance', 'swing', 'stancedot', 'swingdot']);
    assert.deepEqual(await labels('/lqr/R'), ['hip_torque']);
    assert.deepEqual(await page.$$eval('[data-pointer="/lqr/Q"] input', (i) => i.map((x) => Number(x.value))), links.lqr.Q);
    assert.deepEqual(await page.$$eval('[data-pointer="/terrain/unit"] option', (o) => o.map((x) => x.value)), ['deg', 'rad']);
    assert.equal(await page.inputValue('[data-pointer="/terrain/unit"] select'), 'deg');
    // The JSON view holds exactly the example.
    await page.click('#tab-json');
    assert.deepEqual(JSON.parse(await page.inputValue('#problem-json-text')), links);
    await page.click('#tab-form');
    await status(/^2 coordinates/);

    // Mistakes are named as they are typed, and nothing is sent.
    let posts = 0;
    const countPosts = (request) => { if (request.method() === 'POST' && request.url().endsWith('/api/v1/solves')) posts += 1; };
    page.on('request', countPosts);
    const error = page.locator('[data-pointer="/model"] .field-error');
    // Each model the server cannot describe is a 422 of POST /api/v1/models/describe (Chromium logs it).
    const typed = async (model, pattern, refused = true) => {
      if (refused) expectedRejections += 1;
      await page.fill('[data-pointer="/model"] textarea', typeof model === 'string' ? model : JSON.stringify(model, null, 2));
      await page.waitForFunction((p) => { const e = document.querySelector('[data-pointer="/model"] .field-error'); return !e.hidden && new RegExp(p).test(e.textContent); }, pattern.source);
    };
    const negative = structuredClone(links.model);
    negative.links[0].point_masses[0].mass = -5;
    await typed(negative, /^\/model\/links\/0\/point_masses\/0\/mass: must be/);  // the schema's
    const noFoot = structuredClone(links.model);
    noFoot.swing_foot = 'toe';
    await typed(noFoot, /^\/model\/swing_foot: /);  // the server's description of the model
    assert.match(await page.textContent('#model-status'), /^Not a robot yet: \/model\/swing_foot /);
    await typed('{"name": "planar_robot",', /^is not valid JSON/, false);
    await page.click('#submit-solve');
    assert.match(await error.textContent(), /^is not valid JSON/);
    await page.click('#tab-json');
    assert.equal(await page.isVisible('#problem-json'), false, 'the JSON view waits for a model that parses');
    assert.equal(posts, 0, 'nothing was sent');
    page.off('request', countPosts);
    await shot('00-model-editor-error');

    // The five-link biped typed into the editor, from its JSON and from its URDF document: Q and R
    // as the server describes it.
    for (const file of ['five_link_biped_stairs.json', 'five_link_biped_urdf.json']) {
      await typed('{"name": "planar_robot"}', /^\/model\/(links|stance_foot): is required/);
      const five = JSON.parse(fs.readFileSync(path.join(repo, 'examples', file), 'utf8')).model;
      await page.fill('[data-pointer="/model"] textarea', JSON.stringify(five, null, 2));
      await status(/^5 coordinates \(torso, stance_hip, stance_knee, swing_hip, swing_knee\), 4 actuators/);
      const described = await postJson('/api/v1/models/describe', { model: five });
      assert.deepEqual(await labels('/lqr/Q'), described.state_names, file);
      assert.deepEqual(await labels('/lqr/R'), described.input_names, file);
      assert.deepEqual(await page.$$eval('[data-pointer="/terrain/unit"] option', (o) => o.map((x) => x.value)), ['m']);
      assert.match(await page.textContent('#terrain-range-hint'), /^height in the model's range \[-0\.5, 0\.5\] m/);
      assert.equal(await error.isVisible(), false, `${file} is a robot`);
    }
    await shot('00-model-editor');
    await page.check('#example-picker input[value="compass_gait_robust.json"]');
    await page.waitForSelector('#input-limit-fields', { state: 'visible' });
  });

  it('draws any link model from its own geometry: the five-link biped standing and leaning (linkage.js)', async () => {
    const model = (file) => JSON.parse(fs.readFileSync(path.join(repo, 'examples', file), 'utf8')).model;
    const json = await postJson('/api/v1/models/describe', { model: model('five_link_biped_stairs.json') });
    const urdf = await postJson('/api/v1/models/describe', { model: model('five_link_biped_urdf.json') });
    const lean = [0.1, 0.3, -0.2, -0.4, 0.5, 0, 0, 0, 0, 0];
    const got = await page.evaluate(async ([d, u, q]) => {
      const m = await import('/js/linkage.js');
      const zero = q.map(() => 0);
      const walker = { steps: 1, trajectory: [{ t: [0, 0.5], x: [zero, q], terrain: 0.02 }, { t: [0, 0.4], x: [q, zero], terrain: -0.01 }] };
      return {
        standing: m.linkPose(d, zero), leaning: m.linkPose(d, q), urdf: m.linkPose(u, q), roles: m.linkRoles(d),
        steps: m.linkGeometry(walker, d, { parameter: 'height', unit: 'm' }).steps.map((s) => ({ foot: s.foot, nextFoot: s.nextFoot || null, impact: s.impact })),
      };
    }, [json.drawing, urdf.drawing, lean]);
    const near = (p, q, what) => assert.ok(Math.hypot(p[0] - q[0], p[1] - q[1]) < 1e-12, `${what}: (${p}) against (${q})`);
    // Standing (every angle zero; the thighs' frames turned by pi): a vertical line of
    // 0.4 m shins, 0.4 m thighs and a 0.625 m torso above the stance foot.
    const s = got.standing.points;
    near(got.standing.stance, [0, 0], 'stance foot');
    near(s.stance_knee, [0, 0.4], 'stance knee');
    near(s.hip, [0, 0.8], 'hip');
    near(s.head, [0, 1.425], 'head');
    near(s.swing_knee, [0, 0.4], 'swing knee');
    near(got.standing.swing, [0, 0], 'swing foot');
    // Leaning: relative angles, clockwise from vertical (models/planar_robot.h), by hand.
    const u = (t) => [Math.sin(t), Math.cos(t)];
    const torso = lean[0], thigh = torso + lean[1] + Math.PI, shin = thigh + lean[2], thigh2 = torso + lean[3] + Math.PI, shin2 = thigh2 + lean[4];
    const hip = [-0.4 * (u(thigh)[0] + u(shin)[0]), -0.4 * (u(thigh)[1] + u(shin)[1])];
    const l = got.leaning.points;
    near(l.hip, hip, 'leaning hip');
    near(l.head, [hip[0] + 0.625 * u(torso)[0], hip[1] + 0.625 * u(torso)[1]], 'leaning head');
    near(l.stance_knee, [hip[0] + 0.4 * u(thigh)[0], hip[1] + 0.4 * u(thigh)[1]], 'leaning stance knee');
    near(got.leaning.swing, [hip[0] + 0.4 * (u(thigh2)[0] + u(shin2)[0]), hip[1] + 0.4 * (u(thigh2)[1] + u(shin2)[1])], 'leaning swing foot');
    // The URDF document draws the same robot.
    near(got.urdf.swing, got.leaning.swing, 'URDF swing foot');
    near(got.urdf.points.hip, l.hip, 'URDF hip');
    near(got.urdf.points.head, l.head, 'URDF head');
    // The legs by the feet they carry; the torso is the body.
    assert.deepEqual(got.roles, ['body', 'stance', 'stance', 'swing', 'swing']);
    // A step's touchdown is the next step's foothold.
    near(got.steps[0].foot, [0, 0], 'first foothold');
    near(got.steps[0].nextFoot, got.leaning.swing, 'touchdown');
    assert.deepEqual(got.steps[1].foot, got.steps[0].nextFoot);
    assert.deepEqual([got.steps[0].impact, got.steps[1].impact, got.steps[1].nextFoot], [true, false, null]);
  });

  it('fills the form from the registry and checks input on the client', async () => {
    const { models } = await getJson('/api/v1/models');
    const model = models.find((m) => m.name === 'compass_gait');
    for (const p of model.parameters) {
      assert.equal(Number(await page.inputValue(`[data-pointer="/model/parameters/${p.name}"] input`)), p.default, `${p.name} default`);
    }
    assert.equal(Number(await page.inputValue('[data-pointer="/model/input_limits/0"] input')), model.input_limits[0]);
    assert.equal(Number(await page.inputValue('[data-pointer="/model/input_limits/1"] input')), model.input_limits[1]);

    // A nominal slope outside the distribution: caught before anything is sent.
    let posts = 0;
    const countPosts = (request) => { if (request.method() === 'POST') posts += 1; };
    page.on('request', countPosts);
    await page.fill('[data-pointer="/terrain/nominal"] input', '50');
    await page.click('#submit-solve');
    const error = page.locator('[data-pointer="/terrain/nominal"] .field-error');
    await error.waitFor({ state: 'visible' });
    assert.match(await error.textContent(), /must lie in the distribution's range \[2, 8\]/);
    assert.equal(await error.getAttribute('data-origin'), 'client');
    assert.equal(await page.getAttribute('[data-pointer="/terrain/nominal"] input', 'aria-invalid'), 'true');
    // A number that is not an integer is shown as it was typed.
    await page.fill('[data-pointer="/terrain/nominal"] input', '5');
    await page.fill('[data-pointer="/transcription/knots"] input', '20.5');
    await page.click('#submit-solve');
    const knots = page.locator('[data-pointer="/transcription/knots"] .field-error');
    await knots.waitFor({ state: 'visible' });
    assert.equal(await knots.textContent(), 'must be an integer (got 20.5)');
    await page.fill('[data-pointer="/transcription/knots"] input', '34');
    // Coarser meshes below N, increasing: a relation the schema cannot say, shown at the field.
    await page.fill('[data-pointer="/transcription/mesh_refinement"] input', '12, 40');
    await page.click('#submit-solve');
    const meshes = page.locator('[data-pointer="/transcription/mesh_refinement"] .field-error');
    await meshes.waitFor({ state: 'visible' });
    assert.match(await meshes.textContent(), /^\/transcription\/mesh_refinement\/1: must be an integer in \[13, 33\]/);
    await page.fill('[data-pointer="/transcription/mesh_refinement"] input', '');
    await page.fill('[data-pointer="/terrain/nominal"] input', '50');
    assert.equal(posts, 0, 'nothing was sent');
    page.off('request', countPosts);
    await shot('02-form-client-error');
  });

  it('shows the server\'s problem+json error next to the field it names', async () => {
    await page.fill('[data-pointer="/terrain/nominal"] input', '5');
    await page.fill('[data-pointer="/transcription/knots"] input', '300');  // the client allows 400, this server 200
    expectedRejections = 1;
    const [response] = await Promise.all([
      page.waitForResponse((r) => r.url().endsWith('/api/v1/solves') && r.request().method() === 'POST'),
      page.click('#submit-solve'),
    ]);
    assert.equal(response.status(), 422);
    const problem = await response.json();
    assert.equal(problem.errors[0].pointer, '/transcription/knots');
    const error = page.locator('[data-pointer="/transcription/knots"] .field-error');
    await error.waitFor({ state: 'visible' });
    assert.equal(await error.getAttribute('data-origin'), 'server');
    assert.match(await error.textContent(), /must be <= 200 on this server/);
    await shot('03-form-server-error');
  });

  it('submits the paper\'s example (small) through the form and watches it finish', async () => {
    await page.fill('[data-pointer="/transcription/knots"] input', '20');
    await page.fill('[data-pointer="/terrain/samples/count"] input', '3');
    await page.fill('[data-pointer="/label"] input', 'paper, small');
    await shot('01-form');
    await page.click('#submit-solve');
    await page.waitForFunction(() => /^#\/solves\/[0-9a-f]+/.test(location.hash));
    state.solve = (await page.evaluate(() => location.hash)).split('/')[2];
    await waitForSolveState(state.solve, 'succeeded');
    const job = await getJson(`/api/v1/solves/${state.solve}`);
    assert.equal(job.state, 'succeeded');
    state.result = await getJson(`/api/v1/solves/${state.solve}/result`);
    state.phase = await getJson(`/api/v1/solves/${state.solve}/phase`);

    // The form sent exactly the example (plus the registry's parameter defaults).
    const { models } = await getJson('/api/v1/models');
    const sent = structuredClone(state.result.problem);
    assert.deepEqual(sent.model.parameters, Object.fromEntries(models[0].parameters.map((p) => [p.name, p.default])));
    delete sent.model.parameters;
    assert.deepEqual(sent, { ...smallExample(), label: 'paper, small' });

    // The summary shows the job's numbers; its iteration count is the progress caption's and Ipopt's.
    const summary = await page.textContent('#solve-summary');
    assert.match(summary, /compass_gait/);
    assert.match(summary, /solve_succeeded/);
    assert.match(summary, /paper, small/);
    const iterations = await page.$$eval('#solve-summary div', (rows) => rows.find((r) => r.querySelector('dt').textContent === 'Iterations').querySelector('dd').textContent);
    assert.equal(Number(iterations), state.result.solver.iterations);
    assert.equal(Number(iterations), job.progress.iteration);
    assert.match(await page.textContent('#progress-note'), new RegExp(`^${iterations} iterations;`));
  });

  it('plots Ipopt\'s progress per iteration on log scales', async () => {
    const progress = await getJson(`/api/v1/solves/${state.solve}/progress`);
    assert.ok(progress.iterations.length > 5);
    const chart = await chartData('progress');
    const positive = (v) => (v > 0 ? v : null);
    assert.deepEqual(dataset(chart, 'objective'), progress.iterations.map((p) => ({ x: p.iteration, y: positive(p.objective) })));
    assert.deepEqual(dataset(chart, 'constraint_violation'), progress.iterations.map((p) => ({ x: p.iteration, y: positive(p.constraint_violation) })));
    const scales = await page.evaluate(() => Object.fromEntries(Object.entries(window.rlcCharts.progress.scales).map(([k, s]) => [k, s.type])));
    assert.equal(scales.y, 'logarithmic');
    assert.equal(scales.y2, 'logarithmic');
    await shot('04-solve-progress');
  });

  it('draws the phase portraits of each joint (Fig. 9)', async () => {
    await openTab('phase');
    const { phase, result } = state;
    assert.equal(phase.pairs.length, 2);
    for (const pair of phase.pairs) {
      const chart = await chartData(`phase-${pair.name}`);
      assert.equal(chart.type, 'scatter');
      assert.ok(chart.width > 200 && chart.height > 200, `phase-${pair.name} is drawn (${chart.width}x${chart.height})`);
      assert.deepEqual(dataset(chart, 'nominal'), xy(pair.nominal.x, pair.nominal.y));
      assert.deepEqual(dataset(chart, 'may_hit_ground'), xy(pair.may_hit_ground.x, pair.may_hit_ground.y));
      assert.deepEqual(dataset(chart, 'pre_impact'), pair.pre_impact);
      assert.deepEqual(dataset(chart, 'post_impact'), pair.post_impact);
      assert.deepEqual(dataset(chart, 'projected'), pair.projected);
      // The paper's markers: pre-impact red circles, post-impact black plus signs, projected knots green asterisks.
      const style = (key) => { const d = chart.datasets.find((x) => x.key === key); return [d.pointStyle, d.color]; };
      assert.deepEqual(style('pre_impact'), ['circle', '#D55E00']);
      assert.deepEqual(style('post_impact'), ['cross', '#1f2328']);
      assert.deepEqual(style('projected'), ['star', '#009E73']);
      // The same points, straight from the result: samples and the tape's projected knots.
      const i = result.model.state_names.indexOf(pair.x_label), j = result.model.state_names.indexOf(pair.y_label);
      assert.deepEqual(dataset(chart, 'pre_impact').map((p) => [p.x, p.y]), result.samples.map((s) => [s.pre_impact_state[i], s.pre_impact_state[j]]));
      assert.deepEqual(dataset(chart, 'post_impact').map((p) => [p.x, p.y]), result.samples.map((s) => [s.post_impact_state[i], s.post_impact_state[j]]));
      assert.deepEqual(dataset(chart, 'projected').map((p) => [p.x, p.y]), result.samples.map((s) => [result.tape.x[s.projected_knot][i], result.tape.x[s.projected_knot][j]]));
    }
    assert.equal(await page.locator('#samples-table tbody tr').count(), result.samples.length);
    // The walker's tabs and words, as its phase data publish them (HybridModel::Viewer): no law tab.
    assert.equal(phase.viewer.phase.label, 'Phase portraits');
    assert.equal(await page.textContent('#tab-phase'), phase.viewer.phase.label);
    assert.equal(await page.isVisible('#tab-law'), false, 'the compass gait has no leg-angle tab');
    assert.equal(await page.textContent('#samples-table thead th:nth-child(3)'), 'pre-impact knot');
    // The portrait of the user's choice: first the first angle against its rate, then any two
    // states, titled with the units the phase data give.
    const picked = async () => chartData('phase-pick');
    let chart = await picked();
    assert.deepEqual(dataset(chart, 'nominal'), xy(phase.pairs[0].nominal.x, phase.pairs[0].nominal.y));
    assert.deepEqual(chart.titles, { x: 'stance (rad)', y: 'stancedot (rad/s)' });
    assert.deepEqual(await page.$$eval('#phase-pick-x option', (o) => o.map((x) => x.value)), phase.state_names);
    await page.selectOption('#phase-pick-x', 'swing');
    await page.selectOption('#phase-pick-y', 'stance');
    chart = await picked();
    assert.deepEqual(chart.titles, { x: 'swing (rad)', y: 'stance (rad)' });
    assert.deepEqual(dataset(chart, 'nominal'), xy(stateSeries(phase, 'swing', 'nominal'), stateSeries(phase, 'stance', 'nominal')));
    assert.deepEqual(dataset(chart, 'pre_impact'), result.samples.map((s) => ({ x: s.pre_impact_state[1], y: s.pre_impact_state[0], terrain: s.value })));
    assert.deepEqual(dataset(chart, 'projected'), result.samples.map((s) => ({ x: result.tape.x[s.projected_knot][1], y: result.tape.x[s.projected_knot][0], terrain: s.value })));
    await shot('05-phase-portraits');
  });

  it('draws the control against time', async () => {
    await openTab('control');
    const chart = await chartData('control');
    assert.deepEqual(dataset(chart, 'u'), xy(state.phase.control.t, state.phase.control.u));
    assert.deepEqual(dataset(chart, 'u'), xy(state.result.tape.t, state.result.tape.u.map((u) => u[0])));
    assert.deepEqual(dataset(chart, 'cycle_start').map((p) => p.x), [state.phase.nominal_cycle.start, state.phase.nominal_cycle.start]);
    assert.deepEqual(dataset(chart, 'cycle_end').map((p) => p.x), [state.phase.nominal_cycle.end, state.phase.nominal_cycle.end]);
    await shot('06-control');
  });

  it('exports the result as JSON, the tape as CSV and plots as PNG', async () => {
    const json = await download(() => page.click('#export-json'));
    assert.match(json.name, /\.json$/);
    assert.deepEqual(JSON.parse(json.bytes.toString('utf8')), state.result);

    const csv = await download(() => page.click('#export-csv'));
    const rows = csv.bytes.toString('utf8').trim().split('\n').map((r) => r.split(','));
    const { tape, model } = state.result;
    assert.equal(rows.length, tape.t.length + 1);
    assert.deepEqual(rows[0].slice(0, 2 + model.state_names.length + 1), ['knot', 't', ...model.state_names, ...model.input_names]);
    assert.equal(rows[0].length, 2 + 4 + 1 + 10);
    rows.slice(1).forEach((r, k) => {
      assert.equal(Number(r[1]), tape.t[k]);
      assert.deepEqual(r.slice(2, 6).map(Number), tape.x[k]);
      assert.equal(Number(r[6]), tape.u[k][0]);
      assert.equal(Number(r[7]), tape.S[k][0][0]);
      assert.equal(Number(r[16]), tape.S[k][3][3]);
    });

    const png = await download(() => page.click('[data-export-chart="control"]'));
    assertPng(png.bytes, 'the control plot');
    await openTab('phase');
    const phasePng = await download(() => page.click('[data-export-chart="phase-stance"]'));
    assertPng(phasePng.bytes, 'the stance phase portrait');
  });

  it('runs a rough-terrain simulation from the page and draws its rollouts (Figs. 10, 11)', async () => {
    const settings = { walkers: 12, steps: 30, seed: 7, low: 3, high: 7, 'record-walkers': 2, 'record-steps': 15 };
    const { id, sim, body } = await runSimulation(settings, state.result, state.phase);
    assert.deepEqual(body, { solve_id: state.solve, walkers: 12, steps: 30, seed: 7, terrain: { low: 3, high: 7 }, index: 'time', record: { walkers: 2, steps: 15 } });
    // In the walker's words: slopes, gaps at impacts, nothing said of a recorded step.
    const hint = await page.textContent('#panel-rollouts section.card > p.hint');
    assert.ok(hint.includes('on slopes drawn per step') && hint.endsWith('(the paper\'s Figs. 10 and 11).'), hint);
    assert.match(await page.textContent(`[data-figure="rollout-${state.phase.pairs[0].name}"]`), /gaps at impacts/);
    state.simulation = id;
    state.sim = sim;
    assert.equal(sim.walker_count, 12);
    assert.equal(sim.steps, 30);
    assert.equal(sim.seed, 7);
    assert.deepEqual([sim.terrain.low, sim.terrain.high], [3, 7]);
    const histogram = await chartData('histogram');
    const h = histogram.datasets[0];
    assert.deepEqual(h.steps, sim.walkers.map((w) => w.steps));
    assert.equal(h.data.reduce((a, b) => a + b, 0), sim.walker_count);
    assert.equal(h.data[h.data.length - 1], sim.survivors);
    h.bins.forEach((bin, b) => {
      const count = sim.walkers.filter((w) => (bin.survived ? w.survived : !w.survived && w.steps >= bin.lo && w.steps <= bin.hi)).length;
      assert.equal(h.data[b], count, `histogram bin ${histogram.labels[b]}`);
    });
    const text = await page.textContent('#rollout-summary');
    assert.ok(text.includes(`${sim.survivors} of ${sim.walker_count} walkers survived`));
    await shot('07-rollouts');
  });

  it('animates the walker over the rollout\'s terrain with play/pause and speed', async () => {
    await openTab('animation');
    await page.waitForFunction((id) => window.rlcAnimation && window.rlcAnimation.simulationId === id, state.simulation);
    const walker = state.sim.walkers.find((w) => w.trajectory.length > 0);
    const { length_leg: l } = state.result.model.parameters;
    const anim = await page.evaluate(() => ({ steps: window.rlcAnimation.steps, walker: window.rlcAnimation.walker, pose: window.rlcAnimation.pose }));
    assert.equal(anim.walker, state.sim.walkers.indexOf(walker));
    assert.deepEqual(anim.steps.map((s) => s.terrain), walker.trajectory.map((s) => s.terrain));
    // Footholds: each impact puts the new stance foot where the swing foot touched down.
    let foot = [0, 0];
    walker.trajectory.forEach((step, k) => {
      const shown = anim.steps[k].foot;
      assert.ok(Math.hypot(shown[0] - foot[0], shown[1] - foot[1]) < 1e-12, `foothold ${k}`);
      const x = step.x[step.x.length - 1];
      if (k < walker.steps) {
        // The touchdown lies on the step's slope, descending in +x.
        const dx = l * (Math.sin(x[0]) - Math.sin(x[1])), dy = l * (Math.cos(x[0]) - Math.cos(x[1]));
        const gamma = step.terrain * (state.sim.terrain_unit === 'deg' ? Math.PI / 180 : 1);
        assert.ok(Math.abs(Math.atan2(-dy, dx) - gamma) < 1e-3, `step ${k} lands on its ${step.terrain} slope`);
        foot = [foot[0] + dx, foot[1] + dy];
      }
    });
    // The pose at t = 0 is the first recorded state; the hip is the swing leg's joint (the
    // compass gait's drawing is two links, linkage.js draws it as any link model).
    const x0 = walker.trajectory[0].x[0];
    assert.deepEqual(anim.pose.state, x0);
    const hip = (p) => p.joints[1];
    assert.ok(Math.abs(hip(anim.pose)[0] - l * Math.sin(x0[0])) < 1e-12 && Math.abs(hip(anim.pose)[1] - l * Math.cos(x0[0])) < 1e-12);
    assert.ok(Math.hypot(anim.pose.swing[0] - l * (Math.sin(x0[0]) - Math.sin(x0[1])), anim.pose.swing[1] - l * (Math.cos(x0[0]) - Math.cos(x0[1]))) < 1e-12);

    await page.selectOption('#anim-speed', '2');
    await page.click('#anim-play');
    await page.waitForFunction(() => window.rlcAnimation.time > 0.2);
    assert.equal(await page.getAttribute('#anim-play', 'aria-pressed'), 'true');
    await page.click('#anim-play');  // pause
    const paused = await page.evaluate(() => window.rlcAnimation.time);
    await page.waitForTimeout(300);
    assert.equal(await page.evaluate(() => window.rlcAnimation.time), paused);
    assert.equal(await page.evaluate(() => window.rlcAnimation.playing), false);
    assert.equal(await page.evaluate(() => window.rlcAnimation.speed), 2);
    // Scrub to the middle: legs keep their length, the stance foot is the step's foothold.
    await page.$eval('#anim-time', (input) => { input.value = '500'; input.dispatchEvent(new Event('input')); });
    const pose = await page.evaluate(() => window.rlcAnimation.pose);
    const steps = await page.evaluate(() => window.rlcAnimation.steps);
    assert.ok(pose.step > 0, 'the middle is past the first step');
    assert.deepEqual(pose.stance, steps[pose.step].foot);
    assert.ok(Math.abs(Math.hypot(hip(pose)[0] - pose.stance[0], hip(pose)[1] - pose.stance[1]) - l) < 1e-9);
    assert.ok(Math.abs(Math.hypot(hip(pose)[0] - pose.swing[0], hip(pose)[1] - pose.swing[1]) - l) < 1e-9);
    await shot('08-animation');
    const png = await download(() => page.click('#anim-png'));
    assertPng(png.bytes, 'the animation frame');

    // The nominal tape, walked without a simulation: its cycle (post- to pre-impact knot)
    // repeated on the nominal slope, each step starting where the last one's swing foot landed.
    await page.selectOption('#anim-walker', 'tape');
    const tape = await page.evaluate(() => ({ walker: window.rlcAnimation.walker, steps: window.rlcAnimation.steps, pose: window.rlcAnimation.pose }));
    assert.equal(tape.walker, 'tape');
    assert.equal(tape.steps.length, 6);
    const { phase, result } = state;
    const cycle = phase.nominal_cycle.end - phase.nominal_cycle.start;
    const post = result.tape.x[result.nominal.post_impact_knot], pre = result.tape.x[result.nominal.pre_impact_knot];
    tape.steps.forEach((s, k) => {
      assert.equal(s.terrain, result.terrain.nominal);
      assert.ok(Math.abs(s.duration - cycle) < 1e-12, `cycle ${k} lasts the nominal cycle`);
      assert.ok(s.impact);
      // Each step lands l (sin pre_stance - sin pre_swing, ...) ahead, on the nominal slope.
      const dx = l * (Math.sin(pre[0]) - Math.sin(pre[1])), dy = l * (Math.cos(pre[0]) - Math.cos(pre[1]));
      assert.ok(Math.abs(s.nextFoot[0] - s.foot[0] - dx) < 1e-9 && Math.abs(s.nextFoot[1] - s.foot[1] - dy) < 1e-9, `cycle ${k} lands where its swing foot is`);
      if (k > 0) assert.deepEqual(s.foot, tape.steps[k - 1].nextFoot);
    });
    assert.deepEqual(tape.steps[0].foot, [0, 0]);
    tape.pose.state.forEach((v, i) => assert.ok(Math.abs(v - post[i]) < 1e-12, `the tape starts at its post-impact state (${i})`));
    assert.match(await page.textContent('#anim-info'), /^nominal tape · step 1 of 6 cycles · slope 5°/);
  });

  it('submits a small SLIP problem through the form with the SLIP example as defaults', async () => {
    await page.click('nav a[data-nav="new"]');
    await page.waitForSelector('#problem-form');
    await page.selectOption('[data-pointer="/model/name"] select', 'slip');
    const { models } = await getJson('/api/v1/models');
    const model = models.find((m) => m.name === 'slip');
    await page.waitForSelector('[data-pointer="/model/parameters/rest_length"] input');
    for (const p of model.parameters) {
      assert.equal(Number(await page.inputValue(`[data-pointer="/model/parameters/${p.name}"] input`)), p.default, `${p.name} default`);
    }
    // The example's settings, including the fields only the SLIP needs.
    assert.equal(await page.inputValue('[data-pointer="/terrain/unit"] select'), 'm');
    assert.equal(await page.inputValue('[data-pointer="/lqr/discount"] input'), '0.5');
    assert.equal(await page.inputValue('[data-pointer="/transcription/max_duration_ratio"] input'), '3');
    const pinned = await page.$$eval('#problem-form input[name="pinned_states"]', (boxes) => boxes.filter((b) => b.checked).map((b) => b.value));
    assert.deepEqual(pinned, ['y', 'ydot']);
    // A discount outside (0, 1] is caught on the client, next to its field.
    await page.fill('[data-pointer="/lqr/discount"] input', '0');
    await page.click('#check-problem');
    const error = page.locator('[data-pointer="/lqr/discount"] .field-error');
    await error.waitFor({ state: 'visible' });
    assert.match(await error.textContent(), /must be > 0/);
    await page.fill('[data-pointer="/lqr/discount"] input', '0.5');
    await page.fill('[data-pointer="/transcription/knots"] input', '12');
    await page.fill('[data-pointer="/terrain/samples/count"] input', '3');
    await page.click('#submit-solve');
    await page.waitForFunction((first) => /^#\/solves\/[0-9a-f]+/.test(location.hash) && !location.hash.includes(first), state.solve);
    state.slip = (await page.evaluate(() => location.hash)).split('/')[2];
    await waitForSolveState(state.slip, 'succeeded');
    state.slipResult = await getJson(`/api/v1/solves/${state.slip}/result`);
    state.slipPhase = await getJson(`/api/v1/solves/${state.slip}/phase`);
    const sent = structuredClone(state.slipResult.problem);
    assert.deepEqual(sent.model.parameters, Object.fromEntries(model.parameters.map((p) => [p.name, p.default])));
    delete sent.model.parameters;
    assert.deepEqual(sent, slipSmall());
    assert.equal(state.slipResult.model.name, 'slip');
  });

  it('draws the SLIP\'s flight phase (Fig. 6) from the phase data, in m and m/s', async () => {
    const { slipResult: result, slipPhase: phase } = state;
    assert.match(await page.textContent('#tab-phase'), /Fig\. 6/);
    assert.equal(await page.isVisible('#tab-law'), true, 'the SLIP has the leg-angle tab');
    // Its tabs and words are those its phase data serve (HybridModel::Viewer and its reference
    // law), not chosen by its name.
    assert.deepEqual([phase.viewer.phase.label, phase.viewer.laws.map((l) => l.label)], ['Flight phase (Fig. 6)', ['Leg-angle law (Fig. 7)']]);
    assert.equal(await page.textContent('#tab-phase'), phase.viewer.phase.label);
    assert.equal(await page.textContent('#tab-law'), phase.viewer.laws[0].label);
    await openTab('phase');
    const names = result.model.state_names;
    const units = { y: 'm', xdot: 'm/s', ydot: 'm/s' };
    for (const [a, b] of [['ydot', 'y'], ['ydot', 'xdot']]) {
      const chart = await chartData(`fig6-${b}`);
      assert.ok(chart.width > 200 && chart.height > 200, `fig6-${b} is drawn (${chart.width}x${chart.height})`);
      assert.deepEqual(chart.titles, { x: `${a} (${units[a]})`, y: `${b} (${units[b]})` });
      assert.deepEqual(dataset(chart, 'nominal'), xy(stateSeries(phase, a, 'nominal'), stateSeries(phase, b, 'nominal')));
      assert.deepEqual(dataset(chart, 'may_hit_ground'), xy(stateSeries(phase, a, 'may_hit_ground'), stateSeries(phase, b, 'may_hit_ground')));
      // The samples' states, straight from the result.
      const i = names.indexOf(a), j = names.indexOf(b);
      const terrain = result.samples.map((s) => s.value);
      assert.deepEqual(dataset(chart, 'pre_impact'), result.samples.map((s, n) => ({ x: s.pre_impact_state[i], y: s.pre_impact_state[j], terrain: terrain[n] })));
      assert.deepEqual(dataset(chart, 'post_impact'), result.samples.map((s, n) => ({ x: s.post_impact_state[i], y: s.post_impact_state[j], terrain: terrain[n] })));
      assert.deepEqual(dataset(chart, 'projected'), result.samples.map((s, n) => ({ x: result.tape.x[s.projected_knot][i], y: result.tape.x[s.projected_knot][j], terrain: terrain[n] })));
      // What the figure is for: every take-off lands on the nominal tape at its projected knot.
      for (const [n, p] of dataset(chart, 'post_impact').entries()) {
        const q = dataset(chart, 'projected')[n];
        assert.ok(Math.abs(p.x - q.x) < 1e-4 && Math.abs(p.y - q.y) < 1e-4, `sample ${n} take-off (${p.x}, ${p.y}) is at its knot (${q.x}, ${q.y})`);
      }
    }
    assert.equal(await page.locator('#samples-table tbody tr').count(), result.samples.length);
    assert.equal(await page.textContent('#samples-table thead th:nth-child(3)'), 'touchdown knot');
    await shot('15-slip-flight-phase');
  });

  it('draws the SLIP\'s leg-angle law against the deadbeat law (Fig. 7), in degrees', async () => {
    const d = state.slipResult.deadbeat;
    // By keyboard from the flight-phase tab.
    await page.focus('#tab-phase');
    await page.keyboard.press('ArrowRight');
    await page.waitForFunction(() => document.body.dataset.tab === 'law');
    const chart = await chartData('fig7');
    assert.deepEqual(chart.titles, { x: 'time since apex (s)', y: 'angle of attack (deg)' });
    const deg = (a) => (a * 180) / Math.PI;
    assert.deepEqual(dataset(chart, 'deadbeat'), xy(d.time_since_apex, d.deadbeat_angle.map(deg)));
    assert.deepEqual(dataset(chart, 'optimised'), xy(d.time_since_apex, d.optimised_angle.map(deg)));
    // The deadbeat series is the law's own points (root finding per ground height), in degrees.
    dataset(chart, 'deadbeat').forEach((p, n) => {
      assert.equal(p.x, d.deadbeat.points[n].time_since_apex);
      assert.ok(Math.abs(p.y - d.deadbeat.points[n].angle_deg) < 1e-9, `deadbeat point ${n}`);
    });
    // The sampled touchdowns: time since the apex -ydot/g and the tape's angle at the touchdown knot.
    const g = state.slipResult.model.parameters.gravity;
    assert.deepEqual(dataset(chart, 'touchdowns'), state.slipResult.samples.map((s) => ({
      x: -s.pre_impact_state[3] / g, y: deg(state.slipResult.tape.u[s.pre_impact_knot][0]), terrain: s.value,
    })));
    const largest = Math.max(...dataset(chart, 'optimised').map((p, n) => Math.abs(p.y - dataset(chart, 'deadbeat')[n].y)));
    assert.ok(Math.abs(largest - d.max_difference_deg) < 1e-9, `the plotted law differs by at most ${d.max_difference_deg} deg`);
    const text = await page.textContent('#fig7-max-difference');
    assert.ok(text.includes(`Largest difference: ${Number(d.max_difference_deg.toPrecision(3))} deg`), text);
    await shot('16-slip-leg-angle-law');
    // The Control tab in degrees, as Fig. 7; the limits too; the runner's events in its words.
    await openTab('control');
    const control = await chartData('control');
    assert.deepEqual(control.titles, { x: 't (s)', y: 'angle_of_attack (deg)' });
    assert.deepEqual(dataset(control, 'u'), xy(state.slipPhase.control.t, state.slipPhase.control.u.map((u) => u * (180 / Math.PI))));
    assert.deepEqual(control.datasets.filter((x) => x.key.startsWith('cycle_')).map((x) => x.label), ['nominal lift-off', 'nominal touchdown']);
    const limits = state.slipResult.model.input_limits.map((v) => Number(deg(v).toPrecision(4)));
    assert.match(await page.textContent('#panel-control'), new RegExp(`Input limits \\[${limits.join(', ')}\\] deg`));
    for (const tab of ['phase', 'law', 'control']) {
      assert.doesNotMatch(await page.textContent(`#panel-${tab}`), /impact/, `no compass-gait wording on the SLIP's ${tab} tab`);
    }
  });

  it('runs a SLIP rollout and animates the runner over its ground heights', async () => {
    const { slipResult: result, slipPhase: phase } = state;
    const settings = { walkers: 4, steps: 8, seed: 3, 'record-walkers': 2, 'record-steps': 6 };
    const { id, sim } = await runSimulation(settings, result, phase);
    // The simulator's fall reasons speak of impacts; the runner's page says touchdown.
    const fallen = sim.walkers.filter((w) => !w.survived).map((w) => w.fall_reason.replace(/\bimpact\b/g, 'touchdown'));
    const listed = await page.$$eval('#rollout-summary .reasons li', (items) => items.map((li) => li.textContent));
    assert.deepEqual(listed.map((t) => t.replace(/^\d+ × /, '')).sort(), [...new Set(fallen)].sort());
    assert.deepEqual(await page.evaluate(async (words) => {
      const { fallReasonText } = await import('/js/figures.js');
      return words.map((w) => fallReasonText(w, 'no impact within 0.78 s'));
    }, [phase.viewer.words, state.phase.viewer.words]), ['no touchdown within 0.78 s', 'no impact within 0.78 s']);
    // The runner's rollouts in its words: ground heights, a recorded step is a flight, gaps at stances.
    const hint = await page.textContent('#panel-rollouts section.card > p.hint');
    assert.ok(hint.includes('on ground heights drawn per step') && hint.endsWith('A SLIP step records its flight; the stance is the reset, so each gap is a stance.'), hint);
    assert.match(await page.textContent(`[data-figure="rollout-${phase.pairs[0].name}"]`), /gaps at stances/);
    await openTab('animation');
    await page.waitForFunction((simId) => window.rlcAnimation && window.rlcAnimation.simulationId === simId, id);
    const walker = sim.walkers.find((w) => w.trajectory.length > 0);
    const l = result.model.parameters.rest_length;
    const anim = await page.evaluate(() => ({ steps: window.rlcAnimation.steps, pose: window.rlcAnimation.pose }));
    assert.deepEqual(anim.steps.map((s) => s.terrain), walker.trajectory.map((s) => s.terrain));
    assert.deepEqual(anim.steps[0].foot, [0, result.terrain.nominal], 'the first flight leaves the nominal ground');
    walker.trajectory.forEach((step, k) => {
      const shown = anim.steps[k];
      if (!shown.impact) return;
      const xe = step.x[step.x.length - 1];
      // The touchdown foot is on the step's ground, a leg's length from the mass, ahead of it.
      const mass = [shown.foot[0] + xe[0], xe[1]];
      assert.equal(shown.nextFoot[1], step.terrain);
      assert.ok(Math.abs(Math.hypot(shown.nextFoot[0] - mass[0], shown.nextFoot[1] - mass[1]) - l) < 1e-9, `step ${k} touches down at rest length`);
      assert.ok(shown.nextFoot[0] > mass[0], `step ${k} lands ahead of the mass`);
      // The stance keeps the foot: the next recorded lift-off is at rest length from it too (the
      // simulator's stance, independent of how the animation placed the foot), and the stance the
      // viewer integrates from the touchdown ends in that lift-off state.
      if (k + 1 < walker.trajectory.length) {
        const x0 = walker.trajectory[k + 1].x[0];
        assert.ok(Math.abs(Math.hypot(x0[0], x0[1] - shown.nextFoot[1]) - l) < 1e-6, `step ${k + 1} lifts off at rest length from its foot`);
        assert.deepEqual(anim.steps[k + 1].foot, shown.nextFoot);
        const { r, v } = shown.liftoff;
        assert.ok(Math.hypot(r[0] - x0[0], r[1] + shown.nextFoot[1] - x0[1]) < 1e-5, `step ${k}'s drawn stance lifts off where the simulator's did`);
        assert.ok(Math.hypot(v[0] - x0[2], v[1] - x0[3]) < 1e-4, `step ${k}'s drawn stance lifts off at the simulator's velocity`);
      }
    });
    // At t = 0 the mass is at the first recorded state, the leg at rest length.
    assert.deepEqual(anim.pose.state, walker.trajectory[0].x[0]);
    assert.ok(Math.abs(Math.hypot(anim.pose.toe[0] - anim.pose.mass[0], anim.pose.toe[1] - anim.pose.mass[1]) - l) < 1e-12);
    // Scrub into the first stance: the leg's end is the touchdown foot, on the ground.
    const first = anim.steps[0];
    assert.ok(first.stance > 0, 'the first stance is drawn');
    const total = await page.evaluate(() => window.rlcAnimation.duration);
    const slider = Math.round((1000 * (first.flight + first.stance / 2)) / total);
    await page.$eval('#anim-time', (input, v) => { input.value = String(v); input.dispatchEvent(new Event('input')); }, slider);
    const stance = await page.evaluate(() => window.rlcAnimation.pose);
    assert.match(stance.phase, /^stance/);
    assert.deepEqual(stance.toe, first.nextFoot);
    assert.ok(Math.hypot(stance.toe[0] - stance.mass[0], stance.toe[1] - stance.mass[1]) < l - 0.01, 'the spring is compressed in mid-stance');
    assert.match(await page.textContent('#anim-info'), /^runner \d+ · step 1 of \d+ recorded · stance/);
    await shot('17-slip-animation-stance');
    await page.click('#anim-play');
    await page.waitForFunction((t) => window.rlcAnimation.time > t + 0.1, first.flight + first.stance / 2);
    await page.click('#anim-play');
    assert.equal(await page.evaluate(() => window.rlcAnimation.playing), false);
  });

  it('submits a second problem through the JSON editor', async () => {
    await page.click('nav a[data-nav="new"]');
    await page.waitForSelector('#problem-form');
    await page.click('#tab-json');
    const text = await page.inputValue('#problem-json-text');
    const problem = JSON.parse(text);
    // The JSON view holds the same problem as the form.
    const { models } = await getJson('/api/v1/models');
    const expected = { ...structuredClone(JSON.parse(fs.readFileSync(path.join(repo, 'examples/compass_gait_robust.json'), 'utf8'))) };
    expected.model.parameters = Object.fromEntries(models[0].parameters.map((p) => [p.name, p.default]));
    assert.deepEqual(problem, expected);
    // An unknown field is named before sending.
    await page.fill('#problem-json-text', JSON.stringify({ ...problem, colour: 'red' }, null, 2));
    await page.click('#submit-solve');
    await page.waitForSelector('#json-errors:not([hidden])');
    assert.match(await page.textContent('#json-errors'), /\/colour.*is not a known field/);
    // The worst case: a select changed in the JSON; at 20 knots it solves in seconds (the effort
    // objective takes about 1,400 iterations, a minute of CPU).
    problem.objective = 'worst_case_cost_to_go';
    problem.transcription.knots = 20;
    problem.terrain.samples.count = 3;
    await page.fill('#problem-json-text', JSON.stringify(problem, null, 2));
    await shot('09-json-editor');
    // Back to the form and again to JSON: nothing is lost on the way.
    await page.click('#tab-form');
    assert.equal(await page.inputValue('[data-pointer="/objective"] select'), 'worst_case_cost_to_go');
    assert.equal(await page.inputValue('[data-pointer="/transcription/knots"] input'), '20');
    await page.click('#tab-json');
    assert.deepEqual(JSON.parse(await page.inputValue('#problem-json-text')), problem);
    await page.click('#submit-solve');
    await page.waitForFunction((first) => /^#\/solves\/[0-9a-f]+/.test(location.hash) && !location.hash.includes(first), state.solve);
    state.worst = (await page.evaluate(() => location.hash)).split('/')[2];
    await waitForSolveState(state.worst, 'succeeded');
    assert.deepEqual((await getJson(`/api/v1/solves/${state.worst}/result`)).problem, problem);
  });

  it('submits a described robot through the model editor and draws it from its own geometry', async () => {
    await page.click('nav a[data-nav="list"]');
    await page.click('nav a[data-nav="new"]');
    await page.waitForSelector('#problem-form');
    await page.check('#example-picker input[value="compass_gait_links.json"]');
    await page.waitForFunction(() => /^2 coordinates/.test(document.querySelector('#model-status').textContent));
    const expected = structuredClone(catalogue().examples.find((e) => e.file === 'compass_gait_links.json').problem);
    expected.model.source = 'edited in the viewer';
    expected.transcription.knots = 20;
    expected.terrain.samples.count = 3;
    await page.fill('[data-pointer="/model"] textarea', JSON.stringify(expected.model, null, 2));
    await page.fill('[data-pointer="/transcription/knots"] input', '20');
    await page.fill('[data-pointer="/terrain/samples/count"] input', '3');
    const [response] = await Promise.all([
      page.waitForResponse((r) => r.url().endsWith('/api/v1/solves') && r.request().method() === 'POST'),
      page.click('#submit-solve'),
    ]);
    assert.equal(response.status(), 202);
    assert.deepEqual(response.request().postDataJSON(), expected);
    state.links = (await response.json()).id;
    await waitForSolveState(state.links, 'succeeded');
    const phase = await getJson(`/api/v1/solves/${state.links}/phase`);
    // The robot's own names and units.
    await openTab('phase');
    assert.deepEqual((await chartData('phase-swing')).titles, { x: 'swing (rad)', y: 'swingdot (rad/s)' });
    await openTab('control');
    assert.deepEqual((await chartData('control')).titles, { x: 't (s)', y: 'hip_torque (N m)' });
    // Its stick figure on the nominal tape, from the drawing the phase data carry.
    await openTab('animation');
    await page.waitForFunction(() => window.rlcAnimation && window.rlcAnimation.walker === 'tape');
    const anim = await page.evaluate(() => ({ steps: window.rlcAnimation.steps, pose: window.rlcAnimation.pose }));
    assert.equal(anim.steps.length, 6);
    const first = phase.pairs[0].nominal.t.findIndex((t) => t >= phase.nominal_cycle.start - 1e-12);
    const x0 = phase.pairs.map((p) => p.nominal.x[first]);
    const { pose } = anim;
    const near = (p, q, what) => assert.ok(Math.hypot(p[0] - q[0], p[1] - q[1]) < 1e-12, `${what}: (${p}) against (${q})`);
    near(pose.stance, [0, 0], 'stance foot');
    near(pose.points.hip, [Math.sin(x0[0]), Math.cos(x0[0])], 'hip, a leg length from the stance foot');
    near(pose.swing, [Math.sin(x0[0]) - Math.sin(x0[1]), Math.cos(x0[0]) - Math.cos(x0[1])], 'swing foot');
    anim.steps.slice(1).forEach((s, k) => assert.deepEqual(s.foot, anim.steps[k].nextFoot));
    await page.$eval('#anim-time', (input) => { input.value = '250'; input.dispatchEvent(new Event('input')); });
    await shot('09-described-robot-animation');
  });

  it('lists the solves live and puts two side by side on the same axes', async () => {
    await page.click('nav a[data-nav="list"]');
    await page.waitForSelector(`#solves-table tr[data-solve-id="${state.worst}"]`);
    const { items } = await getJson('/api/v1/solves');
    for (const job of items) {
      const row = page.locator(`#solves-table tr[data-solve-id="${job.id}"]`);
      assert.equal(await row.getAttribute('data-state'), job.state);
      const cells = await row.locator('td').allTextContents();
      assert.equal(cells[3], job.model);
      assert.equal(cells[4], job.objective);
      if (job.objective_value === null) assert.equal(cells[5], '—');
      else assert.ok(Math.abs(Number(cells[5]) - Number(job.objective_value.toPrecision(5))) <= 1e-9 * Math.abs(job.objective_value), `value of ${job.id}: ${cells[5]}`);
      // What tells the solves apart.
      const cell = async (column) => row.locator(`td[data-column="${column}"]`).textContent();
      assert.equal(await cell('label'), job.summary.label || '');
      assert.equal(await cell('Q'), `[${job.summary.Q.join(', ')}]`);
      assert.equal(await cell('R'), `[${job.summary.R.join(', ')}]`);
      assert.equal(await cell('samples'), String(job.summary.samples));
      const t = job.summary.terrain;
      assert.equal(await cell('terrain'), `${t.distribution} [${t.low}, ${t.high}] ${t.unit}`);
    }
    assert.equal(await page.textContent(`#solves-table tr[data-solve-id="${state.solve}"] td[data-column="label"]`), 'paper, small');
    // Solves of two models are refused as the second is ticked.
    await page.check(`#solves-table input[data-solve-id="${state.solve}"]`);
    await page.click(`#solves-table input[data-solve-id="${state.slip}"]`);
    await page.waitForSelector('#compare-refused:not([hidden])');
    assert.match(await page.textContent('#compare-refused'), /slip solve and the ticked ones are compass_gait/);
    assert.equal(await page.isChecked(`#solves-table input[data-solve-id="${state.slip}"]`), false);
    assert.equal(await page.isDisabled('#compare-selected'), true);
    await page.uncheck(`#solves-table input[data-solve-id="${state.solve}"]`);
    // On a narrow window the table scrolls sideways, and says so.
    await page.setViewportSize({ width: 800, height: 900 });
    await page.waitForSelector('#solves-table >> xpath=ancestor::div[@data-overflowing]');
    assert.equal(await page.isVisible('.table-scroll:has(#solves-table) .scroll-hint'), true);
    await shot('10-list-narrow');
    await page.setViewportSize({ width: 2560, height: 1440 });
    await page.waitForSelector('.table-scroll:has(#solves-table) .scroll-hint', { state: 'hidden' });
    assert.equal(await page.$('#solves-table >> xpath=ancestor::div[@data-overflowing]'), null, 'a wide screen shows every column');
    await page.setViewportSize(LAPTOP);
    // A solve submitted behind the page's back shows up by polling.
    const queued = await postJson('/api/v1/solves', { ...smallExample(), label: 'sent by another client' });
    state.third = queued.id;
    await page.waitForSelector(`#solves-table tr[data-solve-id="${queued.id}"]`, { timeout: 10000 });
    await shot('10-list');

    await page.check(`#solves-table input[data-solve-id="${state.solve}"]`);
    await page.check(`#solves-table input[data-solve-id="${state.worst}"]`);
    await page.click('#compare-selected');
    await page.waitForFunction(() => location.hash.startsWith('#/compare?ids='));
    await page.waitForSelector('#compare-table');
    assert.equal(await page.textContent(`#compare-table tr[data-solve-id="${state.solve}"] td[data-column="label"]`), 'paper, small');
    assert.equal(await page.textContent(`#compare-table tr[data-solve-id="${state.worst}"] td[data-column="Q"]`), '[10, 10, 1, 1]');
    // The picker refuses a SLIP solve beside the ticked compass gaits, as it is ticked.
    await page.click(`#compare-picker input[data-solve-id="${state.slip}"]`);
    await page.waitForSelector('#compare-picker-refused:not([hidden])');
    assert.equal(await page.isChecked(`#compare-picker input[data-solve-id="${state.slip}"]`), false);
    const ids = [state.solve, state.worst];
    const phases = await Promise.all(ids.map((id) => getJson(`/api/v1/solves/${id}/phase`)));
    for (const [p, pair] of phases[0].pairs.entries()) {
      const chart = await chartData(`compare-${pair.name}`);
      ids.forEach((id, s) => {
        const q = phases[s].pairs[p];
        assert.deepEqual(dataset(chart, `nominal-${id}`), xy(q.nominal.x, q.nominal.y));
        assert.deepEqual(dataset(chart, `post-${id}`), q.post_impact);
      });
    }
    const control = await chartData('compare-control');
    ids.forEach((id, s) => {
      const ph = phases[s];
      assert.deepEqual(dataset(control, `control-${id}`), xy(ph.control.t.map((t) => t - ph.nominal_cycle.start), ph.control.u));
    });
    await shot('11-compare');
  });

  it('plots progress while a solve runs and cancels it', async () => {
    const big = smallExample();
    big.transcription.knots = 80;
    big.terrain.samples.count = 7;
    const job = await postJson('/api/v1/solves', big);
    await page.goto(`${base}/#/solves/${job.id}`);
    await page.waitForFunction(() => window.rlcCharts.progress && window.rlcCharts.progress.data.datasets[0].data.length > 3, null, { timeout: 60000 });
    const shown = await chartData('progress');
    const progress = await getJson(`/api/v1/solves/${job.id}/progress`);
    const drawn = dataset(shown, 'objective');
    assert.ok(progress.iterations.length >= drawn.length);
    assert.deepEqual(drawn, progress.iterations.slice(0, drawn.length).map((p) => ({ x: p.iteration, y: p.objective > 0 ? p.objective : null })));
    assert.equal(await page.isVisible('#cancel-solve'), true);
    await shot('12-running');
    await page.click('#cancel-solve');
    await waitForSolveState(job.id, 'cancelled', 30000);
    assert.equal((await getJson(`/api/v1/solves/${job.id}`)).state, 'cancelled');
    assert.equal(await page.isVisible('#cancel-solve'), false);
  });

  it('shows a failed solve\'s reason without asking for a result it does not have', async () => {
    const short = smallExample();
    short.solver.max_iterations = 3;
    const job = await postJson('/api/v1/solves', short);
    const asked = [];
    const record = (request) => { if (request.url().includes(`/solves/${job.id}/result`)) asked.push(request.url()); };
    page.on('request', record);
    await page.goto(`${base}/#/solves/${job.id}`);
    await waitForSolveState(job.id, 'failed', 60000);
    const failed = await getJson(`/api/v1/solves/${job.id}`);
    await page.waitForSelector('#solve-error:not([hidden])');
    assert.equal(await page.textContent('#solve-error'), failed.error);
    await page.waitForTimeout(1200);  // a poll after the end
    page.off('request', record);
    assert.deepEqual(asked, [], 'no request for the result of a failed solve');
  });

  it('marks an unverified solve in the list and on its page, saying which check failed', async () => {
    // The clearance constraint off: Ipopt converges to a gait whose foot is below the 2-degree
    // ground where the legs cross (guard -0.04 there), which the verdict refuses.
    const scuffing = smallExample();
    scuffing.transcription.knots = 12;
    scuffing.transcription.clearance = false;
    const job = await postJson('/api/v1/solves', scuffing);
    await page.goto(`${base}/#/solves/${job.id}`);
    await waitForSolveState(job.id, 'succeeded', 120000);
    const done = await getJson(`/api/v1/solves/${job.id}`);
    assert.equal(done.verdict.status, 'unverified');
    assert.deepEqual(done.verdict.failed_checks, ['clearance_at_activation']);
    assert.equal((await page.textContent('#solve-state')).trim(), 'unverified');
    await page.waitForSelector('#solve-error:not([hidden])');
    assert.equal(await page.textContent('#solve-error'), done.verdict.explanation);
    await page.goto(`${base}/`);
    const badge = page.locator(`#solves-table tbody tr[data-solve-id="${job.id}"] .badge`);
    await badge.waitFor();
    assert.equal((await badge.textContent()).trim(), 'unverified');
    assert.equal(await badge.getAttribute('title'), done.verdict.explanation);
  });

  it('is usable by keyboard and on a laptop and a wide screen', async () => {
    await page.goto(`${base}/#/solves/${state.solve}`);
    await waitForSolveState(state.solve, 'succeeded');
    await page.focus('#tab-progress');
    await page.keyboard.press('ArrowRight');
    await page.waitForFunction(() => document.body.dataset.tab === 'phase');
    assert.equal(await page.evaluate(() => document.activeElement.id), 'tab-phase');
    await page.setViewportSize({ width: 2560, height: 1440 });
    await page.waitForTimeout(300);
    // Chart.js resizes on its own schedule: wait for it on a loaded machine.
    await page.waitForFunction(() => window.rlcCharts['phase-stance'] && window.rlcCharts['phase-stance'].width > 700, null, { timeout: 10000 }).catch(() => {});
    const wide = await chartData('phase-stance');
    const boxes = await page.$$eval('[data-figure^="phase-"]:not([data-figure="phase-pick"])', (cards) => cards.map((c) => c.getBoundingClientRect().toJSON()));
    assert.equal(boxes.length, 2);
    assert.ok(Math.abs(boxes[0].top - boxes[1].top) < 1 && boxes[1].left > boxes[0].right, 'on a wide screen the portraits sit side by side');
    assert.ok(wide.width > 700, `and are wide (${wide.width} px)`);
    await shot('13-wide-phase-portraits');
    await page.setViewportSize({ width: 1280, height: 720 });
    await page.waitForTimeout(300);
    await openTab('rollouts');
    await page.waitForSelector(`#rollout-summary[data-simulation-id="${state.simulation}"]`);
    const narrow = await chartData('rollout-stance');
    assert.ok(narrow.width > 300 && narrow.width < 1280);
    await shot('14-laptop-rollouts');
    await page.setViewportSize(LAPTOP);
  });

  it('submits a tiny sweep from the Sweeps view and plots its table as the API returns it', async () => {
    await page.click('nav a[data-nav="sweeps"]');
    await page.waitForSelector('#sweep-json-text');
    // The textarea starts from the catalogue's first sweep; the others are a click away.
    const { sweeps } = catalogue();
    assert.equal(sweeps[0].file, 'sweep_survival.json');
    assert.deepEqual(JSON.parse(await page.inputValue('#sweep-json-text')), sweeps[0].sweep);
    assert.deepEqual(await page.$$eval('#sweep-example-picker label.example', (ls) => ls.map((l) => l.dataset.example)), sweeps.map((e) => e.file));
    await page.check(`#sweep-example-picker input[value="${sweeps[1].file}"]`);
    assert.deepEqual(JSON.parse(await page.inputValue('#sweep-json-text')), sweeps[1].sweep);
    // The server's problem+json error is shown naming its JSON pointer.
    const sweep = tinySweep();
    expectedRejections += 1;
    const { points, ...rest } = sweep;
    await page.fill('#sweep-json-text', JSON.stringify({ ...rest, grid: [{ pointer: '/terrain/width', values: [1, 2] }] }, null, 2));
    const [rejected] = await Promise.all([
      page.waitForResponse((r) => r.url().endsWith('/api/v1/sweeps') && r.request().method() === 'POST'),
      page.click('#submit-sweep'),
    ]);
    assert.equal(rejected.status(), 422);
    await page.waitForSelector('#sweep-json-errors:not([hidden]) li[data-pointer="/grid/0/pointer"]');
    assert.match(await page.textContent('#sweep-json-errors'), /\/grid\/0\/pointer.*names no field/);

    await page.fill('#sweep-json-text', JSON.stringify(sweep, null, 2));
    await page.click('#submit-sweep');
    await page.waitForFunction(() => /^#\/sweeps\/[0-9a-f]+$/.test(location.hash));
    const id = (await page.evaluate(() => location.hash)).split('/')[2];
    await page.waitForFunction(() => document.body.dataset.sweepState === 'running', null, { timeout: 10000 });
    await page.waitForFunction(() => ['succeeded', 'partly_failed', 'failed'].includes(document.body.dataset.sweepState), null, { timeout: 120000 });
    // The last render is of the final status; then the counts shown are the API's.
    await page.waitForFunction(() => document.body.dataset.sweepRendered && !document.body.dataset.sweepRendered.startsWith('running'));
    const status = await getJson(`/api/v1/sweeps/${id}`);
    const table = await getJson(`/api/v1/sweeps/${id}/result`);
    assert.equal(status.point_count, 3);
    assert.equal(status.state, 'partly_failed', `the sweep's points: ${JSON.stringify(status.counts)}`);
    assert.equal(table.rows.length, 3);
    for (const row of table.rows.slice(0, 2)) assert.ok(typeof row.survival === 'number' && typeof row.mean_steps === 'number', `point ${row.point} was walked`);
    assert.equal(table.rows[2].state, 'failed');
    assert.match(table.rows[2].reason, /Maximum_Iterations_Exceeded|iteration/i);
    assert.equal(await page.getAttribute('#sweep-state .badge', 'class'), `badge state-${status.state}`);
    assert.equal(await page.textContent('#sweep-state .badge'), 'partly failed');
    assert.match(await page.textContent('#sweep-note'), /2 of 3 points succeeded, 1 failed/);
    assert.equal(await page.textContent('#sweep-counts [data-count="points"] dd'), '3');
    for (const [k, n] of Object.entries(status.counts)) {
      assert.equal(await page.textContent(`#sweep-counts [data-count="${k}"] dd`), String(n), `count of ${k}`);
    }
    // The HTML table has the API's rows.
    const rows = page.locator('#sweep-table tbody tr');
    assert.equal(await rows.count(), table.rows.length);
    for (const row of table.rows) {
      const tr = page.locator(`#sweep-table tbody tr[data-point="${row.point}"]`);
      assert.equal(await tr.getAttribute('data-state'), row.state);
      // Shown to 6 significant digits, solve times to 3.
      for (const [column, digits] of [['objective', 6], ['mean_steps', 6], ['survival', 6], ['iterations', 6], ['solve_seconds', 3], ['warm_start_from', 6]]) {
        const text = await tr.locator(`td[data-column="${column}"]`).textContent();
        if (row[column] === null) assert.equal(text, '—');
        else assert.ok(Math.abs(Number(text) - row[column]) <= 0.5 * 10 ** (1 - digits) * Math.abs(row[column]), `${column} of point ${row.point}: ${text}`);
      }
      // Why a point failed.
      assert.equal(await tr.locator('td[data-column="reason"]').textContent(), row.reason || '');
    }
    // The table as CSV: the API's rows, one column per override.
    const csv = await download(() => page.click('#export-sweep-csv'));
    assert.match(csv.name, /\.csv$/);
    const lines = csv.bytes.toString('utf8').trim().split('\n');
    const pointers = Object.keys(table.rows[0].overrides);
    const columns = table.columns.filter((c) => c !== 'point' && c !== 'overrides');
    assert.equal(lines[0], ['point', ...pointers, ...columns].join(','));
    assert.equal(lines.length, table.rows.length + 1);
    table.rows.forEach((row, i) => {
      const cells = lines[i + 1].match(/("([^"]|"")*"|[^,]*)(,|$)/g).map((c) => c.replace(/,$/, '')).slice(0, 1 + pointers.length + columns.length);
      const unquote = (c) => (c.startsWith('"') ? c.slice(1, -1).replace(/""/g, '"') : c);
      assert.equal(Number(cells[0]), row.point);
      pointers.forEach((p, k) => assert.equal(unquote(cells[1 + k]), typeof row.overrides[p] === 'string' ? row.overrides[p] : JSON.stringify(row.overrides[p])));
      columns.forEach((c, k) => {
        const v = row[c];
        assert.equal(unquote(cells[1 + pointers.length + k]), v === null ? '' : typeof v === 'string' ? v : JSON.stringify(v), `${c} of point ${row.point}`);
      });
    });
    // The plot: each column against the terrain's upper bound, one series per value of the other
    // overrides, exactly the table's values.
    const x = '/terrain/distribution/high';
    await page.selectOption('#sweep-x', x);
    for (const column of ['survival', 'mean_steps', 'objective', 'iterations', 'solve_seconds']) {
      await page.selectOption('#sweep-y', column);
      const chart = await chartData('sweep');
      assert.equal(chart.titles.x, 'slope high (deg)');
      const expected = new Map();
      for (const row of table.rows) {
        const key = `objective = ${row.overrides['/objective']}, /solver/max_iterations = ${row.overrides['/solver/max_iterations']}`;
        if (!expected.has(key)) expected.set(key, []);
        expected.get(key).push({ x: row.overrides[x], y: row[column] });
      }
      assert.equal(chart.datasets.length, expected.size);
      for (const [label, points] of expected) {
        const shown = chart.datasets.find((d) => d.label === label);
        assert.ok(shown, `a series ${label} (has ${chart.datasets.map((d) => d.label).join('; ')})`);
        assert.deepEqual(shown.data, points.sort((a, b) => a.x - b.x));
      }
    }
    // The column is chosen by keyboard too.
    await page.focus('#sweep-y');
    await page.keyboard.press('ArrowUp');
    await page.waitForFunction(() => window.rlcCharts.sweep.options.scales.y.title.text === 'Ipopt iterations');
    const png = await download(() => page.click('[data-export-chart="sweep"]'));
    assertPng(png.bytes, 'the sweep plot');
    await page.selectOption('#sweep-y', 'survival');
    await shot('15-sweep');
    // The Sweeps view lists it (from localStorage: the API has no list of sweeps).
    await page.click('nav a[data-nav="sweeps"]');
    await page.waitForSelector(`#sweeps-table tr[data-sweep-id="${id}"][data-state="${status.state}"]`);
    state.sweep = id;
  });

  it('opens a sweep by id, cancels it, and draws one series per value of the other override, sorted by x', async () => {
    // A 2 x 2 grid of slow points (60 knots), cancelled from the page at once: its rows have no
    // values, but the series and their x values are the grid's.
    const { points, ...rest } = tinySweep();
    rest.base.transcription.knots = 60;
    const grid = { ...rest, grid: [{ pointer: '/terrain/distribution/high', values: [8, 7] }, { pointer: '/terrain/samples/count', values: [3, 5] }] };
    const submitted = await postJson('/api/v1/sweeps', grid);
    await page.fill('#sweep-open-id', submitted.id);
    await page.press('#sweep-open-id', 'Enter');
    await page.waitForFunction((sid) => location.hash === `#/sweeps/${sid}`, submitted.id);
    await page.waitForSelector('#cancel-sweep:not([hidden])');
    await page.click('#cancel-sweep');
    await page.waitForFunction(() => document.body.dataset.sweepRendered === 'cancelled:0,0,0,0,0,0,4', null, { timeout: 30000 });
    assert.equal((await getJson(`/api/v1/sweeps/${submitted.id}`)).counts.cancelled, 4);
    assert.equal(await page.isVisible('#cancel-sweep'), false, 'nothing left to cancel');
    for (const row of (await getJson(`/api/v1/sweeps/${submitted.id}/result`)).rows) {
      assert.ok(row.reason, `point ${row.point} says why it ended`);
    }
    await page.selectOption('#sweep-x', '/terrain/distribution/high');
    const chart = await chartData('sweep');
    assert.deepEqual(chart.datasets.map((d) => [d.label, d.data]), [
      ['terrain samples = 3', [{ x: 7, y: null }, { x: 8, y: null }]],
      ['terrain samples = 5', [{ x: 7, y: null }, { x: 8, y: null }]],
    ]);
    await page.selectOption('#sweep-x', '/terrain/samples/count');
    const other = await chartData('sweep');
    assert.equal(other.titles.x, 'terrain samples');
    // Submitted behind the page's back and nothing solved: the page knows no terrain unit.
    assert.deepEqual(other.datasets.map((d) => [d.label, d.data.map((p) => p.x)]), [
      ['terrain high = 8', [3, 5]],
      ['terrain high = 7', [3, 5]],
    ]);
    await page.click('nav a[data-nav="sweeps"]');
    await page.waitForSelector(`#sweeps-table tr[data-sweep-id="${submitted.id}"]`);
    await page.waitForSelector(`#sweeps-table tr[data-sweep-id="${state.sweep}"]`);
  });

  it('shows the point of a warm-started sweep that waits for its neighbour, then its cold solve', async () => {
    // The first point is slow (60 knots, 9 samples: tens of seconds) and is cancelled once the page
    // has shown the second waiting; the second then starts cold and is cancelled too.
    const base = smallExample();
    base.transcription.knots = 60;
    base.terrain.samples.count = 9;
    const submitted = await postJson('/api/v1/sweeps', {
      base, grid: [{ pointer: '/lqr/R/0', values: [1, 2] }], warm_start: { along: '/lqr/R/0' },
      simulation: { walkers: 3, steps: 10, seed: 1 },
    });
    const first = await getJson(`/api/v1/sweeps/${submitted.id}/result`);
    assert.equal(first.rows[1].solve_id, null);
    await page.click('nav a[data-nav="sweeps"]');
    await page.fill('#sweep-open-id', submitted.id);
    await page.press('#sweep-open-id', 'Enter');
    await page.waitForFunction((sid) => location.hash === `#/sweeps/${sid}`, submitted.id);
    const waiting = page.locator('#sweep-table tbody tr[data-point="1"]');
    await waiting.locator('text=waits for its neighbour').waitFor();
    assert.equal(await waiting.getAttribute('data-state'), 'queued');
    assert.equal(await waiting.locator('a').count(), 0, 'no solve to link to yet');
    await postJson(`/api/v1/solves/${first.rows[0].solve_id}/cancel`, {});
    let second = null;
    for (let i = 0; i < 300 && !second; ++i) {
      second = (await getJson(`/api/v1/sweeps/${submitted.id}/result`)).rows[1].solve_id;
      if (!second) await new Promise((resolve) => setTimeout(resolve, 100));
    }
    assert.ok(second, 'the neighbour ended, so the waiting point was queued');
    await postJson(`/api/v1/solves/${second}/cancel`, {});
    await page.waitForFunction(() => document.body.dataset.sweepRendered === 'cancelled:0,0,0,0,0,0,2', null, { timeout: 60000 });
    assert.equal(await waiting.locator('a').textContent(), second);
    assert.equal(await waiting.locator('td[data-column="warm_start_from"]').textContent(), '—', 'its neighbour was cancelled: a cold start');
  });

  it('asked nothing of other hosts and logged no console errors', async () => {
    assert.deepEqual(foreignRequests, []);
    assert.equal(expectedRejections, 0, 'the provoked 422 was logged');
    assert.deepEqual(consoleErrors, []);
  });
});
