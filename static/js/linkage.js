// Stick figures of any planar link model, drawn from the model's own geometry: the `drawing` of
// the phase data (HybridModel::DrawingJson, {"type": "links"}), which the compass gait and every
// robot described by the user have.
//
// Geometry (models/planar_robot.h): each link's angle theta is clockwise from vertical,
// coordinate_sign q[coordinate] + angle_offset, plus its parent's when the angles are relative; a
// point (along, across) of a link sits at joint + along (sin theta, cos theta) +
// across (cos theta, -sin theta); the root's joint is the tree's origin and every other joint a
// point of its parent. During a step the stance foot is pinned at its foothold; at an impact the
// swing foot's touchdown is the next foothold. The ground of a step is the slope through its
// foothold (terrain `slope`, descending in +x) or flat at the foothold's height with the next step's
// edge halfway to the next foothold (terrain `height`, the paper's stairs).

import { COLORS } from './charts.js';
import { formatNumber } from './dom.js';
import { drawGround, stateAt } from './animation.js';

const last = (a) => a[a.length - 1];
const add = (p, q) => [p[0] + q[0], p[1] + q[1]];
const sub = (p, q) => [p[0] - q[0], p[1] - q[1]];

// Each link's joint position and angle at coordinates q (links come parents first).
export function linkFrames(drawing, q) {
  const frames = [];
  for (const link of drawing.links) {
    const own = (link.coordinate_sign ?? 1) * q[link.coordinate] + (link.angle_offset ?? 0);
    if (link.parent === null || link.parent === undefined) {
      frames.push({ joint: [0, 0], theta: own });
    } else {
      const parent = frames[link.parent];
      frames.push({ joint: linkPoint(parent, link.joint), theta: drawing.angles === 'relative' ? parent.theta + own : own });
    }
  }
  return frames;
}

// A point given in a link's frame, in the tree's frame.
export function linkPoint(frame, [along, across]) {
  const s = Math.sin(frame.theta), c = Math.cos(frame.theta);
  return [frame.joint[0] + along * s + across * c, frame.joint[1] + along * c - across * s];
}

// The figure at coordinates q with the stance foot at `foot`: segments (by link), masses, named
// points, joints, and both feet.
export function linkPose(drawing, q, foot = [0, 0]) {
  const frames = linkFrames(drawing, q);
  const at = ([link, local]) => linkPoint(frames[link], local);
  const shift = sub(foot, at(drawing.stance_foot));
  const place = (p) => add(p, shift);
  const segments = [], masses = [], points = {};
  drawing.links.forEach((link, k) => {
    for (const [a, b] of link.segments) segments.push({ link: k, from: place(linkPoint(frames[k], a)), to: place(linkPoint(frames[k], b)) });
    for (const m of link.masses) masses.push(place(linkPoint(frames[k], m)));
    for (const [name, p] of Object.entries(link.points || {})) points[name] = place(linkPoint(frames[k], p));
  });
  return {
    segments, masses, points,
    joints: frames.map((f) => place(f.joint)),
    stance: place(at(drawing.stance_foot)),
    swing: place(at(drawing.swing_foot)),
  };
}

// Which leg each link belongs to: the links from a foot up to (not including) the first link both
// feet hang from are that foot's leg; the rest is the body. (The compass gait's stance leg is the
// root itself and carries the stance foot: it is the stance leg.)
export function linkRoles(drawing) {
  const chain = (k) => {
    const out = [];
    for (let i = k; i !== null && i !== undefined; i = drawing.links[i].parent) out.push(i);
    return out;
  };
  const stance = chain(drawing.stance_foot[0]), swing = chain(drawing.swing_foot[0]);
  const common = stance.find((k) => swing.includes(k));
  const roles = drawing.links.map(() => 'body');
  for (const k of stance) {
    if (k === common && k !== drawing.stance_foot[0]) break;
    roles[k] = 'stance';
    if (k === common) break;
  }
  for (const k of swing) {
    if (k === common) break;
    roles[k] = 'swing';
  }
  return roles;
}

// The steps of a walker (a simulation's recorded walker, or the nominal tape repeated) with their
// footholds; a pure function of the API's data (tested). terrain: {parameter, unit} of the steps'
// values.
export function linkGeometry(walker, drawing, terrain) {
  const n = drawing.links.length;
  const slope = terrain.parameter === 'slope';
  const toSi = terrain.unit === 'deg' ? Math.PI / 180 : 1;
  const steps = [];
  let foot = [0, 0], start = 0;
  walker.trajectory.forEach((step, k) => {
    const duration = last(step.t) - step.t[0];
    const entry = { terrain: step.terrain, value: step.terrain * toSi, foot: [...foot], start, duration, t: step.t, x: step.x, impact: k < walker.steps };
    if (entry.impact) {
      const q = last(step.x).slice(0, n);
      const pose = linkPose(drawing, q, foot);
      foot = [...pose.swing];
      entry.nextFoot = [...foot];
    }
    steps.push(entry);
    start += duration;
  });
  // The figure's size (its extent at the start), for the view's scale.
  const first = linkPose(drawing, walker.trajectory[0].x[0].slice(0, n));
  const all = [...first.joints, ...Object.values(first.points), ...first.segments.flatMap((s) => [s.from, s.to])];
  const extent = (i) => Math.max(...all.map((p) => p[i])) - Math.min(...all.map((p) => p[i]));
  const size = Math.max(extent(0), extent(1), 1e-3);
  return { steps, duration: start, drawing, roles: linkRoles(drawing), slope, size, n };
}

export function linkPoseAt(geometry, time) {
  const { steps } = geometry;
  let k = steps.length - 1;
  for (let i = 0; i < steps.length; ++i) {
    if (time < steps[i].start + steps[i].duration) { k = i; break; }
  }
  const step = steps[k];
  const x = stateAt(step, Math.max(0, time - step.start));
  return { step: k, state: x, ...linkPose(geometry.drawing, x.slice(0, geometry.n), step.foot) };
}

// The ground as a polyline: slopes through the footholds, or flat steps with their edges halfway
// between footholds (the last one ahead of the figure when it fell before touching down).
export function linkGround(geometry, pose) {
  const { steps, size } = geometry;
  const first = steps[0], end = last(steps);
  if (geometry.slope) {
    const g0 = first.value;
    const points = [[first.foot[0] - 3 * size * Math.cos(g0), first.foot[1] + 3 * size * Math.sin(g0)]];
    for (const s of steps) points.push(s.foot);
    if (end.nextFoot) points.push(end.nextFoot);
    const from = last(points);
    points.push([from[0] + 4 * size * Math.cos(end.value), from[1] - 4 * size * Math.sin(end.value)]);
    return points;
  }
  const points = [[first.foot[0] - 3 * size, first.foot[1]]];
  for (const s of steps) {
    const edge = s.nextFoot ? (s.foot[0] + s.nextFoot[0]) / 2 : Math.max(s.foot[0], pose.swing[0]) + 0.25 * size;
    const next = s.nextFoot ? s.nextFoot[1] : s.foot[1] + s.value;
    points.push([edge, s.foot[1]], [edge, next]);
  }
  const tail = last(points);
  points.push([tail[0] + 4 * size, tail[1]]);
  return points;
}

const ROLE_COLORS = { stance: COLORS.blue, swing: COLORS.vermillion, body: COLORS.black };

// One frame: the ground (each step's terrain labelled), the footholds, the links coloured by leg,
// their masses and joints, centred on the figure.
export function drawLinks(ctx, geometry, pose, { width, height, unit }) {
  const { size } = geometry;
  const scale = Math.min(width / (4 * size), height / (2.1 * size));
  const drawn = [...pose.joints, ...pose.segments.flatMap((s) => [s.from, s.to])];
  const cx = drawn.reduce((a, p) => a + p[0], 0) / drawn.length;
  const cy = drawn.reduce((a, p) => a + p[1], 0) / drawn.length - 0.15 * size;
  const X = (x) => width / 2 + (x - cx) * scale;
  const Y = (y) => height / 2 - (y - cy) * scale;
  const marks = geometry.steps.map((s) => {
    const a = s.foot, b = s.nextFoot || add(a, [0.4 * size, geometry.slope ? -0.4 * size * Math.tan(s.value) : 0]);
    return { text: linkTerrainText(s, unit, geometry.slope), at: [X((a[0] + b[0]) / 2), Y(Math.min(a[1], b[1]))], foot: [X(a[0]), Y(a[1])] };
  });
  drawGround(ctx, linkGround(geometry, pose).map(([x, y]) => [X(x), Y(y)]), marks, height);
  ctx.lineCap = 'round';
  for (const s of pose.segments) {
    ctx.beginPath();
    ctx.moveTo(X(s.from[0]), Y(s.from[1]));
    ctx.lineTo(X(s.to[0]), Y(s.to[1]));
    ctx.strokeStyle = ROLE_COLORS[geometry.roles[s.link]];
    ctx.lineWidth = 5;
    ctx.stroke();
  }
  const dot = (p, r, color) => {
    ctx.beginPath();
    ctx.arc(X(p[0]), Y(p[1]), r, 0, 2 * Math.PI);
    ctx.fillStyle = color;
    ctx.fill();
  };
  for (const j of pose.joints) dot(j, 4, COLORS.grey);
  for (const m of pose.masses) dot(m, 6, COLORS.black);
}

export function linkTerrainText(step, unit, slope) {
  if (slope) return `${formatNumber(step.terrain, 3)}${unit === 'deg' ? '°' : ' rad'}`;
  return `${step.terrain < 0 ? '-' : '+'}${Math.abs(step.terrain).toFixed(3)} ${unit}`;
}
