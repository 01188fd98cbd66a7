// The SLIP runner for the animation: a point mass on a spring leg over piecewise-flat ground.
//
// What a rollout records of a SLIP step is its flight only (state [x, y, xdot, ydot], x measured
// from the foot that just left the ground, y absolute), ending at the touchdown on the step's
// ground height h. The touchdown angle of attack follows from the data: the foot is at rest length
// below the mass on the ground, cos(alpha) = (y - h) / l0, and it lands l0 sin(alpha) ahead. The
// stance is not recorded (it is the model's reset), so the animation integrates it here from the
// touchdown state: the spring-mass dynamics about the fixed foot until the leg is back at rest
// length. Its lift-off agrees with the next recorded flight's start (the browser test checks it),
// which is what makes the drawn stance more than a guess.

import { COLORS } from './charts.js';
import { formatNumber } from './dom.js';
import { drawGround, stateAt } from './animation.js';

const last = (a) => a[a.length - 1];

// Ground heights to the millimetre, signed ("+0.012", "-0.031").
export function heightText(h) {
  return `${h < 0 ? '-' : '+'}${Math.abs(h).toFixed(3)}`;
}

// The stance from a touchdown: position r (mass minus foot) and velocity v, with RK4 steps of dt.
// Returns samples {t, r} (every few steps, for drawing) and the lift-off {t, r, v}, or null when
// the leg does not extend back to rest length within a second (the runner falls).
export function integrateStance(r0, v0, { mass, rest_length: l, stiffness, gravity }, dt = 2e-4) {
  const rate = ([x, y, vx, vy]) => {
    const len = Math.hypot(x, y), f = (stiffness / mass) * (l - len) / len;
    return [vx, vy, f * x, f * y - gravity];
  };
  const add = (a, b, h) => a.map((v, i) => v + h * b[i]);
  let z = [...r0, ...v0], t = 0;
  const samples = [{ t: 0, r: [...r0] }];
  for (let n = 1; n * dt <= 1; ++n) {
    const k1 = rate(z), k2 = rate(add(z, k1, dt / 2)), k3 = rate(add(z, k2, dt / 2)), k4 = rate(add(z, k3, dt));
    const next = z.map((v, i) => v + (dt / 6) * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]));
    const before = Math.hypot(z[0], z[1]) - l, after = Math.hypot(next[0], next[1]) - l;
    if (n > 1 && before < 0 && after >= 0) {
      // Lift-off between the two steps: interpolate to where the leg is at rest length.
      const a = before / (before - after);
      const at = z.map((v, i) => v + a * (next[i] - v));
      const liftoff = { t: t + a * dt, r: [at[0], at[1]], v: [at[2], at[3]] };
      samples.push({ t: liftoff.t, r: liftoff.r });
      return { samples, liftoff };
    }
    if (next[1] <= 0) return null;  // the mass reached the foot's height
    z = next;
    t += dt;
    if (n % 10 === 0) samples.push({ t, r: [z[0], z[1]] });
  }
  return null;
}

// The runner's steps with their footholds and stances; a pure function of the API's data (tested).
export function runnerGeometry(walker, result) {
  const p = result.model.parameters;
  const l = p.rest_length ?? 1;
  // Where the recorded ending has no touchdown (a fall), the leg is drawn at the nominal law's angle.
  const fallbackAngle = result.tape.u[result.nominal.pre_impact_knot][0];
  const steps = [];
  let foot = [0, result.terrain.nominal];  // the first flight leaves the nominal ground
  let start = 0;
  walker.trajectory.forEach((step, k) => {
    const xe = last(step.x);
    const h = step.terrain;  // m, the SLIP's only terrain unit
    const entry = {
      terrain: step.terrain, height: h, foot: [...foot], start, flight: last(step.t) - step.t[0], stance: 0,
      t: step.t, x: step.x, impact: k < walker.steps, angle: fallbackAngle,
    };
    if (entry.impact) {
      entry.angle = Math.acos(Math.max(-1, Math.min(1, (xe[1] - h) / l)));
      entry.nextFoot = [foot[0] + xe[0] + l * Math.sin(entry.angle), h];
      foot = [...entry.nextFoot];
      const stance = integrateStance([-l * Math.sin(entry.angle), l * Math.cos(entry.angle)], [xe[2], xe[3]], p);
      if (stance) {
        entry.stance = stance.liftoff.t;
        entry.stanceSamples = stance.samples;
        entry.liftoff = stance.liftoff;
      }
    }
    entry.duration = entry.flight + entry.stance;
    steps.push(entry);
    start += entry.duration;
  });
  return { steps, duration: start, l, apex: p.apex_height, nominal: result.terrain.nominal };
}

// The pose at a time: the mass, the leg's end and whether it is in flight or stance.
export function runnerPoseAt(geometry, time) {
  const { steps, l } = geometry;
  let k = steps.length - 1;
  for (let i = 0; i < steps.length; ++i) {
    if (time < steps[i].start + steps[i].duration) { k = i; break; }
  }
  const step = steps[k];
  const tau = Math.max(0, time - step.start);
  if (tau <= step.flight || step.stance === 0) {
    const x = stateAt(step, Math.min(tau, step.flight));
    const mass = [step.foot[0] + x[0], x[1]];
    const toe = [mass[0] + l * Math.sin(step.angle), mass[1] - l * Math.cos(step.angle)];
    return { step: k, phase: 'flight', state: x, mass, toe, angle: step.angle, lastFoot: step.foot };
  }
  // Stance: the integrated samples about the fixed foot, linear between them.
  const samples = step.stanceSamples, s = Math.min(tau - step.flight, step.stance);
  let i = 1;
  while (i < samples.length - 1 && samples[i].t < s) ++i;
  const a = (s - samples[i - 1].t) / Math.max(samples[i].t - samples[i - 1].t, 1e-12);
  const r = samples[i - 1].r.map((v, j) => v + Math.max(0, Math.min(1, a)) * (samples[i].r[j] - v));
  const mass = [step.nextFoot[0] + r[0], step.nextFoot[1] + r[1]];
  return { step: k, phase: 'stance (integrated by the viewer)', state: null, mass, toe: [...step.nextFoot], angle: null, lastFoot: step.foot };
}

// Footholds with their ground heights; the ground changes height halfway between footholds.
function groundSteps(geometry, pose) {
  const holds = [[geometry.steps[0].foot[0], geometry.nominal]];
  for (const s of geometry.steps) {
    if (s.nextFoot) holds.push([s.nextFoot[0], s.height]);
  }
  const end = last(geometry.steps);
  if (!end.impact) holds.push([Math.max(last(holds)[0], pose.mass[0]) + 0.5, end.height]);
  const segments = [];
  holds.forEach(([x, h], i) => {
    const lo = i === 0 ? x - 4 : (holds[i - 1][0] + x) / 2;
    const hi = i === holds.length - 1 ? x + 4 : (x + holds[i + 1][0]) / 2;
    segments.push({ lo, hi, h, foot: x });
  });
  return segments;
}

// A zigzag spring from p to q (canvas coordinates).
function spring(ctx, p, q, coils = 7) {
  const dx = q[0] - p[0], dy = q[1] - p[1], len = Math.hypot(dx, dy) || 1;
  const nx = -dy / len, ny = dx / len, width = 6;
  ctx.beginPath();
  ctx.moveTo(p[0], p[1]);
  const a = 0.2, b = 0.8;  // the coils' part of the leg
  ctx.lineTo(p[0] + a * dx, p[1] + a * dy);
  for (let i = 1; i <= 2 * coils; ++i) {
    const f = a + ((b - a) * (i - 0.5)) / (2 * coils), side = i % 2 ? 1 : -1;
    ctx.lineTo(p[0] + f * dx + side * width * nx, p[1] + f * dy + side * width * ny);
  }
  ctx.lineTo(p[0] + b * dx, p[1] + b * dy);
  ctx.lineTo(q[0], q[1]);
  ctx.stroke();
}

// One frame: ground heights (labelled), footholds, the nominal apex, the leg and the mass.
export function drawRunner(ctx, geometry, pose, { width, height, unit }) {
  const scale = Math.min(width / 4.5, height / 1.7);
  const cx = pose.mass[0], cy = 0.45 * geometry.l;
  const X = (x) => width / 2 + (x - cx) * scale;
  const Y = (y) => height * 0.55 - (y - cy) * scale;
  const segments = groundSteps(geometry, pose);
  const marks = segments.map((g) => ({
    text: `${heightText(g.h)} ${unit}`,
    at: [X((Math.max(g.lo, g.foot - 1) + Math.min(g.hi, g.foot + 1)) / 2), Y(g.h)],
    foot: [X(g.foot), Y(g.h)],
  }));
  drawGround(ctx, segments.flatMap((g) => [[X(g.lo), Y(g.h)], [X(g.hi), Y(g.h)]]), marks, height);
  // The nominal apex height, against which the flights' apexes can be judged.
  if (Number.isFinite(geometry.apex)) {
    const ya = Y(geometry.nominal + geometry.apex);
    ctx.save();
    ctx.setLineDash([5, 5]);
    ctx.strokeStyle = COLORS.grey;
    ctx.lineWidth = 1;
    ctx.beginPath();
    ctx.moveTo(0, ya);
    ctx.lineTo(width, ya);
    ctx.stroke();
    ctx.restore();
    ctx.fillStyle = COLORS.grey;
    ctx.textAlign = 'right';
    ctx.fillText(`nominal apex ${formatNumber(geometry.apex, 3)} m`, width - 10, ya - 6);
  }
  const m = [X(pose.mass[0]), Y(pose.mass[1])], toe = [X(pose.toe[0]), Y(pose.toe[1])];
  ctx.strokeStyle = pose.phase === 'flight' ? COLORS.blue : COLORS.vermillion;
  ctx.lineWidth = 2.5;
  ctx.lineJoin = 'round';
  spring(ctx, m, toe);
  ctx.beginPath();
  ctx.arc(m[0], m[1], 13, 0, 2 * Math.PI);
  ctx.fillStyle = COLORS.black;
  ctx.fill();
  if (pose.angle !== null) {
    ctx.fillStyle = COLORS.blue;
    ctx.textAlign = 'left';
    ctx.fillText(`angle of attack ${formatNumber((pose.angle * 180) / Math.PI, 4)}°`, m[0] + 18, m[1] - 12);
  }
}
