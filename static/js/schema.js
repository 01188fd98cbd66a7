// Checks a value against a JSON Schema the server publishes (GET /api/v1/schemas/problem). The
// dialect is OpenAPI 3.0's, where exclusiveMinimum and exclusiveMaximum are flags on minimum and
// maximum; the numeric form of later drafts is read too. Errors are [{pointer, message}], one per
// JSON pointer, worded like the server's, in the order their fields stand in the value.

export function checkSchema(schema, value) {
  const errors = [];
  check(schema, value, '', errors, schema);
  const seen = new Set();
  const unique = errors.filter((e) => !seen.has(e.pointer) && seen.add(e.pointer));
  const order = documentOrder(value);
  const rank = (pointer) => {
    for (let p = pointer; ; p = p.slice(0, p.lastIndexOf('/'))) {
      if (order.has(p)) return order.get(p) + (p === pointer ? 0 : 0.5);  // a missing field after its parent
      if (p === '') return 0;
    }
  };
  return unique.map((e, i) => ({ e, i, r: rank(e.pointer) })).sort((a, b) => a.r - b.r || a.i - b.i).map(({ e }) => e);
}

export function fmt(v) {
  if (typeof v !== 'number' || !Number.isFinite(v)) return String(v);
  return String(Number(v.toPrecision(10)));
}

export function typeName(v) {
  if (v === null) return 'null';
  if (Array.isArray(v)) return 'array';
  return typeof v;
}

export function escapePointer(key) {
  return String(key).replace(/~/g, '~0').replace(/\//g, '~1');
}

function isObject(v) {
  return v !== null && typeof v === 'object' && !Array.isArray(v);
}

function hasType(value, type) {
  switch (type) {
    case 'object': return isObject(value);
    case 'array': return Array.isArray(value);
    case 'string': return typeof value === 'string';
    case 'boolean': return typeof value === 'boolean';
    case 'null': return value === null;
    case 'number': return typeof value === 'number' && Number.isFinite(value);
    case 'integer': return typeof value === 'number' && Number.isInteger(value);
    default: return true;
  }
}

function typeMessage(type, value) {
  switch (type) {
    case 'number': return typeof value === 'number' ? 'must be a finite number' : `must be a number (got ${typeName(value)})`;
    case 'integer': return `must be an integer (got ${typeof value === 'number' ? fmt(value) : typeName(value)})`;
    case 'boolean': return `must be true or false (got ${typeName(value)})`;
    case 'object': return `must be an object (got ${typeName(value)})`;
    case 'array': return `must be an array (got ${typeName(value)})`;
    default: return `must be a ${type} (got ${typeName(value)})`;
  }
}

function show(v) {
  return typeof v === 'string' ? `"${v}"` : typeof v === 'number' ? fmt(v) : JSON.stringify(v);
}

function enumMessage(values, value) {
  const wanted = values.length === 1 ? `must be ${show(values[0])}`
    : values.length === 2 ? `must be ${show(values[0])} or ${show(values[1])}`
      : `must be one of ${values.join(', ')}`;
  return `${wanted} (got ${show(value)})`;
}

function same(a, b) {
  return JSON.stringify(a) === JSON.stringify(b);
}

function resolve(root, ref) {
  if (!ref.startsWith('#')) throw new Error(`schema: only local references are read (got ${ref})`);
  let node = root;
  for (const part of ref.slice(1).split('/').filter(Boolean)) {
    node = node?.[part.replace(/~1/g, '/').replace(/~0/g, '~')];
  }
  if (node === undefined) throw new Error(`schema: ${ref} does not resolve`);
  return node;
}

// The bounds of a number, in either dialect: [{limit, open}] for the lower and the upper end.
function bounds(schema) {
  const end = (inclusive, exclusive) => {
    if (typeof exclusive === 'number') return { limit: exclusive, open: true };
    if (typeof inclusive === 'number') return { limit: inclusive, open: exclusive === true };
    return null;
  };
  return [end(schema.minimum, schema.exclusiveMinimum), end(schema.maximum, schema.exclusiveMaximum)];
}

function check(schema, value, pointer, errors, root) {
  if (schema === undefined || schema === true) return;
  const add = (message, at = pointer) => errors.push({ pointer: at, message });
  if (schema === false) {
    add('is not allowed here');
    return;
  }
  if (schema.$ref !== undefined) {
    check(resolve(root, schema.$ref), value, pointer, errors, root);
    return;
  }
  const nullAllowed = value === null && schema.nullable === true;
  if (schema.type !== undefined && !nullAllowed) {
    const types = Array.isArray(schema.type) ? schema.type : [schema.type];
    if (!types.some((t) => hasType(value, t))) {
      add(typeMessage(types[0], value));
      return;  // nothing else can be said of a value of the wrong type
    }
  }
  if (schema.enum !== undefined && !schema.enum.some((e) => same(e, value))) {
    add(enumMessage(schema.enum, value));
    return;
  }
  if (schema.const !== undefined && !same(schema.const, value)) {
    add(enumMessage([schema.const], value));
    return;
  }
  if (typeof value === 'number') checkNumber(schema, value, add);
  if (typeof value === 'string') checkString(schema, value, add);
  if (Array.isArray(value)) checkArray(schema, value, pointer, errors, root, add);
  if (isObject(value)) checkObject(schema, value, pointer, errors, root, add);
  for (const part of schema.allOf || []) check(part, value, pointer, errors, root);
  if (schema.anyOf) checkAlternatives(schema.anyOf, false, value, pointer, errors, root);
  if (schema.oneOf) checkAlternatives(schema.oneOf, true, value, pointer, errors, root);
  if (schema.not !== undefined) checkNot(schema.not, value, pointer, errors, root);
}

function checkNumber(schema, value, add) {
  const [low, high] = bounds(schema);
  if (schema.type === 'integer' && low && high && !low.open && !high.open) {
    if (value < low.limit || value > high.limit) add(`must be an integer in [${fmt(low.limit)}, ${fmt(high.limit)}] (got ${fmt(value)})`);
    return;
  }
  if (low && (low.open ? !(value > low.limit) : !(value >= low.limit))) {
    add(`must be ${low.open ? '>' : '>='} ${fmt(low.limit)} (got ${fmt(value)})`);
  } else if (high && (high.open ? !(value < high.limit) : !(value <= high.limit))) {
    add(`must be ${high.open ? '<' : '<='} ${fmt(high.limit)} (got ${fmt(value)})`);
  } else if (typeof schema.multipleOf === 'number' && !Number.isInteger(value / schema.multipleOf)) {
    add(`must be a multiple of ${fmt(schema.multipleOf)} (got ${fmt(value)})`);
  }
}

function checkString(schema, value, add) {
  const length = [...value].length;  // code points, as JSON Schema counts
  if (typeof schema.minLength === 'number' && length < schema.minLength) {
    add(`must be at least ${schema.minLength} characters (got ${length})`);
  } else if (typeof schema.maxLength === 'number' && length > schema.maxLength) {
    add(`must be at most ${schema.maxLength} characters (got ${length})`);
  } else if (typeof schema.pattern === 'string' && !new RegExp(schema.pattern, 'u').test(value)) {
    add(`must match ${schema.pattern}`);
  }
}

function checkArray(schema, value, pointer, errors, root, add) {
  const { minItems: min, maxItems: max } = schema;
  if (typeof min === 'number' && min === max && value.length !== min) {
    add(`must have ${min} entries (got ${value.length})`);
    return;
  }
  if (typeof min === 'number' && value.length < min) {
    add(min === 1 ? 'must not be empty' : `must have at least ${min} entries (got ${value.length})`);
    return;
  }
  if (typeof max === 'number' && value.length > max) {
    add(`must have at most ${max} entries (got ${value.length})`);
    return;
  }
  value.forEach((item, i) => {
    const itemSchema = Array.isArray(schema.items) ? schema.items[i] : schema.items;
    check(itemSchema, item, `${pointer}/${i}`, errors, root);
  });
  if (schema.uniqueItems === true) {
    for (let i = 1; i < value.length; i++) {
      const first = value.findIndex((other) => same(other, value[i]));
      if (first < i) {
        add(`repeats ${show(value[i])} (entry ${first})`, `${pointer}/${i}`);
        break;
      }
    }
  }
}

function checkObject(schema, value, pointer, errors, root, add) {
  const at = (key) => `${pointer}/${escapePointer(key)}`;
  for (const key of schema.required || []) {
    if (!Object.prototype.hasOwnProperty.call(value, key)) add('is required', at(key));
  }
  const properties = schema.properties || {};
  for (const [key, item] of Object.entries(value)) {
    if (Object.prototype.hasOwnProperty.call(properties, key)) {
      check(properties[key], item, at(key), errors, root);
    } else if (schema.additionalProperties === false) {
      add('is not a known field', at(key));
    } else if (isObject(schema.additionalProperties)) {
      check(schema.additionalProperties, item, at(key), errors, root);
    }
  }
  const count = Object.keys(value).length;
  if (typeof schema.minProperties === 'number' && count < schema.minProperties) {
    add(`must have at least ${schema.minProperties} fields`);
  }
  if (typeof schema.maxProperties === 'number' && count > schema.maxProperties) {
    add(`must have at most ${schema.maxProperties} fields`);
  }
}

// The single-valued enums a branch of anyOf/oneOf puts on properties of its objects (a model's
// "name", a distribution's "type"): [{path: [keys], value}]. They say which branch a value means.
function selectors(schema, path = []) {
  const out = [];
  for (const [key, sub] of Object.entries(schema?.properties || {})) {
    if (Array.isArray(sub.enum) && sub.enum.length === 1) out.push({ path: [...path, key], value: sub.enum[0] });
    else if ('const' in (sub || {})) out.push({ path: [...path, key], value: sub.const });
    else out.push(...selectors(sub, [...path, key]));
  }
  return out;
}

function valueAt(value, path) {
  let v = value;
  for (const key of path) {
    if (!isObject(v) || !Object.prototype.hasOwnProperty.call(v, key)) return undefined;
    v = v[key];
  }
  return v;
}

// anyOf (one = false) or oneOf (one = true). When no branch fits, the errors reported are those of
// the branch the value means most (the most of its selectors match), and of those the one it
// misses least; a value that names no branch is told which names there are.
function checkAlternatives(branches, one, value, pointer, errors, root) {
  const results = branches.map((branch) => {
    const own = [];
    check(branch, value, pointer, own, root);
    return own;
  });
  const passing = results.filter((r) => r.length === 0).length;
  if (passing === 1 || (passing > 1 && !one)) return;
  if (passing > 1) {
    errors.push({ pointer, message: 'matches more than one of the alternatives' });
    return;
  }
  const keys = branches.map((branch) => selectors(branch));
  const matches = keys.map((list) => list.filter(({ path, value: wanted }) => same(valueAt(value, path), wanted)).length);
  const most = Math.max(...matches);
  if (most === 0) {
    // The first selector the value gives, with every branch's value for it.
    for (const { path } of keys.flat()) {
      const given = valueAt(value, path);
      if (given === undefined) continue;
      const names = keys.flatMap((list) => list.filter((s) => same(s.path, path)).map((s) => s.value));
      errors.push({ pointer: pointer + path.map((k) => `/${escapePointer(k)}`).join(''), message: enumMessage(names, given) });
      return;
    }
  }
  const candidates = results.map((r, i) => i).filter((i) => matches[i] === most);
  const best = candidates.reduce((a, b) => (results[b].length < results[a].length ? b : a));
  errors.push(...results[best]);
}

// "not": the value must not match. A schema of required fields (or alternatives of them) names
// the fields that must be left out.
function checkNot(schema, value, pointer, errors, root) {
  const own = [];
  check(schema, value, pointer, own, root);
  if (own.length > 0) return;
  const forbidden = (s) => [...(s.required || []), ...(s.anyOf || []).flatMap(forbidden)];
  const present = isObject(value) ? forbidden(schema).filter((k) => Object.prototype.hasOwnProperty.call(value, k)) : [];
  if (present.length === 0) {
    errors.push({ pointer, message: 'is not allowed in this form' });
    return;
  }
  for (const key of present) errors.push({ pointer: `${pointer}/${escapePointer(key)}`, message: 'is not allowed here' });
}

// Every pointer of a value, numbered in the order its fields stand.
function documentOrder(value) {
  const order = new Map();
  const walk = (v, pointer) => {
    order.set(pointer, order.size);
    if (Array.isArray(v)) v.forEach((item, i) => walk(item, `${pointer}/${i}`));
    else if (isObject(v)) for (const [k, item] of Object.entries(v)) walk(item, `${pointer}/${escapePointer(k)}`);
  };
  walk(value, '');
  return order;
}

// The schema of the field at `pointer` (through properties and array items; in alternatives, the
// first that has it), or undefined.
export function schemaAt(schema, pointer) {
  let node = schema;
  for (const part of pointer.split('/').slice(1).map((p) => p.replace(/~1/g, '/').replace(/~0/g, '~'))) {
    node = childSchema(node, part);
    if (node === undefined) return undefined;
  }
  return node;
}

function childSchema(node, key) {
  if (!node || typeof node !== 'object') return undefined;
  if (node.properties && Object.prototype.hasOwnProperty.call(node.properties, key)) return node.properties[key];
  if (node.items && /^\d+$/.test(key)) return Array.isArray(node.items) ? node.items[Number(key)] : node.items;
  for (const branch of [...(node.oneOf || []), ...(node.anyOf || []), ...(node.allOf || [])]) {
    const found = childSchema(branch, key);
    if (found !== undefined) return found;
  }
  return undefined;
}

// The defaults the server's parser gives the absent fields of the object at `pointer` (the
// schema's "default"s): defaultsAt(schema, '/solver') -> {max_iterations: 3000, ...}.
export function defaultsAt(schema, pointer) {
  const out = {};
  for (const [key, child] of Object.entries(schemaAt(schema, pointer)?.properties || {})) {
    if (child && Object.prototype.hasOwnProperty.call(child, 'default')) out[key] = child.default;
  }
  return out;
}

// A number's range as a reader writes it: "[1, 25]", "(0, 1]", ">= 1", or "" when unbounded.
export function rangeText(schema) {
  if (!schema) return '';
  const short = (v) => (v !== 0 && (Math.abs(v) >= 1e5 || Math.abs(v) < 1e-3) ? v.toExponential().replace('e+', 'e') : fmt(v));
  const [low, high] = bounds(schema);
  if (low && high) return `${low.open ? '(' : '['}${short(low.limit)}, ${short(high.limit)}${high.open ? ')' : ']'}`;
  if (low) return `${low.open ? '>' : '>='} ${short(low.limit)}`;
  if (high) return `${high.open ? '<' : '<='} ${short(high.limit)}`;
  return '';
}
