// Client-side checks of a problem document that mirror the server's parser (solver/problem.cc,
// models/registry.cc, common/json_reader.cc): the same fields, bounds and JSON pointers, so that
// most mistakes are shown next to their field before anything is sent. The server stays the
// authority (it also applies its own limits, e.g. the largest knot count it accepts); its
// problem+json errors are shown the same way.

const MAX_KNOTS = 400;    // solver/problem.h kMaxKnots
const MAX_SAMPLES = 25;   // solver/problem.h kMaxSamples
export const MAX_LABEL_CHARACTERS = 200;  // solver/problem.cc kMaxLabelCharacters

// Constraints between a model's parameters that the registry's bounds cannot express.
const MODEL_RULES = {
  compass_gait: (p, add) => {
    if (isNum(p.center_of_mass_leg) && isNum(p.length_leg) && !(p.center_of_mass_leg < p.length_leg)) {
      add('/model/parameters/center_of_mass_leg',
          `must be < length_leg (got ${fmt(p.center_of_mass_leg)} >= ${fmt(p.length_leg)})`);
    }
  },
  slip: (p, add) => {
    if (isNum(p.apex_height) && isNum(p.rest_length) && !(p.apex_height > p.rest_length * 0.5)) {
      add('/model/parameters/apex_height', `must be above half the rest length (got ${fmt(p.apex_height)})`);
    }
  },
};

function isNum(v) {
  return typeof v === 'number' && Number.isFinite(v);
}
function isObj(v) {
  return v !== null && typeof v === 'object' && !Array.isArray(v);
}
export function fmt(v) {
  if (!isNum(v)) return String(v);
  return String(Number(v.toPrecision(10)));
}
function typeName(v) {
  if (v === null) return 'null';
  if (Array.isArray(v)) return 'array';
  return typeof v === 'number' ? 'number' : typeof v;
}
function esc(key) {
  return key.replace(/~/g, '~0').replace(/\//g, '~1');
}

// Returns [{pointer, message}], empty when the document passes every check.
export function validateProblem(doc, models) {
  const errors = [];
  const add = (pointer, message) => errors.push({ pointer, message });

  // A reader over one object, like JsonObjectReader: typed getters and unknown-key detection.
  const reader = (value, pointer) => {
    if (!isObj(value)) {
      add(pointer, `must be an object (got ${typeName(value)})`);
      return null;
    }
    const read = new Set();
    const at = (k) => `${pointer}/${esc(k)}`;
    return {
      at,
      has: (k) => Object.prototype.hasOwnProperty.call(value, k),
      child: (k) => { read.add(k); return value[k]; },
      number(k, { required = true, fallback } = {}) {
        read.add(k);
        if (!(k in value)) {
          if (required) add(at(k), 'is required');
          return fallback;
        }
        const v = value[k];
        if (typeof v !== 'number') { add(at(k), `must be a number (got ${typeName(v)})`); return undefined; }
        if (!Number.isFinite(v)) { add(at(k), 'must be a finite number'); return undefined; }
        return v;
      },
      integer(k, { required = true, fallback } = {}) {
        read.add(k);
        if (!(k in value)) {
          if (required) add(at(k), 'is required');
          return fallback;
        }
        const v = value[k];
        if (typeof v !== 'number' || !Number.isInteger(v)) {
          add(at(k), `must be an integer (got ${typeof v === 'number' ? fmt(v) : typeName(v)})`);
          return undefined;
        }
        return v;
      },
      string(k, { required = true, fallback } = {}) {
        read.add(k);
        if (!(k in value)) {
          if (required) add(at(k), 'is required');
          return fallback;
        }
        if (typeof value[k] !== 'string') { add(at(k), `must be a string (got ${typeName(value[k])})`); return undefined; }
        return value[k];
      },
      bool(k, fallback) {
        read.add(k);
        if (!(k in value)) return fallback;
        if (typeof value[k] !== 'boolean') { add(at(k), `must be true or false (got ${typeName(value[k])})`); return undefined; }
        return value[k];
      },
      numbers(k, size = -1, { required = true } = {}) {
        read.add(k);
        if (!(k in value)) {
          if (required) add(at(k), 'is required');
          return undefined;
        }
        const v = value[k];
        if (!Array.isArray(v)) { add(at(k), `must be an array of numbers (got ${typeName(v)})`); return undefined; }
        if (size >= 0 && v.length !== size) { add(at(k), `must have ${size} entries (got ${v.length})`); return undefined; }
        if (size < 0 && v.length === 0) { add(at(k), 'must not be empty'); return undefined; }
        let ok = true;
        v.forEach((x, i) => {
          if (typeof x !== 'number' || !Number.isFinite(x)) {
            add(`${at(k)}/${i}`, typeof x !== 'number' ? `must be a number (got ${typeName(x)})` : 'must be a finite number');
            ok = false;
          }
        });
        return ok ? v : undefined;
      },
      finish() {
        for (const k of Object.keys(value)) if (!read.has(k)) add(at(k), 'is not a known field');
      },
    };
  };
  const range = (v, pointer, { above, atLeast, atMost, below }) => {
    if (!isNum(v)) return;
    if (above !== undefined && !(v > above)) add(pointer, `must be > ${fmt(above)} (got ${fmt(v)})`);
    else if (atLeast !== undefined && !(v >= atLeast)) add(pointer, `must be >= ${fmt(atLeast)} (got ${fmt(v)})`);
    else if (atMost !== undefined && !(v <= atMost)) add(pointer, `must be <= ${fmt(atMost)} (got ${fmt(v)})`);
    else if (below !== undefined && !(v < below)) add(pointer, `must be < ${fmt(below)} (got ${fmt(v)})`);
  };

  const root = reader(doc, '');
  if (!root) return errors;

  // Model.
  let model = null;
  let modelReader = null;
  if (!root.has('model')) {
    add('/model', 'is required');
    root.child('model');
  } else {
    modelReader = reader(root.child('model'), '/model');
  }
  if (modelReader) {
    const name = modelReader.string('name');
    model = models.find((m) => m.name === name) || null;
    if (name !== undefined && !model) {
      add('/model/name', `must name a registered model (${models.map((m) => m.name).join(', ')}); got "${name}"`);
    }
    const given = modelReader.child('parameters');
    const values = {};
    if (given !== undefined && model) {
      const pr = reader(given, '/model/parameters');
      if (pr) {
        for (const spec of model.parameters) {
          if (pr.has(spec.name)) values[spec.name] = pr.number(spec.name);
        }
        pr.finish();
      }
    }
    if (model) {
      for (const spec of model.parameters) {
        const v = values[spec.name] === undefined ? spec.default : values[spec.name];
        const pointer = `/model/parameters/${esc(spec.name)}`;
        if (values[spec.name] === undefined && given && given[spec.name] !== undefined) continue;  // already reported
        range(v, pointer, { above: spec.exclusive_minimum });
        if (isNum(v) && v > spec.exclusive_minimum) range(v, pointer, { below: spec.exclusive_maximum });
        values[spec.name] = v;
      }
      if (MODEL_RULES[model.name]) MODEL_RULES[model.name](values, add);
    }
    const limits = modelReader.numbers('input_limits', 2, { required: false });
    if (limits && !(limits[0] < limits[1])) {
      add('/model/input_limits', `must be [lower, upper] with lower < upper (got [${fmt(limits[0])}, ${fmt(limits[1])}])`);
    }
    modelReader.finish();
  }

  // Terrain.
  if (!root.has('terrain')) {
    add('/terrain', 'is required');
    root.child('terrain');
  } else {
    const t = reader(root.child('terrain'), '/terrain');
    if (t) {
      const spec = model ? model.terrain : null;
      const parameter = t.string('parameter', { required: false, fallback: spec ? spec.parameter : undefined });
      if (spec && parameter !== undefined && parameter !== spec.parameter) {
        add('/terrain/parameter', `must be "${spec.parameter}" for ${model.name} (got "${parameter}")`);
      }
      const unit = t.string('unit', { required: false, fallback: spec ? spec.si_unit : undefined });
      if (spec && unit !== undefined && !spec.units.includes(unit)) {
        add('/terrain/unit', `must be one of ${spec.units.join(', ')} (got "${unit}")`);
      }
      const scale = unit === 'deg' ? Math.PI / 180 : 1;
      let low, high;
      if (!t.has('distribution')) {
        add('/terrain/distribution', 'is required');
        t.child('distribution');
      } else {
        [low, high] = checkDistribution(t.child('distribution'), '/terrain/distribution', scale, spec, { reader, add, range });
      }
      const samplesValue = t.child('samples');
      if (samplesValue !== undefined) {
        const s = reader(samplesValue, '/terrain/samples');
        if (s) {
          const count = s.integer('count', { required: false, fallback: 5 });
          if (isNum(count) && (count < 1 || count > MAX_SAMPLES)) {
            add('/terrain/samples/count', `must be an integer in [1, ${MAX_SAMPLES}] (got ${count})`);
          }
          const rule = s.string('rule', { required: false, fallback: 'equally_spaced' });
          if (rule !== undefined && rule !== 'equally_spaced' && rule !== 'gauss_legendre') {
            add('/terrain/samples/rule', `must be "equally_spaced" or "gauss_legendre" (got "${rule}")`);
          }
          s.finish();
        }
      }
      const nominal = t.number('nominal');
      if (isNum(nominal) && isNum(low) && isNum(high) &&
          (nominal * scale < low - 1e-12 || nominal * scale > high + 1e-12)) {
        add('/terrain/nominal', `must lie in the distribution's range [${fmt(low / scale)}, ${fmt(high / scale)}] (got ${fmt(nominal)})`);
      }
      t.finish();
    }
  }

  // LQR weights and the tracking controller.
  const weights = (r, base) => {
    const nx = model ? model.state_names.length : -1, nu = model ? model.input_names.length : -1;
    const q = r.numbers('Q', nx), rr = r.numbers('R', nu);
    (q || []).forEach((v, i) => {
      range(v, `${base}/Q/${i}`, { atLeast: 0 });
      range(v, `${base}/Q/${i}`, { atMost: 1e8 });
    });
    (rr || []).forEach((v, i) => {
      range(v, `${base}/R/${i}`, { above: 0 });
      range(v, `${base}/R/${i}`, { atMost: 1e8 });
    });
    const discount = r.number('discount', { required: false, fallback: 1 });
    range(discount, `${base}/discount`, { above: 0 });
    range(discount, `${base}/discount`, { atMost: 1 });
  };
  if (!root.has('lqr')) {
    add('/lqr', 'is required');
    root.child('lqr');
  } else {
    const l = reader(root.child('lqr'), '/lqr');
    if (l) {
      weights(l, '/lqr');
      l.finish();
    }
  }
  const trackingValue = root.child('tracking');
  if (trackingValue !== undefined) {
    const tr = reader(trackingValue, '/tracking');
    if (tr) {
      const index = tr.string('index', { required: false, fallback: 'time' });
      if (index !== undefined && index !== 'time' && index !== 'phase') {
        add('/tracking/index', `must be "time" or "phase" (got "${index}")`);
      }
      if (tr.has('Q') || tr.has('R')) weights(tr, '/tracking');
      tr.finish();
    }
  }
  if (root.has('objective')) {
    const objective = root.string('objective');
    const known = ['expected_cost_to_go', 'effort', 'worst_case_cost_to_go'];
    if (objective !== undefined && !known.includes(objective)) {
      add('/objective', `must be one of ${known.join(', ')} (got "${objective}")`);
    }
  }

  // Transcription.
  const transcriptionValue = root.child('transcription');
  if (transcriptionValue !== undefined) {
    const t = reader(transcriptionValue, '/transcription');
    if (t) {
      const knots = t.integer('knots', { required: false, fallback: 34 });
      if (isNum(knots) && (knots < 4 || knots > MAX_KNOTS)) {
        add('/transcription/knots', `must be an integer in [4, ${MAX_KNOTS}] (got ${knots})`);
      }
      t.bool('clearance', true);
      const margin = t.number('clearance_margin', { required: false, fallback: 0 });
      range(margin, '/transcription/clearance_margin', { atLeast: 0 });
      range(margin, '/transcription/clearance_margin', { atMost: 1 });
      const ratio = t.number('max_duration_ratio', { required: false, fallback: 1.2 });
      range(ratio, '/transcription/max_duration_ratio', { atLeast: 1 });
      range(ratio, '/transcription/max_duration_ratio', { atMost: 1e3 });
      const minDuration = t.number('min_duration', { required: false, fallback: 1e-3 });
      range(minDuration, '/transcription/min_duration', { above: 0 });
      const maxDuration = t.number('max_duration', { required: false, fallback: 0.06 });
      if (isNum(minDuration)) range(maxDuration, '/transcription/max_duration', { above: minDuration });
      range(maxDuration, '/transcription/max_duration', { atMost: 10 });
      const durations = t.string('durations', { required: false, fallback: 'free' });
      if (durations !== undefined && durations !== 'free' && durations !== 'uniform_body') {
        add('/transcription/durations', `must be "free" or "uniform_body" (got "${durations}")`);
      }
      const advance = t.number('min_phase_advance', { required: false, fallback: 1e-4 });
      range(advance, '/transcription/min_phase_advance', { atLeast: 0 });
      const headroom = t.number('input_headroom', { required: false, fallback: 0 });
      range(headroom, '/transcription/input_headroom', { atLeast: 0 });
      range(headroom, '/transcription/input_headroom', { below: 1 });
      const pinned = t.child('pinned_states');
      if (pinned !== undefined) {
        if (!Array.isArray(pinned)) {
          add('/transcription/pinned_states', `must be an array of state names (got ${typeName(pinned)})`);
        } else if (model) {
          const names = model.state_names, seen = new Set();
          for (const [i, item] of pinned.entries()) {
            const pointer = `/transcription/pinned_states/${i}`;
            if (typeof item !== 'string' || !names.includes(item)) {
              add(pointer, `must name a state of ${model.name} (${names.join(', ')})`);
              break;  // the server stops at its first error
            }
            if (seen.has(item)) {
              add(pointer, `names "${item}" twice`);
              break;
            }
            seen.add(item);
          }
        }
      }
      t.finish();
    }
  }

  // Solver settings.
  const solverValue = root.child('solver');
  if (solverValue !== undefined) {
    const s = reader(solverValue, '/solver');
    if (s) {
      const iterations = s.integer('max_iterations', { required: false, fallback: 3000 });
      if (isNum(iterations) && (iterations < 1 || iterations > 100000)) {
        add('/solver/max_iterations', `must be an integer in [1, 100000] (got ${iterations})`);
      }
      const tolerance = s.number('tolerance', { required: false, fallback: 1e-6 });
      range(tolerance, '/solver/tolerance', { above: 0 });
      range(tolerance, '/solver/tolerance', { atMost: 1 });
      const cpu = s.number('max_cpu_seconds', { required: false, fallback: 600 });
      range(cpu, '/solver/max_cpu_seconds', { above: 0 });
      range(cpu, '/solver/max_cpu_seconds', { atMost: 86400 });
      const ipopt = s.child('ipopt');
      if (ipopt !== undefined) {
        if (!isObj(ipopt)) {
          add('/solver/ipopt', 'must be an object of Ipopt options');
        } else {
          const reserved = ['max_iter', 'tol', 'max_cpu_time', 'print_level', 'hessian_approximation', 'linear_solver', 'sb'];
          for (const [name, option] of Object.entries(ipopt)) {
            const pointer = `/solver/ipopt/${esc(name)}`;
            if (!(typeof option === 'string' || (typeof option === 'number' && Number.isFinite(option)))) {
              add(pointer, 'must be a string or a finite number');
            } else if (reserved.includes(name)) {
              add(pointer, 'is set by rlc; use the solver fields instead');
            }
          }
        }
      }
      s.finish();
    }
  }

  // Initial guess.
  const guessValue = root.child('initial_guess');
  if (guessValue !== undefined) {
    const g = reader(guessValue, '/initial_guess');
    if (g) {
      const type = g.string('type', { required: false, fallback: 'passive' });
      if (type === 'result') {
        const result = g.child('result');
        if (result === undefined) add('/initial_guess/result', 'is required');
        else if (!isObj(result)) add('/initial_guess/result', 'must be a result object');
      } else if (type !== undefined && type !== 'passive') {
        add('/initial_guess/type', `must be "passive" or "result" (got "${type}")`);
      }
      g.finish();
    }
  }
  // A name the user gives the solve, shown in the lists (solver/problem.h kMaxLabelBytes).
  const label = root.string('label', { required: false });
  // Characters as the server and JSON Schema count them: code points.
  if (typeof label === 'string' && [...label].length > MAX_LABEL_CHARACTERS) {
    add('/label', `must be at most ${MAX_LABEL_CHARACTERS} characters (got ${[...label].length})`);
  }
  root.finish();
  return errors;
}

// Returns [low, high] of the distribution in SI units (undefined where unknown).
function checkDistribution(value, pointer, scale, spec, { reader, add, range }) {
  const d = reader(value, pointer);
  if (!d) return [undefined, undefined];
  const inRange = (si, field) => {
    if (spec && isNum(si) && (si < spec.minimum || si > spec.maximum)) {
      add(field, `must lie in the model's ${spec.parameter} range [${fmt(spec.minimum / scale)}, ${fmt(spec.maximum / scale)}]`);
    }
  };
  const type = d.string('type');
  let low, high;
  if (type === 'uniform' || type === 'normal') {
    const lo = d.number('low'), hi = d.number('high');
    if (isNum(lo) && isNum(hi)) {
      low = lo * scale;
      high = hi * scale;
      if (!(low < high)) {
        add(d.at('low'), `must be < high (got ${fmt(lo)} >= ${fmt(hi)})`);
      } else {
        inRange(low, d.at('low'));
        inRange(high, d.at('high'));
      }
    }
    if (type === 'normal') {
      const mean = d.number('mean'), stddev = d.number('stddev');
      range(stddev, d.at('stddev'), { above: 0 });
      if (isNum(mean) && isNum(stddev) && isNum(lo) && isNum(hi) && stddev > 0 &&
          (mean < lo - 4 * stddev || mean > hi + 4 * stddev)) {
        add(d.at('mean'), 'must lie within 4 stddev of [low, high] (the truncated range would hold almost no probability)');
      }
    }
  } else if (type === 'discrete') {
    const values = d.numbers('values');
    if (values) {
      if (values.length > 64) add(d.at('values'), 'must have at most 64 entries');
      values.forEach((v, i) => inRange(v * scale, `${d.at('values')}/${i}`));
      low = Math.min(...values) * scale;
      high = Math.max(...values) * scale;
      if (d.has('probabilities')) {
        const p = d.numbers('probabilities', values.length);
        if (p) {
          p.forEach((v, i) => range(v, `${d.at('probabilities')}/${i}`, { atLeast: 0 }));
          const total = p.reduce((a, b) => a + b, 0);
          if (Math.abs(total - 1) > 1e-6) add(d.at('probabilities'), `must sum to 1 (got ${fmt(total)})`);
        }
      }
    } else {
      d.child('probabilities');
    }
  } else if (type !== undefined) {
    add(d.at('type'), `must be one of uniform, discrete, normal (got "${type}")`);
  }
  d.finish();
  return [low, high];
}
