// The submit form: the common fields of a problem (model and its parameters, terrain
// distribution, samples, knots, objective, Q and R), an "edit as JSON" view of the same problem,
// client-side checks against the problem schema the server publishes (validate.js), and the
// server's problem+json errors shown next to the field that errors[0].pointer names. A model
// family of kind "description" (planar_robot: a robot described by its links or a URDF document)
// is edited as the JSON of its `model` object, starting from its examples; what that model is (its
// states and inputs for Q, R and the pinned states, its terrain) comes from
// POST /api/v1/models/describe as it is edited.

import { api, ApiError } from './api.js';
import { clear, el } from './dom.js';
import { defaultProblem, exampleProblem, PARSER_DEFAULTS } from './defaults.js';
import { examplePicker } from './examples.js';
import { fmt, validateProblem } from './validate.js';

const DEG = 180 / Math.PI;

export async function mountForm(view, ctx, params) {
  const [models, schema] = await Promise.all([ctx.models(), ctx.problemSchema()]);
  if (models.length === 0) throw new Error('the server has no registered models');
  // Only examples of models this server has.
  const examples = (await ctx.examples()).examples.filter((e) => models.some((m) => m.name === e.problem?.model?.name));

  let base = null;        // the problem the form edits; keeps fields the form does not show
  let source = 'defaults';
  if (params.from) {
    try {
      const result = await api.result(params.from);
      base = structuredClone(result.problem);
      source = `solve ${params.from}`;
    } catch (e) {
      source = `defaults (could not load solve ${params.from}: ${e.message})`;
    }
  }
  const first = base && models.find((m) => m.name === base?.model?.name) ? base.model.name : models[0].name;
  if (!base) base = defaultProblem(models.find((m) => m.name === first), examples);
  // The example the form starts from (none when it starts from a solve).
  let picked = params.from ? null : examples.find((e) => e.problem.model.name === first) || null;

  const fields = new Map();   // JSON pointer -> {wrap, input, error}
  let submitted = false;
  const touched = new Set();
  let mode = 'form';

  // ---- Field builders ---------------------------------------------------------------------
  let idCounter = 0;
  function field(pointer, label, input, hint = '') {
    const id = `f${++idCounter}`;
    input.id = id;
    input.dataset.pointer = pointer;
    const error = el('p', { class: 'field-error', id: `${id}-error`, 'aria-live': 'polite', hidden: true });
    const hintNode = el('p', { class: 'hint', id: `${id}-hint`, text: hint });
    input.setAttribute('aria-describedby', `${id}-hint ${id}-error`);
    const wrap = el('div', { class: 'field', dataset: { pointer } }, el('label', { for: id, text: label }), input, hintNode, error);
    fields.set(pointer, { wrap, input, error, hint: hintNode });
    // The model select rebuilds the form first (its own handler), then checks.
    if (pointer !== '/model/name') input.addEventListener('change', () => { touched.add(pointer); liveCheck(); });
    return wrap;
  }
  // A group of inputs under one pointer (Q, R): the group shows array-level errors.
  function group(pointer, legend, children, hint = '') {
    const error = el('p', { class: 'field-error', 'aria-live': 'polite', hidden: true });
    const wrap = el('fieldset', { class: 'group', dataset: { pointer } }, el('legend', { text: legend }),
      el('div', { class: 'grid small' }, children), hint ? el('p', { class: 'hint', text: hint }) : null, error);
    fields.set(pointer, { wrap, input: wrap.querySelector('input,select'), error });
    return wrap;
  }
  const num = (attrs = {}) => el('input', { type: 'number', step: 'any', inputmode: 'decimal', ...attrs });
  const select = (options, attrs = {}) => el('select', attrs, options.map(([value, text]) => el('option', { value, text })));

  // ---- The form ---------------------------------------------------------------------------
  const modelSelect = select(models.map((m) => [m.name, m.name]), { name: 'model' });
  const modelDescription = el('p', { class: 'hint' });
  const parameterBox = el('div', { class: 'grid' });
  const parameterHead = el('h4', { text: 'Parameters' });
  const limitFields = el('div', { class: 'grid', id: 'input-limit-fields' });
  const modelText = el('textarea', { name: 'model_json', rows: 18, spellcheck: 'false' });
  const modelStatus = el('p', { class: 'hint', id: 'model-status', role: 'status' });
  const limitLo = num({ name: 'input_lower' }), limitHi = num({ name: 'input_upper' });
  const unitSelect = el('select', { name: 'unit' });
  const nominal = num({ name: 'nominal' });
  const distType = select([['uniform', 'uniform'], ['normal', 'normal (truncated)'], ['discrete', 'discrete']], { name: 'distribution' });
  const low = num({ name: 'low' }), high = num({ name: 'high' });
  const mean = num({ name: 'mean' }), stddev = num({ name: 'stddev' });
  const values = el('input', { type: 'text', name: 'values', placeholder: 'e.g. 2, 5, 8', spellcheck: 'false' });
  const probabilities = el('input', { type: 'text', name: 'probabilities', placeholder: 'blank: equal', spellcheck: 'false' });
  const sampleCount = num({ name: 'samples', step: '1', min: '1', inputmode: 'numeric' });
  const sampleRule = select([['equally_spaced', 'equally spaced'], ['gauss_legendre', 'Gauss-Legendre']], { name: 'rule' });
  const knots = num({ name: 'knots', step: '1', min: '4', inputmode: 'numeric' });
  const clearance = el('input', { type: 'checkbox', name: 'clearance' });
  const margin = num({ name: 'clearance_margin' });
  const ratio = num({ name: 'max_duration_ratio' });
  const objective = select([
    ['expected_cost_to_go', 'expected cost-to-go (robust, the paper)'],
    ['worst_case_cost_to_go', 'worst-case cost-to-go'],
    ['effort', 'effort (energy-optimal)'],
  ], { name: 'objective' });
  const qBox = el('div', { class: 'weights' }), rBox = el('div', { class: 'weights' });
  const discount = num({ name: 'discount', placeholder: '1' });
  const pinnedBox = el('div', { class: 'checks' });
  const pinnedError = el('p', { class: 'field-error', 'aria-live': 'polite', hidden: true });
  const pinnedGroup = el('fieldset', { class: 'group', dataset: { pointer: '/transcription/pinned_states' } },
    el('legend', { text: 'Pinned states' }), pinnedBox,
    el('p', { class: 'hint', text: 'held at the initial guess\'s value at the nominal post-impact knot (the SLIP example pins y and ydot, i.e. its apex)' }),
    pinnedError);
  fields.set('/transcription/pinned_states', { wrap: pinnedGroup, input: null, error: pinnedError });
  const trackingIndex = select([['time', 'time (the paper)'], ['phase', 'phase']], { name: 'tracking_index' });
  const labelLimit = schema.properties.label.maxLength;  // the server's, in characters
  const label = el('input', { type: 'text', name: 'label', maxlength: String(labelLimit), spellcheck: 'false',
    placeholder: 'e.g. paper, K = 5' });
  const maxIterations = num({ name: 'max_iterations', step: '1', inputmode: 'numeric' });
  const tolerance = num({ name: 'tolerance' });
  const maxCpu = num({ name: 'max_cpu_seconds' });

  const generalError = el('div', { class: 'error-box', role: 'alert', hidden: true, id: 'form-error' });
  const submitButton = el('button', { type: 'submit', id: 'submit-solve', text: 'Submit solve' });
  const checkButton = el('button', { type: 'button', class: 'secondary', id: 'check-problem', text: 'Check' });
  const resetButton = el('button', { type: 'button', class: 'secondary', text: 'Reset to defaults' });
  const checkStatus = el('span', { class: 'ok-text', id: 'check-status', role: 'status' });
  const formTab = el('button', { type: 'button', role: 'tab', id: 'tab-form', 'aria-selected': 'true', 'aria-controls': 'problem-form-fields', text: 'Form' });
  const jsonTab = el('button', { type: 'button', role: 'tab', id: 'tab-json', 'aria-selected': 'false', 'aria-controls': 'problem-json', text: 'Edit as JSON' });
  const jsonText = el('textarea', { id: 'problem-json-text', rows: 28, spellcheck: 'false', 'aria-label': 'Problem JSON', 'aria-describedby': 'json-errors' });
  const jsonErrors = el('div', { id: 'json-errors', class: 'field-error', 'aria-live': 'polite', hidden: true });

  const distributionFields = {
    low: field('/terrain/distribution/low', 'Low', low),
    high: field('/terrain/distribution/high', 'High', high),
    mean: field('/terrain/distribution/mean', 'Mean', mean),
    stddev: field('/terrain/distribution/stddev', 'Std. deviation', stddev),
    values: field('/terrain/distribution/values', 'Values', values, 'comma-separated'),
    probabilities: field('/terrain/distribution/probabilities', 'Probabilities', probabilities, 'comma-separated, sum 1; blank for equal'),
  };

  limitFields.append(field('/model/input_limits/0', 'Input lower limit', limitLo), field('/model/input_limits/1', 'Input upper limit', limitHi));

  const picker = examplePicker(examples, (entry) => {
    picked = entry;
    const model = models.find((m) => m.name === entry.problem.model.name);
    base = exampleProblem(entry, model);
    fill(base);
    if (mode === 'json') jsonText.value = JSON.stringify(build(), null, 2);
    sourceNote.textContent = `Starting from examples/${entry.file}.`;
    submitted = false;
    touched.clear();
    clearErrors();
  });
  const sourceNote = el('span', { class: 'hint', id: 'form-source', text: picked ? `Starting from examples/${picked.file}.` : `Starting from ${source}.` });

  const fieldsBox = el('div', { id: 'problem-form-fields', role: 'tabpanel', 'aria-labelledby': 'tab-form' },
    el('div', { class: 'grid wide' }, field('/label', 'Label (optional)', label,
      `a name for this solve in the lists and in Compare; up to ${labelLimit} characters, stored with the problem`)),
    el('fieldset', {}, el('legend', { text: 'Model' }),
      el('div', { class: 'grid' }, field('/model/name', 'Model', modelSelect)),
      modelDescription,
      parameterHead, parameterBox,
      limitFields,
      field('/model', 'Model description (JSON)', modelText,
        'The robot\'s links (or a URDF document), actuators, feet, relabelling, guard and phase, as in the examples; ' +
        'checked against the model\'s schema as you type, and described by the server.'),
      modelStatus),
    el('fieldset', {}, el('legend', { text: 'Terrain' }),
      el('div', { class: 'grid' },
        field('/terrain/unit', 'Unit', unitSelect),
        field('/terrain/nominal', 'Nominal', nominal, 'the terrain of the nominal cycle'),
        field('/terrain/distribution/type', 'Distribution', distType),
        ...Object.values(distributionFields)),
      el('p', { class: 'hint', id: 'terrain-range-hint' }),
      el('div', { class: 'grid' },
        field('/terrain/samples/count', 'Samples K', sampleCount, '1 to 25 terrain samples'),
        field('/terrain/samples/rule', 'Sample rule', sampleRule))),
    el('fieldset', {}, el('legend', { text: 'Objective and weights' }),
      el('div', { class: 'grid wide' }, field('/objective', 'Objective', objective)),
      el('div', { class: 'weight-groups' },
        group('/lqr/Q', 'Q (state weights, diagonal)', qBox, '>= 0'),
        group('/lqr/R', 'R (input weights, diagonal)', rBox, '> 0')),
      el('div', { class: 'grid' },
        field('/lqr/discount', 'Discount', discount, '(0, 1], per step at the jump; blank: 1 (none). A gait with a neutral mode (the SLIP\'s energy) needs < 1'))),
    el('fieldset', {}, el('legend', { text: 'Transcription' }),
      el('div', { class: 'grid' },
        field('/transcription/knots', 'Knots N', knots, '4 to 400 intervals (the server may allow fewer)'),
        field('/transcription/clearance', 'Foot clearance', clearance, 'enforce that no sample hits the ground early'),
        field('/transcription/clearance_margin', 'Clearance margin', margin, '0 to 1, in terrain units (rad, m)'),
        field('/transcription/max_duration_ratio', 'Max duration ratio', ratio, 'neighbouring intervals, >= 1')),
      pinnedGroup),
    el('details', { class: 'advanced' }, el('summary', { text: 'Tracking and solver settings' }),
      el('div', { class: 'grid' },
        field('/tracking/index', 'Tracking index', trackingIndex),
        field('/solver/max_iterations', 'Max iterations', maxIterations, '1 to 100000'),
        field('/solver/tolerance', 'Tolerance', tolerance, '(0, 1]'),
        field('/solver/max_cpu_seconds', 'Max CPU seconds', maxCpu, '(0, 86400]; the server may allow less'))));

  const jsonBox = el('div', { id: 'problem-json', role: 'tabpanel', 'aria-labelledby': 'tab-json', hidden: true },
    el('p', { class: 'hint', text: 'The same problem as JSON (the request body of POST /api/v1/solves). Fields the form does not show are kept.' }),
    jsonText, jsonErrors);

  const form = el('form', { id: 'problem-form', novalidate: true },
    el('div', { class: 'tabs', role: 'tablist', 'aria-label': 'Problem editor' }, formTab, jsonTab),
    generalError, fieldsBox, jsonBox,
    el('div', { class: 'actions' }, submitButton, checkButton, resetButton, checkStatus, sourceNote));

  view.append(el('section', { class: 'card form-card' },
    el('div', { class: 'card-head' }, el('h2', { text: 'New solve' })),
    el('p', { class: 'hint', text: 'One direct-collocation program for the nominal cycle, K one-step trajectories on sampled terrain and the periodic LQR cost-to-go (the paper, eqs. 7-21).' }),
    picker.node,
    form));
  picker.select(picked ? picked.file : '');

  // ---- Model-dependent parts ----------------------------------------------------------------
  const family = () => models.find((m) => m.name === modelSelect.value) || models[0];
  const isDescribed = (m) => m.kind === 'description';
  // A described family's model as the server describes the editor's JSON (null: not yet, or the
  // JSON is not a model, describeError says why); with it, the family's entry says what a
  // parameter family's says.
  let described = null, describeError = null;
  const currentModel = () => (isDescribed(family()) && described ? { ...family(), ...described } : family());
  const knownModels = () => models.map((m) => (m.name === modelSelect.value ? currentModel() : m));
  const stateNames = (model) => model.state_names || [];
  const inputNames = (model) => model.input_names || [];

  function buildModelFields(model) {
    for (const key of [...fields.keys()]) {
      if (key.startsWith('/model/parameters/') || /^\/lqr\/[QR]\/\d+$/.test(key)) fields.delete(key);
    }
    const editor = isDescribed(model);
    parameterHead.hidden = parameterBox.hidden = editor;
    limitFields.hidden = editor;
    fields.get('/model').wrap.hidden = modelStatus.hidden = !editor;
    clear(parameterBox);
    for (const p of model.parameters || []) {
      parameterBox.append(field(`/model/parameters/${p.name}`, `${p.name} (${p.unit})`,
        num({ name: `param_${p.name}` }),
        `${p.description}; > ${fmt(p.exclusive_minimum)} and < ${fmt(p.exclusive_maximum)}; default ${fmt(p.default)}`));
    }
    clear(qBox);
    stateNames(model).forEach((name, i) => qBox.append(field(`/lqr/Q/${i}`, name, num({ name: `Q${i}` }))));
    clear(rBox);
    inputNames(model).forEach((name, i) => rBox.append(field(`/lqr/R/${i}`, name, num({ name: `R${i}` }))));
    clear(pinnedBox);
    for (const name of stateNames(model)) {
      const box = el('input', { type: 'checkbox', id: `pin-${name}`, name: 'pinned_states', value: name });
      box.addEventListener('change', () => { touched.add('/transcription/pinned_states'); liveCheck(); });
      pinnedBox.append(el('label', { for: box.id }, box, name));
    }
    clear(unitSelect);
    for (const u of model.terrain?.units || ['m', 'deg', 'rad']) unitSelect.append(el('option', { value: u, text: u }));
    modelDescription.textContent = model.description;
    if (editor) return;
    limitLo.placeholder = String(model.input_limits[0]);
    limitHi.placeholder = String(model.input_limits[1]);
    // The limits' unit is the input's (N m for a torque, rad for the SLIP's angle of attack).
    const unit = model.input_units?.[0] || '';
    for (const [input, which] of [[limitLo, 'lower'], [limitHi, 'upper']]) {
      const wrap = input.closest('.field');
      if (wrap) wrap.querySelector('label').textContent = `Input ${which} limit${unit ? ` (${unit})` : ''}`;
    }
  }

  // The editor's model as JSON, or undefined (modelTextError says why).
  let modelTextError = null;
  function readModelText() {
    try {
      modelTextError = null;
      return JSON.parse(modelText.value);
    } catch (e) {
      modelTextError = `is not valid JSON: ${e.message}`;
      return undefined;
    }
  }

  // Asks the server what the editor's model is, then rebuilds Q, R, the pinned states and the
  // terrain unit for it, keeping the values of `problem` (the one being filled) or the form's.
  let describing = 0;
  async function describeModel(problem = null) {
    const mine = ++describing;
    const keep = problem || build();
    const given = readModelText();
    modelStatus.textContent = 'Describing…';
    let answer = null, failure = null;
    if (given === undefined) {
      failure = { pointer: '/model', message: modelTextError };
    } else {
      try {
        answer = await api.describeModel(given);
      } catch (e) {
        const detail = e instanceof ApiError ? e.problem.errors?.[0]?.detail || e.message : e.message;
        const pointer = e instanceof ApiError && e.pointer !== null ? e.pointer : '/model';
        failure = { pointer, message: detail.startsWith(`${pointer} `) ? detail.slice(pointer.length + 1) : detail };
      }
    }
    if (mine !== describing) return;  // a newer edit is being described
    described = answer;
    describeError = failure;
    if (failure) {
      modelStatus.textContent = `Not a robot yet: ${failure.pointer} ${failure.message}`;
      return;
    }
    const coordinates = answer.state_names.slice(0, answer.state_names.length / 2);
    modelStatus.textContent = `${coordinates.length} coordinates (${coordinates.join(', ')}), ` +
      `${answer.input_names.length} actuators (${answer.input_names.join(', ')}), terrain ${answer.terrain.parameter} (${answer.terrain.si_unit}).`;
    buildModelFields(currentModel());
    fillModelDependent(keep, currentModel());
    updateTerrainHints();
  }
  let describeTimer = 0;
  modelText.addEventListener('input', () => {
    clearTimeout(describeTimer);
    describeTimer = setTimeout(() => { touched.add('/model'); describeModel().then(liveCheck); }, 400);
  });

  function updateTerrainHints() {
    const model = currentModel();
    const scale = unitSelect.value === 'deg' ? DEG : 1;
    document.getElementById('terrain-range-hint').textContent = model.terrain
      ? `${model.terrain.parameter} in the model's range [${fmt(model.terrain.minimum * scale)}, ${fmt(model.terrain.maximum * scale)}] ${unitSelect.value}`
      : '';
    const type = distType.value;
    distributionFields.low.hidden = distributionFields.high.hidden = type === 'discrete';
    distributionFields.mean.hidden = distributionFields.stddev.hidden = type !== 'normal';
    distributionFields.values.hidden = distributionFields.probabilities.hidden = type !== 'discrete';
  }

  // ---- Problem <-> form -----------------------------------------------------------------------
  const setNum = (input, v) => { input.value = v === undefined || v === null ? '' : String(v); };
  const readNum = (input) => (input.value.trim() === '' ? null : Number(input.value));
  const readList = (input) => input.value.split(/[\s,;]+/).filter(Boolean).map((s) => {
    const v = Number(s);
    return Number.isFinite(v) ? v : null;
  });

  function fill(problem) {
    label.value = typeof problem?.label === 'string' ? problem.label : '';
    const name = problem?.model?.name;
    if (models.some((m) => m.name === name)) modelSelect.value = name;
    if (isDescribed(family())) {
      described = null;
      modelText.value = JSON.stringify(problem?.model ?? { name: family().name }, null, 2);
    }
    const model = currentModel();
    buildModelFields(model);
    const given = problem?.model?.parameters || {};
    for (const p of model.parameters || []) {
      setNum(fields.get(`/model/parameters/${p.name}`).input, given[p.name] !== undefined ? given[p.name] : p.default);
    }
    if (!isDescribed(model)) {
      const limits = Array.isArray(problem?.model?.input_limits) ? problem.model.input_limits : model.input_limits;
      setNum(limitLo, limits[0]);
      setNum(limitHi, limits[1]);
    }
    const terrain = problem?.terrain || {};
    fillModelDependent(problem, model);
    setNum(nominal, terrain.nominal);
    const d = terrain.distribution || {};
    distType.value = ['uniform', 'normal', 'discrete'].includes(d.type) ? d.type : 'uniform';
    setNum(low, d.low);
    setNum(high, d.high);
    setNum(mean, d.mean);
    setNum(stddev, d.stddev);
    values.value = Array.isArray(d.values) ? d.values.join(', ') : '';
    probabilities.value = Array.isArray(d.probabilities) ? d.probabilities.join(', ') : '';
    const samples = { ...PARSER_DEFAULTS.samples, ...(terrain.samples || {}) };
    setNum(sampleCount, samples.count);
    sampleRule.value = samples.rule;
    objective.value = problem?.objective || PARSER_DEFAULTS.objective;
    setNum(discount, problem?.lqr?.discount);
    const tr = { ...PARSER_DEFAULTS.transcription, ...(problem?.transcription || {}) };
    setNum(knots, tr.knots);
    clearance.checked = tr.clearance !== false;
    setNum(margin, tr.clearance_margin);
    setNum(ratio, tr.max_duration_ratio);
    trackingIndex.value = problem?.tracking?.index || 'time';
    const s = { ...PARSER_DEFAULTS.solver, ...(problem?.solver || {}) };
    setNum(maxIterations, s.max_iterations);
    setNum(tolerance, s.tolerance);
    setNum(maxCpu, s.max_cpu_seconds);
    updateTerrainHints();
    // A described robot's Q, R and pinned states follow once the server has described it.
    return isDescribed(family()) ? describeModel(problem) : Promise.resolve();
  }

  // The fields that depend on what the model is: Q, R, the pinned states and the terrain unit.
  function fillModelDependent(problem, model) {
    const q = problem?.lqr?.Q || [], r = problem?.lqr?.R || [];
    stateNames(model).forEach((_, i) => setNum(fields.get(`/lqr/Q/${i}`).input, q[i] ?? 1));
    inputNames(model).forEach((_, i) => setNum(fields.get(`/lqr/R/${i}`).input, r[i] ?? 1));
    const pinned = Array.isArray(problem?.transcription?.pinned_states) ? problem.transcription.pinned_states : [];
    for (const box of pinnedBox.querySelectorAll('input')) box.checked = pinned.includes(box.value);
    const unit = problem?.terrain?.unit;
    const units = [...unitSelect.options].map((o) => o.value);
    unitSelect.value = units.includes(unit) ? unit : model.terrain?.si_unit || units[0];
  }

  function build() {
    const model = currentModel();
    const problem = structuredClone(base);
    if (isDescribed(model)) {
      problem.model = readModelText();
    } else {
      const parameters = {};
      for (const p of model.parameters) parameters[p.name] = readNum(fields.get(`/model/parameters/${p.name}`).input);
      problem.model = { name: model.name, parameters, input_limits: [readNum(limitLo), readNum(limitHi)] };
    }
    const distribution = { type: distType.value };
    if (distType.value === 'discrete') {
      distribution.values = readList(values);
      if (probabilities.value.trim() !== '') distribution.probabilities = readList(probabilities);
    } else {
      distribution.low = readNum(low);
      distribution.high = readNum(high);
      if (distType.value === 'normal') {
        distribution.mean = readNum(mean);
        distribution.stddev = readNum(stddev);
      }
    }
    problem.terrain = {
      parameter: model.terrain?.parameter ?? base.terrain?.parameter, unit: unitSelect.value, nominal: readNum(nominal), distribution,
      samples: { count: readNum(sampleCount), rule: sampleRule.value },
    };
    // Until a described robot is described, its weights are the problem's own.
    problem.lqr = isDescribed(model) && !described ? { Q: base.lqr?.Q, R: base.lqr?.R } : {
      Q: stateNames(model).map((_, i) => readNum(fields.get(`/lqr/Q/${i}`).input)),
      R: inputNames(model).map((_, i) => readNum(fields.get(`/lqr/R/${i}`).input)),
    };
    if (discount.value.trim() !== '') problem.lqr.discount = readNum(discount);
    problem.objective = objective.value;
    problem.tracking = { ...(isObject(base.tracking) ? base.tracking : {}), index: trackingIndex.value };
    problem.transcription = {
      ...(isObject(base.transcription) ? base.transcription : {}),
      knots: readNum(knots), clearance: clearance.checked, clearance_margin: readNum(margin), max_duration_ratio: readNum(ratio),
    };
    // Sent when a state is ticked or the problem had the field; otherwise left out, as in the examples.
    const pinned = [...pinnedBox.querySelectorAll('input:checked')].map((b) => b.value);
    if (pinned.length > 0 || Array.isArray(base.transcription?.pinned_states)) problem.transcription.pinned_states = pinned;
    else delete problem.transcription.pinned_states;
    problem.solver = {
      ...(isObject(base.solver) ? base.solver : {}),
      max_iterations: readNum(maxIterations), tolerance: readNum(tolerance), max_cpu_seconds: readNum(maxCpu),
    };
    if (!problem.initial_guess) problem.initial_guess = { type: 'passive' };
    if (label.value.trim() !== '') problem.label = label.value.trim();
    else delete problem.label;
    return problem;
  }

  // ---- Errors ---------------------------------------------------------------------------------
  function fieldFor(pointer) {
    let p = pointer;
    while (p) {
      const f = fields.get(p);
      if (f && !f.wrap.hidden && !f.wrap.closest('[hidden]')) return f;
      p = p.slice(0, p.lastIndexOf('/'));
    }
    return null;
  }

  function clearErrors() {
    checkStatus.textContent = '';
    for (const f of fields.values()) {
      f.error.hidden = true;
      f.error.textContent = '';
      f.wrap.classList.remove('invalid');
      if (f.input) f.input.removeAttribute('aria-invalid');
    }
    generalError.hidden = true;
    clear(generalError);
    jsonErrors.hidden = true;
    clear(jsonErrors);
  }

  // errors: [{pointer, message}]; source: 'client' | 'server'. Returns the first field shown.
  function showErrors(errors, origin, { only = null } = {}) {
    let firstField = null;
    const loose = [];
    for (const e of errors) {
      if (only && ![...only].some((t) => e.pointer === t || e.pointer.startsWith(`${t}/`))) continue;
      if (mode === 'json') {
        loose.push(e);
        continue;
      }
      const f = fieldFor(e.pointer);
      if (!f) {
        loose.push(e);
        continue;
      }
      if (!f.error.hidden) continue;  // one message per field
      f.error.textContent = f === fields.get(e.pointer) ? e.message : `${e.pointer}: ${e.message}`;
      f.error.hidden = false;
      f.error.dataset.origin = origin;
      f.wrap.classList.add('invalid');
      if (f.input) f.input.setAttribute('aria-invalid', 'true');
      if (!firstField) firstField = f;
    }
    if (loose.length > 0) {
      const target = mode === 'json' ? jsonErrors : generalError;
      target.append(el('p', { text: origin === 'server' ? 'The server rejected the problem:' : 'Please fix:' }),
        el('ul', {}, loose.map((e) => el('li', {}, el('code', { text: e.pointer || '(document)' }), ' ', e.message))));
      target.hidden = false;
      target.dataset.origin = origin;
    }
    return firstField;
  }

  // The client's checks: the schema and the relations (validate.js), and for a described robot
  // what the server said of the editor's model when it described it.
  function check(problem) {
    if (mode !== 'form') return validateProblem(problem, models, schema);
    const errors = validateProblem(problem, knownModels(), schema);
    if (!isDescribed(family())) return errors;
    if (modelTextError) return [{ pointer: '/model', message: modelTextError }, ...errors.filter((e) => !e.pointer.startsWith('/model'))];
    const near = (e) => e.pointer === describeError.pointer || e.pointer.startsWith(`${describeError.pointer}/`);
    if (describeError && !errors.some(near)) errors.unshift(describeError);
    return errors;
  }

  function liveCheck() {
    clearErrors();
    const errors = check(build());
    showErrors(errors, 'client', { only: submitted ? null : touched });
  }

  // ---- Modes ----------------------------------------------------------------------------------
  function setMode(next) {
    if (next === mode) return true;
    if (next === 'json') {
      const problem = build();
      if (problem.model === undefined) {  // the model editor's JSON does not parse
        clearErrors();
        showErrors([{ pointer: '/model', message: modelTextError }], 'client');
        return false;
      }
      jsonText.value = JSON.stringify(problem, null, 2);
    } else {
      let parsed;
      try {
        parsed = JSON.parse(jsonText.value);
      } catch (e) {
        clearErrors();
        showErrors([{ pointer: '', message: `is not valid JSON: ${e.message}` }], 'client');
        return false;
      }
      if (!isObject(parsed)) {
        clearErrors();
        showErrors([{ pointer: '', message: 'must be an object' }], 'client');
        return false;
      }
      base = parsed;
      fill(parsed);
    }
    mode = next;
    clearErrors();
    fieldsBox.hidden = mode !== 'form';
    jsonBox.hidden = mode !== 'json';
    formTab.setAttribute('aria-selected', String(mode === 'form'));
    jsonTab.setAttribute('aria-selected', String(mode === 'json'));
    return true;
  }
  formTab.addEventListener('click', () => setMode('form'));
  jsonTab.addEventListener('click', () => setMode('json'));
  for (const tab of [formTab, jsonTab]) {
    tab.addEventListener('keydown', (e) => {
      if (e.key === 'ArrowRight' || e.key === 'ArrowLeft') {
        const other = tab === formTab ? jsonTab : formTab;
        other.focus();
        other.click();
      }
    });
  }

  // ---- Events ---------------------------------------------------------------------------------
  modelSelect.addEventListener('change', () => {
    base = defaultProblem(family(), examples);
    picked = examples.find((e) => e.problem.model.name === family().name) || null;
    picker.select(picked ? picked.file : '');
    sourceNote.textContent = picked ? `Starting from examples/${picked.file}.` : 'Starting from defaults.';
    fill(base).then(liveCheck);
  });
  distType.addEventListener('change', () => { updateTerrainHints(); liveCheck(); });
  unitSelect.addEventListener('change', () => {
    // Convert the terrain numbers to the new unit.
    const factor = unitSelect.value === 'deg' ? DEG : 1 / DEG;
    for (const input of [nominal, low, high, mean, stddev]) {
      const v = readNum(input);
      if (v !== null && Number.isFinite(v)) input.value = String(Number((v * factor).toPrecision(10)));
    }
    if (values.value.trim()) values.value = readList(values).map((v) => (v === null ? '' : Number((v * factor).toPrecision(10)))).join(', ');
    updateTerrainHints();
  });
  resetButton.addEventListener('click', () => {
    // Back to the example picked (or the model's first), as it is in examples/.
    base = picked && picked.problem.model.name === family().name
      ? exampleProblem(picked, family()) : defaultProblem(family(), examples);
    fill(base);
    if (mode === 'json') jsonText.value = JSON.stringify(build(), null, 2);
    submitted = false;
    touched.clear();
    clearErrors();
  });

  function currentDocument() {
    if (mode === 'form') return { problem: build(), text: null };
    try {
      return { problem: JSON.parse(jsonText.value), text: jsonText.value };
    } catch (e) {
      return { problem: undefined, text: jsonText.value, parseError: e.message };
    }
  }

  function clientCheck() {
    clearErrors();
    const { problem, text, parseError } = currentDocument();
    if (parseError) {
      showErrors([{ pointer: '', message: `is not valid JSON: ${parseError}` }], 'client');
      return null;
    }
    const errors = check(problem);
    if (errors.length > 0) {
      const f = showErrors(errors, 'client');
      if (f && f.input) f.input.focus();
      else if (mode === 'json') jsonText.focus();
      return null;
    }
    return { problem, text };
  }

  checkButton.addEventListener('click', () => {
    submitted = true;
    checkStatus.textContent = clientCheck() ? 'The problem passes the client-side checks.' : '';
  });

  form.addEventListener('submit', async (event) => {
    event.preventDefault();
    submitted = true;
    const checked = clientCheck();
    if (!checked) return;
    submitButton.disabled = true;
    submitButton.textContent = 'Submitting…';
    try {
      const job = await api.submitSolve(checked.text !== null ? checked.text : checked.problem);
      ctx.navigate(`#/solves/${job.id}`);
    } catch (e) {
      clearErrors();
      if (e instanceof ApiError) {
        const pointer = e.pointer;
        const raw = e.problem.errors?.[0]?.detail || e.problem.detail || e.message;
        const message = pointer && raw.startsWith(`${pointer} `) ? raw.slice(pointer.length + 1) : raw;
        const f = showErrors([{ pointer: pointer ?? '', message: pointer === null ? `${e.problem.title || 'Error'}: ${message}` : message }], 'server');
        if (f && f.input) f.input.focus();
      } else {
        showErrors([{ pointer: '', message: e.message }], 'server');
      }
    } finally {
      submitButton.disabled = false;
      submitButton.textContent = 'Submit solve';
    }
  });

  await fill(base);
  return () => {
    // A description asked for as the user left is not waited for.
    clearTimeout(describeTimer);
    describing += 1;
  };
}

function isObject(v) {
  return v !== null && typeof v === 'object' && !Array.isArray(v);
}
