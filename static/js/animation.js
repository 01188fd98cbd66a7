// An animation of a recorded rollout: the compass gait stepping over the random slopes of a
// simulation, or the SLIP runner over its random ground heights (runner.js), with play/pause,
// speed, a time scrubber and PNG export.
//
// Geometry (Drake's compass gait convention, angles clockwise from vertical): the stance foot is
// at the origin of each step, the hip at l (sin stance, cos stance), the swing foot at
// hip - l (sin swing, cos swing); the leg masses sit b from the hip. Each step's ground is the line
// through its stance foot that descends at the step's slope gamma in +x, so the footholds form a
// polyline whose k-th segment has slope gamma_k.

import { api, listAll } from './api.js';
import { COLORS, downloadUrl } from './charts.js';
import { clear, el, formatNumber } from './dom.js';
import { drawRunner, heightText, runnerGeometry, runnerPoseAt } from './runner.js';
import { fallReasonText } from './figures.js';

const SPEEDS = [0.1, 0.25, 0.5, 1, 2];

// The walker's steps with their footholds; a pure function of the API's data (tested).
export function walkerGeometry(walker, parameters, terrainUnit) {
  const l = parameters.length_leg ?? 1;
  const toRad = terrainUnit === 'deg' ? Math.PI / 180 : 1;
  const steps = [];
  let foot = [0, 0];
  let start = 0;
  walker.trajectory.forEach((step, k) => {
    const duration = step.t[step.t.length - 1] - step.t[0];
    const entry = { terrain: step.terrain, gamma: step.terrain * toRad, foot: [...foot], start, duration, t: step.t, x: step.x, impact: k < walker.steps };
    steps.push(entry);
    start += duration;
    if (entry.impact) {
      const xe = step.x[step.x.length - 1];
      foot = [foot[0] + l * (Math.sin(xe[0]) - Math.sin(xe[1])), foot[1] + l * (Math.cos(xe[0]) - Math.cos(xe[1]))];
      entry.nextFoot = [...foot];
    }
  });
  return { steps, duration: start, l, b: parameters.center_of_mass_leg ?? l / 2 };
}

// The state at time tau of a step (linear between the recorded samples).
export function stateAt(step, tau) {
  const t = step.t, x = step.x;
  const target = t[0] + tau;
  if (target <= t[0]) return x[0];
  if (target >= t[t.length - 1]) return x[x.length - 1];
  let lo = 0, hi = t.length - 1;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (t[mid] <= target) lo = mid; else hi = mid;
  }
  const a = (target - t[lo]) / (t[hi] - t[lo]);
  return x[lo].map((v, i) => v + a * (x[hi][i] - v));
}

export function poseAt(geometry, time) {
  const { steps, l, b } = geometry;
  let k = steps.length - 1;
  for (let i = 0; i < steps.length; ++i) {
    if (time < steps[i].start + steps[i].duration) { k = i; break; }
  }
  const step = steps[k];
  const x = stateAt(step, Math.max(0, time - step.start));
  const [st, sw] = x;
  const stance = step.foot;
  const hip = [stance[0] + l * Math.sin(st), stance[1] + l * Math.cos(st)];
  const swing = [hip[0] - l * Math.sin(sw), hip[1] - l * Math.cos(sw)];
  const stanceMass = [hip[0] - b * Math.sin(st), hip[1] - b * Math.cos(st)];
  const swingMass = [hip[0] - b * Math.sin(sw), hip[1] - b * Math.cos(sw)];
  return { step: k, state: x, stance, hip, swing, stanceMass, swingMass };
}

function groundPolyline(geometry) {
  const { steps } = geometry;
  if (steps.length === 0) return [];
  const g0 = steps[0].gamma;
  const points = [[steps[0].foot[0] - 3 * Math.cos(g0), steps[0].foot[1] + 3 * Math.sin(g0)]];
  for (const s of steps) points.push(s.foot);
  const last = steps[steps.length - 1];
  if (last.nextFoot) points.push(last.nextFoot);
  const from = points[points.length - 1];
  points.push([from[0] + 4 * Math.cos(last.gamma), from[1] - 4 * Math.sin(last.gamma)]);
  return points;
}

// One frame of the compass gait: the slopes, footholds, legs and masses, centred on the hip.
function drawWalker(ctx, geometry, pose, { width: cssWidth, height: cssHeight, unit: terrainUnit }) {
  const scale = Math.min(cssWidth / 4.0, cssHeight / 2.1);
  const cx = pose.hip[0], cy = pose.hip[1] - 0.35 * geometry.l;
  const X = (x) => cssWidth / 2 + (x - cx) * scale;
  const Y = (y) => cssHeight / 2 - (y - cy) * scale;
  // Ground.
  const ground = groundPolyline(geometry);
  ctx.beginPath();
  ground.forEach(([x, y], i) => (i ? ctx.lineTo(X(x), Y(y)) : ctx.moveTo(X(x), Y(y))));
  ctx.lineTo(X(ground[ground.length - 1][0]), cssHeight + 10);
  ctx.lineTo(X(ground[0][0]), cssHeight + 10);
  ctx.closePath();
  ctx.fillStyle = '#ece4d8';
  ctx.fill();
  ctx.beginPath();
  ground.forEach(([x, y], i) => (i ? ctx.lineTo(X(x), Y(y)) : ctx.moveTo(X(x), Y(y))));
  ctx.strokeStyle = '#6b5b4b';
  ctx.lineWidth = 2;
  ctx.stroke();
  // Slope labels and footholds.
  ctx.font = '12px system-ui, sans-serif';
  ctx.fillStyle = '#4a3f35';
  ctx.textAlign = 'center';
  const unit = terrainUnit === 'deg' ? '°' : ' rad';
  geometry.steps.forEach((s) => {
    const a = s.foot, bEnd = s.nextFoot || [a[0] + 0.4 * Math.cos(s.gamma), a[1] - 0.4 * Math.sin(s.gamma)];
    ctx.fillText(`${formatNumber(s.terrain, 3)}${unit}`, X((a[0] + bEnd[0]) / 2), Y((a[1] + bEnd[1]) / 2) + 18);
    ctx.fillRect(X(a[0]) - 1, Y(a[1]) - 4, 2, 8);
  });
  // Legs and masses.
  const line = (p, q, color, width) => {
    ctx.beginPath();
    ctx.moveTo(X(p[0]), Y(p[1]));
    ctx.lineTo(X(q[0]), Y(q[1]));
    ctx.strokeStyle = color;
    ctx.lineWidth = width;
    ctx.lineCap = 'round';
    ctx.stroke();
  };
  const dot = (p, r, color) => {
    ctx.beginPath();
    ctx.arc(X(p[0]), Y(p[1]), r, 0, 2 * Math.PI);
    ctx.fillStyle = color;
    ctx.fill();
  };
  line(pose.stance, pose.hip, COLORS.blue, 5);
  line(pose.hip, pose.swing, COLORS.vermillion, 5);
  dot(pose.stanceMass, 6, COLORS.blue);
  dot(pose.swingMass, 6, COLORS.vermillion);
  dot(pose.hip, 10, COLORS.black);
}

// What the animation needs of a model: its geometry from a recorded walker, the pose at a time,
// one frame, the heads-up words, and what the test reads of each step.
const SCENES = {
  compass_gait: {
    title: 'Walker on the rollout\'s terrain',
    who: 'walker',
    geometry: (walker, result, unit) => walkerGeometry(walker, result.model.parameters, unit),
    pose: poseAt,
    draw: drawWalker,
    terrainText: (step, unit) => `slope ${formatNumber(step.terrain, 4)}${unit === 'deg' ? '°' : ' rad'}`,
    stepInfo: (s) => ({ terrain: s.terrain, foot: s.foot, impact: s.impact, duration: s.duration }),
  },
  slip: {
    title: 'Runner on the rollout\'s ground heights',
    who: 'runner',
    geometry: (walker, result) => runnerGeometry(walker, result),
    pose: runnerPoseAt,
    draw: drawRunner,
    terrainText: (step, unit, pose) => `${pose.phase} · ground ${heightText(step.terrain)} ${unit}`,
    stepInfo: (s) => ({ terrain: s.terrain, foot: s.foot, nextFoot: s.nextFoot || null, angle: s.angle, impact: s.impact, flight: s.flight, stance: s.stance, liftoff: s.liftoff || null, duration: s.duration }),
  },
};

export function mountAnimation(panel, { id, result, shared }) {
  const scene = SCENES[result.model.name];
  if (!scene) {
    panel.append(el('section', { class: 'card' }, el('p', { id: 'anim-unavailable', text: `The animation is available for the compass gait and the SLIP runner, not for ${result.model.name}.` })));
    return () => {};
  }
  const canvas = el('canvas', { id: 'walker-canvas', role: 'img', 'aria-label': `Animation of the ${scene.who} on the rollout's terrain` });
  const box = el('div', { class: 'anim-box' }, canvas);
  const playButton = el('button', { type: 'button', id: 'anim-play', 'aria-pressed': 'false', text: 'Play' });
  const restartButton = el('button', { type: 'button', class: 'secondary', id: 'anim-restart', text: 'Restart' });
  const speedSelect = el('select', { id: 'anim-speed' }, SPEEDS.map((s) => el('option', { value: String(s), text: `${s}×` })));
  speedSelect.value = '0.5';
  const walkerSelect = el('select', { id: 'anim-walker' });
  const scrubber = el('input', { type: 'range', id: 'anim-time', min: '0', max: '1000', step: '1', value: '0', 'aria-label': 'Animation time' });
  const pngButton = el('button', { type: 'button', class: 'secondary small', id: 'anim-png', text: 'PNG', 'aria-label': 'Export the animation frame as PNG' });
  const info = el('p', { class: 'hint', id: 'anim-info', role: 'status' });
  const empty = el('p', { class: 'hint', id: 'anim-empty' });
  const controls = el('div', { class: 'toolbar anim-controls' },
    playButton, restartButton,
    el('label', { for: 'anim-speed', class: 'toolbar-label', text: 'Speed' }), speedSelect,
    el('label', { for: 'anim-walker', class: 'toolbar-label', text: scene.who === 'walker' ? 'Walker' : 'Runner' }), walkerSelect,
    el('label', { for: 'anim-time', class: 'toolbar-label', text: 'Time' }), scrubber);
  const card = el('section', { class: 'card chart-card', dataset: { figure: 'animation' } },
    el('div', { class: 'card-head' }, el('h3', { text: scene.title }), pngButton),
    empty, controls, box, info);
  panel.append(card);

  let geometry = null, walkerIndex = 0, time = 0, playing = false, raf = 0, lastTs = null;
  let sim = null, simId = null;

  const state = {
    get simulationId() { return simId; },
    get walker() { return walkerIndex; },
    get time() { return time; },
    get duration() { return geometry ? geometry.duration : 0; },
    get playing() { return playing; },
    get speed() { return Number(speedSelect.value); },
    get steps() { return geometry ? geometry.steps.map(scene.stepInfo) : []; },
    get pose() { return geometry ? scene.pose(geometry, time) : null; },
    frames: 0,
  };
  window.rlcAnimation = state;

  function setPlaying(on) {
    playing = on && Boolean(geometry);
    playButton.textContent = playing ? 'Pause' : 'Play';
    playButton.setAttribute('aria-pressed', String(playing));
    cancelAnimationFrame(raf);
    lastTs = null;
    if (playing) {
      if (time >= geometry.duration) time = 0;
      raf = requestAnimationFrame(frame);
    }
  }

  function frame(ts) {
    if (!playing) return;
    if (lastTs !== null) time = Math.min(geometry.duration, time + ((ts - lastTs) / 1000) * Number(speedSelect.value));
    lastTs = ts;
    draw();
    if (time >= geometry.duration) {
      setPlaying(false);
      return;
    }
    raf = requestAnimationFrame(frame);
  }

  function load() {
    sim = shared.simulationResult;
    simId = shared.simulation ? shared.simulation.id : null;
    clear(walkerSelect);
    const recorded = sim ? sim.walkers.map((w, i) => ({ w, i })).filter(({ w }) => w.trajectory.length > 0) : [];
    for (const { w, i } of recorded) {
      walkerSelect.append(el('option', { value: String(i), text: `${i + 1} (${w.survived ? 'survived' : `fell after ${w.steps}`})` }));
    }
    controls.hidden = recorded.length === 0;
    box.hidden = recorded.length === 0;
    if (!sim) {
      empty.textContent = 'No simulation of this solve yet: run one in the Rollouts tab (with recorded walkers).';
      geometry = null;
    } else if (recorded.length === 0) {
      empty.textContent = `Simulation ${simId} recorded no trajectories; run one with "Record walkers" > 0.`;
      geometry = null;
    } else {
      empty.textContent = `Simulation ${simId}: ${recorded.length} recorded walker${recorded.length === 1 ? '' : 's'}.`;
      selectWalker(recorded[0].i);
    }
    setPlaying(false);
    draw();
  }

  function selectWalker(i) {
    walkerIndex = i;
    walkerSelect.value = String(i);
    geometry = scene.geometry(sim.walkers[i], result, sim.terrain_unit);
    time = 0;
    draw();
  }

  function draw() {
    const cssWidth = box.clientWidth || 800;
    const cssHeight = Math.max(260, Math.min(520, Math.round(cssWidth * 0.45)));
    const dpr = window.devicePixelRatio || 1;
    if (canvas.width !== Math.round(cssWidth * dpr) || canvas.height !== Math.round(cssHeight * dpr)) {
      canvas.width = Math.round(cssWidth * dpr);
      canvas.height = Math.round(cssHeight * dpr);
      canvas.style.height = `${cssHeight}px`;
    }
    const ctx = canvas.getContext('2d');
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.fillStyle = '#ffffff';
    ctx.fillRect(0, 0, cssWidth, cssHeight);
    if (!geometry) return;
    state.frames += 1;
    const pose = scene.pose(geometry, time);
    scene.draw(ctx, geometry, pose, { width: cssWidth, height: cssHeight, unit: sim.terrain_unit });
    // Heads-up text.
    const step = geometry.steps[pose.step];
    const walker = sim.walkers[walkerIndex];
    const atEnd = time >= geometry.duration - 1e-9;
    let text = `${scene.who} ${walkerIndex + 1} · step ${pose.step + 1} of ${geometry.steps.length} recorded · ${scene.terrainText(step, sim.terrain_unit, pose)} · t = ${time.toFixed(3)} s`;
    if (atEnd) text += walker.survived || step.impact ? ' · end of the recorded steps' : ` · fell: ${fallReasonText(result.model.name, walker.fall_reason)}`;
    ctx.textAlign = 'left';
    ctx.font = '14px system-ui, sans-serif';
    ctx.fillStyle = COLORS.black;
    ctx.fillText(text, 12, 22);
    info.textContent = text;
    scrubber.value = String(Math.round((1000 * time) / Math.max(geometry.duration, 1e-9)));
  }

  playButton.addEventListener('click', () => setPlaying(!playing));
  restartButton.addEventListener('click', () => { time = 0; draw(); setPlaying(true); });
  walkerSelect.addEventListener('change', () => { setPlaying(false); selectWalker(Number(walkerSelect.value)); });
  scrubber.addEventListener('input', () => {
    if (!geometry) return;
    setPlaying(false);
    time = (Number(scrubber.value) / 1000) * geometry.duration;
    draw();
  });
  pngButton.addEventListener('click', () => downloadUrl(canvas.toDataURL('image/png'), `rlc-${id}-walker.png`));
  const observer = new ResizeObserver(() => draw());
  observer.observe(box);
  shared.listeners.push(load);

  if (shared.simulationResult) {
    load();
  } else {
    load();
    // Load the newest earlier simulation of this solve, if any.
    // The server applies solve_id after cutting the page, so follow the cursors.
    listAll(api.listSimulations, { solve_id: id, state: 'succeeded', limit: 100 }).then(async (items) => {
      if (items.length === 0 || shared.simulationResult) return;
      const job = items[0];
      shared.simulation = job;
      shared.simulationResult = await api.simulationResult(job.id);
      for (const listener of shared.listeners) listener();
    }).catch((e) => { empty.textContent = `Cannot load the simulations: ${e.message}`; });
  }

  return () => {
    setPlaying(false);
    observer.disconnect();
    shared.listeners.splice(shared.listeners.indexOf(load), 1);
    if (window.rlcAnimation === state) delete window.rlcAnimation;
  };
}
