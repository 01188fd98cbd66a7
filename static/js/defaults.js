// Starting points for the submit form. Model parameters and input limits always come from the
// registry (GET /api/v1/models); the rest of a problem (terrain, weights, transcription) has no
// registry default, so the form starts from the model's first example (GET /api/v1/examples,
// examples/catalog.json) and from neutral values for a model without one.

// Default values of the server's parser (solver/problem.h), used where a field is absent.
export const PARSER_DEFAULTS = {
  samples: { count: 5, rule: 'equally_spaced' },
  transcription: {
    knots: 34, clearance: true, clearance_margin: 0.0, max_duration_ratio: 1.2,
    min_duration: 1e-3, max_duration: 0.06, min_phase_advance: 1e-4,
  },
  solver: { max_iterations: 3000, tolerance: 1e-6, max_cpu_seconds: 600 },
  objective: 'expected_cost_to_go',
  tracking: { index: 'time' },
};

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

// The first example of the model, else neutral values within the model's terrain range.
export function defaultProblem(model, examples = []) {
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
      samples: { ...PARSER_DEFAULTS.samples },
    },
    lqr: { Q: model.state_names.map(() => 1), R: model.input_names.map(() => 1) },
    tracking: { index: 'time' },
    objective: 'expected_cost_to_go',
    transcription: { knots: 34, clearance: true, clearance_margin: 0.0, max_duration_ratio: 1.2 },
    initial_guess: { type: 'passive' },
    solver: { ...PARSER_DEFAULTS.solver },
  };
}

function round(v) {
  return Math.round(v * 1e6) / 1e6;
}
