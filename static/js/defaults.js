// Starting points for the submit form. Model parameters and input limits always come from the
// registry (GET /api/v1/models); the rest of a problem (terrain, weights, transcription) has no
// registry default, so the form starts from the model's first example (GET /api/v1/examples,
// examples/catalog.json) and from neutral values for a model without one. The parser's own
// defaults (what an absent field means) are the "default"s of the problem schema the server
// publishes (GET /api/v1/schemas/problem), which the form's sections read.

import { defaultsAt, schemaAt } from './schema.js';

// An example's problem as the form starts from it: the registry's parameter defaults under the
// example's own parameters.
export function exampleProblem(example, model) {
  const problem = structuredClone(example.problem);
  if (model.kind === 'description') return problem;  // the model is the example's description
  const parameters = {};
  for (const p of model.parameters) parameters[p.name] = p.default;
  problem.model = { ...problem.model, parameters: { ...parameters, ...(problem.model.parameters || {}) } };
  if (!Array.isArray(problem.model.input_limits)) problem.model.input_limits = [...model.input_limits];
  return problem;
}

// The first example of the model, else neutral values within the model's terrain range and the
// parser's defaults (`schema`: the problem schema) for the fields the form shows.
export function defaultProblem(model, examples, schema) {
  const example = examples.find((e) => e.problem?.model?.name === model.name);
  if (example) return exampleProblem(example, model);
  // A described family without an example: its model is still to be written.
  if (model.kind === 'description') return { model: { name: model.name }, lqr: { Q: [], R: [] } };
  const parameters = {};
  for (const p of model.parameters) parameters[p.name] = p.default;
  const base = {
    model: { name: model.name, parameters, input_limits: [...model.input_limits] },
  };
  const unit = model.terrain.units[0] || model.terrain.si_unit;
  const scale = unit === 'deg' ? 180 / Math.PI : 1;
  const lo = model.terrain.minimum * scale, hi = model.terrain.maximum * scale;
  const mid = (lo + hi) / 2, half = (hi - lo) / 10;
  return {
    ...base,
    terrain: {
      parameter: model.terrain.parameter, unit, nominal: round(mid),
      distribution: { type: 'uniform', low: round(mid - half), high: round(mid + half) },
      samples: defaultsAt(schema, '/terrain/samples'),
    },
    lqr: { Q: model.state_names.map(() => 1), R: model.input_names.map(() => 1) },
    tracking: { index: schemaAt(schema, '/tracking/index').default },
    objective: schemaAt(schema, '/objective').default,
    transcription: pick(defaultsAt(schema, '/transcription'), ['knots', 'clearance', 'clearance_margin', 'max_duration_ratio']),
    initial_guess: { type: schemaAt(schema, '/initial_guess/type').default },
    solver: pick(defaultsAt(schema, '/solver'), ['max_iterations', 'tolerance', 'max_cpu_seconds']),
  };
}

function pick(object, keys) {
  return Object.fromEntries(keys.map((k) => [k, object[k]]));
}

function round(v) {
  return Math.round(v * 1e6) / 1e6;
}
