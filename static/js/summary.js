// What tells solves apart in the lists (the job's `summary`, server/api.cc ProblemSummaryJson):
// the label given at submission, Q, R, the sample count K and the terrain range; and the rule
// that only solves of one model are compared.

import { formatNumber } from './dom.js';

const short = (v) => formatNumber(v, 4);

export function weightsText(values) {
  return Array.isArray(values) ? `[${values.map(short).join(', ')}]` : '—';
}

// "uniform [2, 8] deg": the terrain range the solve was designed for, in the problem's unit.
export function terrainRangeText(summary) {
  const t = summary && summary.terrain;
  if (!t) return '—';
  return `${t.distribution} [${short(t.low)}, ${short(t.high)}] ${t.unit}`;
}

export function labelText(summary) {
  return summary && typeof summary.label === 'string' && summary.label !== '' ? summary.label : '';
}

// A selection of solves for the compare view that refuses a solve of another model the moment it
// is ticked. tick(id, model) returns null when accepted, else the reason it was refused.
export class SameModelSelection {
  constructor() {
    this.models = new Map();  // id -> model
  }
  get size() { return this.models.size; }
  has(id) { return this.models.has(id); }
  ids() { return [...this.models.keys()]; }
  tick(id, model) {
    const others = new Set([...this.models].filter(([other]) => other !== id).map(([, m]) => m));
    if (others.size > 0 && !others.has(model)) {
      return `Solve ${id} is a ${model} solve and the ticked ones are ${[...others].join(', ')}: compare solves of one model.`;
    }
    this.models.set(id, model);
    return null;
  }
  untick(id) { this.models.delete(id); }
}
