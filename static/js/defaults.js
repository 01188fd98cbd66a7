// Starting points for the submit form. Model parameters and input limits always come from the
// registry (GET /api/v1/models); the rest of a problem (terrain, weights, transcription) has no
// registry default, so the form starts from the repository's example where the model has one
// (examples/compass_gait_robust.json, examples/slip_robust.json) and from neutral values otherwise.

const PAPER_EXAMPLES = {
  compass_gait: {
    terrain: {
      parameter: 'slope', unit: 'deg', nominal: 5.0,
      distribution: { type: 'uniform', low: 2.0, high: 8.0 },
      samples: { count: 5, rule: 'equally_spaced' },
    },
    lqr: { Q: [10, 10, 1, 1], R: [1] },
    tracking: { index: 'time' },
    objective: 'expected_cost_to_go',
    transcription: { knots: 34, clearance: true, clearance_margin: 0.0, max_duration_ratio: 1.2 },
    initial_guess: { type: 'passive' },
    solver: { max_iterations: 3000, tolerance: 1e-6, max_cpu_seconds: 600 },
  },
  // The SLIP needs a discount (its energy is a neutral mode), a pinned apex and a duration ratio
  // of 3; see docs/RESULTS.md.
  slip: {
    terrain: {
      parameter: 'height', unit: 'm', nominal: 0.0,
      distribution: { type: 'uniform', low: -0.05, high: 0.05 },
      samples: { count: 5, rule: 'equally_spaced' },
    },
    lqr: { Q: [0, 100, 100, 100], R: [1], discount: 0.5 },
    tracking: { index: 'time' },
    objective: 'expected_cost_to_go',
    transcription: { knots: 30, clearance: true, clearance_margin: 0.0, max_duration_ratio: 3.0, pinned_states: ['y', 'ydot'] },
    initial_guess: { type: 'passive' },
    solver: { max_iterations: 1000, tolerance: 1e-9, max_cpu_seconds: 600 },
  },
};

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

export function defaultProblem(model) {
  const parameters = {};
  for (const p of model.parameters) parameters[p.name] = p.default;
  const base = {
    model: { name: model.name, parameters, input_limits: [...model.input_limits] },
  };
  const example = PAPER_EXAMPLES[model.name];
  if (example) return { ...base, ...structuredClone(example) };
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
