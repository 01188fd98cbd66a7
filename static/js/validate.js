// Client-side checks of a problem document, so that most mistakes are shown next to their field
// before anything is sent. The structure (fields, types, ranges, names) is checked against the
// problem's JSON Schema that the server publishes (GET /api/v1/schemas/problem, schema.js); what
// a schema cannot say, relations between fields, is checked here by hand. The server stays the
// authority: it also applies its own limits (e.g. the largest knot count it accepts), and its
// problem+json errors are shown the same way.

import { checkSchema, escapePointer, fmt, schemaAt } from './schema.js';

export { fmt };

const isNum = (v) => typeof v === 'number' && Number.isFinite(v);

// doc: the problem; models: GET /api/v1/models's list; schema: GET /api/v1/schemas/problem.
// Returns [{pointer, message}], empty when the document passes every check.
export function validateProblem(doc, models, schema) {
  const errors = checkSchema(schema, doc);
  // Relations are checked where the fields they relate passed the schema.
  const failed = (pointer) => errors.some((e) => e.pointer === pointer || e.pointer.startsWith(`${pointer}/`) ||
                                                 pointer.startsWith(`${e.pointer}/`));
  const add = (pointer, message) => {
    if (!failed(pointer)) errors.push({ pointer, message });
  };
  const model = models.find((m) => m.name === doc?.model?.name);
  if (!model || failed('/model/name')) return errors;
  if (!failed('/model/parameters')) checkRelations(model, doc.model.parameters, add);
  const limits = doc.model.input_limits;
  if (Array.isArray(limits) && !failed('/model/input_limits') && !(limits[0] < limits[1])) {
    add('/model/input_limits', `must be [lower, upper] with lower < upper (got [${fmt(limits[0])}, ${fmt(limits[1])}])`);
  }
  // A model described in the problem (not by parameters) says its terrain range in the server's answer.
  if (model.terrain && !failed('/terrain/unit') && !failed('/terrain/distribution/type')) {
    checkTerrain(doc.terrain, model.terrain, add, failed);
  }
  const t = doc.transcription || {};
  if (!failed('/transcription/min_duration') && !failed('/transcription/max_duration')) {
    const low = t.min_duration ?? schemaAt(schema, '/transcription/min_duration').default;
    const high = t.max_duration ?? schemaAt(schema, '/transcription/max_duration').default;
    if (!(high > low)) add('/transcription/max_duration', `must be > ${fmt(low)} (got ${fmt(high)})`);
  }
  // The coarser meshes increase and lie below the problem's own knots (solver/problem.cc).
  if (Array.isArray(t.mesh_refinement) && !failed('/transcription/mesh_refinement') && !failed('/transcription/knots')) {
    const knots = t.knots ?? schemaAt(schema, '/transcription/knots').default;
    t.mesh_refinement.forEach((n, i) => {
      const lowest = i === 0 ? 4 : t.mesh_refinement[i - 1] + 1;
      if (!(n >= lowest && n < knots)) {
        add(`/transcription/mesh_refinement/${i}`, `must be an integer in [${lowest}, ${knots - 1}]: the meshes increase, ` +
          `and each is coarser than /transcription/knots (got ${fmt(n)})`);
      }
    });
  }
  return errors;
}

// The relations between the model's parameters that it publishes (GET /api/v1/models; declared
// beside its parameters in models/*.cc, which the server checks the same way): left < factor x
// right, or left > factor x right, over the given parameters and the defaults of the others.
function checkRelations(model, given, add) {
  const values = {};
  for (const p of model.parameters || []) values[p.name] = given?.[p.name] ?? p.default;
  for (const r of model.relations || []) {
    const left = values[r.left], bound = r.factor * values[r.right];
    const less = r.operator === '<';
    if (!(less ? left < bound : left > bound)) {
      add(`/model/parameters/${escapePointer(r.left)}`, `${r.requirement} (got ${fmt(left)} ${less ? '>=' : '<='} ${fmt(bound)})`);
    }
  }
}

// The distribution within the model's terrain range, low < high, the nominal within the
// distribution, a normal's mean near its range, discrete probabilities that sum to 1: each where
// the fields it relates passed the schema.
function checkTerrain(terrain, spec, add, failed) {
  const scale = (terrain.unit ?? spec.si_unit) === 'deg' ? Math.PI / 180 : 1;
  const d = terrain.distribution;
  const at = (key) => `/terrain/distribution/${escapePointer(key)}`;
  const valid = (...keys) => keys.every((k) => !failed(at(k)));
  const inRange = (v, pointer) => {
    if (v * scale < spec.minimum || v * scale > spec.maximum) {
      add(pointer, `must lie in the model's ${spec.parameter} range [${fmt(spec.minimum / scale)}, ${fmt(spec.maximum / scale)}]`);
    }
  };
  let low, high;
  if (d.type === 'discrete') {
    if (!valid('values')) return;
    d.values.forEach((v, i) => inRange(v, `${at('values')}/${i}`));
    low = Math.min(...d.values);
    high = Math.max(...d.values);
    if (Array.isArray(d.probabilities) && valid('probabilities')) {
      if (d.probabilities.length !== d.values.length) {
        add(at('probabilities'), `must have ${d.values.length} entries (got ${d.probabilities.length})`);
      } else {
        const total = d.probabilities.reduce((a, b) => a + b, 0);
        if (Math.abs(total - 1) > 1e-6) add(at('probabilities'), `must sum to 1 (got ${fmt(total)})`);
      }
    }
  } else {
    if (!valid('low', 'high')) return;
    ({ low, high } = d);
    if (!(low < high)) {
      add(at('low'), `must be < high (got ${fmt(low)} >= ${fmt(high)})`);
      return;
    }
    inRange(low, at('low'));
    inRange(high, at('high'));
    if (d.type === 'normal' && valid('mean', 'stddev') && (d.mean < low - 4 * d.stddev || d.mean > high + 4 * d.stddev)) {
      add(at('mean'), 'must lie within 4 stddev of [low, high] (the truncated range would hold almost no probability)');
    }
  }
  const nominal = terrain.nominal;
  if (!failed('/terrain/nominal') && isNum(nominal) && (nominal < low - 1e-12 / scale || nominal > high + 1e-12 / scale)) {
    add('/terrain/nominal', `must lie in the distribution's range [${fmt(low)}, ${fmt(high)}] (got ${fmt(nominal)})`);
  }
}
