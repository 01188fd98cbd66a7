// An animation of a walker: any link model (the compass gait, a robot described by the user)
// drawn as a stick figure from the model's own geometry (linkage.js), or the SLIP runner
// (runner.js), stepping over a simulation's random terrain or along the nominal tape repeated on
// the nominal terrain, with play/pause, speed, a time scrubber and PNG export. What to draw comes
// from the phase data's `drawing` (HybridModel::DrawingJson).

import { api, listAll } from './api.js';
import { COLORS, downloadUrl } from './charts.js';
import { clear, el } from './dom.js';
import { fallReasonText } from './figures.js';
import { drawLinks, linkGeometry, linkPoseAt, linkTerrainText } from './linkage.js';
import { drawRunner, heightText, runnerGeometry, runnerPoseAt } from './runner.js';

const SPEEDS = [0.1, 0.25, 0.5, 1, 2];

// The ground under a figure, as both figures draw it (canvas coordinates): the polyline `surface`
// filled down to below the canvas's `bottom`, and each step's mark, its `text` under `at` and a
// tick at its `foot`.
export function drawGround(ctx, surface, marks, bottom) {
  const trace = () => surface.forEach(([x, y], i) => (i ? ctx.lineTo(x, y) : ctx.moveTo(x, y)));
  ctx.beginPath();
  trace();
  ctx.lineTo(surface[surface.length - 1][0], bottom + 10);
  ctx.lineTo(surface[0][0], bottom + 10);
  ctx.closePath();
  ctx.fillStyle = '#ece4d8';
  ctx.fill();
  ctx.beginPath();
  trace();
  ctx.strokeStyle = '#6b5b4b';
  ctx.lineWidth = 2;
  ctx.stroke();
  ctx.font = '12px system-ui, sans-serif';
  ctx.fillStyle = '#4a3f35';
  ctx.textAlign = 'center';
  for (const { text, at, foot } of marks) {
    ctx.fillText(text, at[0], at[1] + 18);
    ctx.fillRect(foot[0] - 1, foot[1] - 4, 2, 8);
  }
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

// What the animation needs of a model, by the kind of its drawing (the phase data's drawing.type):
// its geometry from a walker, the pose at a time, one frame, the heads-up words, and what the test
// reads of each step. A link tree (any walker), or a point mass on a spring leg (the SLIP runner).
const SCENES = {
  links: {
    title: 'Walker on the terrain',
    who: 'walker',
    geometry: (walker, { phase, result }, unit) => linkGeometry(walker, phase.drawing, { parameter: result.terrain.parameter, unit }),
    pose: linkPoseAt,
    draw: drawLinks,
    terrainText: (step, unit, pose, geometry) => `${geometry.slope ? 'slope' : 'ground'} ${linkTerrainText(step, unit, geometry.slope)}`,
    stepInfo: (s) => ({ terrain: s.terrain, foot: s.foot, nextFoot: s.nextFoot || null, impact: s.impact, duration: s.duration }),
  },
  spring_leg: {
    title: 'Runner on the ground heights',
    who: 'runner',
    geometry: (walker, { result }) => runnerGeometry(walker, result),
    pose: runnerPoseAt,
    draw: drawRunner,
    terrainText: (step, unit, pose) => `${pose.phase} · ground ${heightText(step.terrain)} ${unit}`,
    stepInfo: (s) => ({ terrain: s.terrain, foot: s.foot, nextFoot: s.nextFoot || null, angle: s.angle, impact: s.impact, flight: s.flight, stance: s.stance, liftoff: s.liftoff || null, duration: s.duration }),
  },
};

// The nominal cycle of the tape as a walker of `cycles` steps on the nominal terrain, in the
// shape of a simulation's recorded walker: the phase data's dense states from the nominal
// post-impact knot to the pre-impact knot (each pair holds a coordinate and its rate).
export function tapeWalker(phase, result, cycles = 6) {
  const half = phase.pairs.length;
  const nominal = phase.pairs.map((p) => p.nominal);
  const { start, end } = phase.nominal_cycle;
  const t = [], x = [];
  nominal[0].t.forEach((time, k) => {
    if (time < start - 1e-12 || time > end + 1e-12) return;
    t.push(time - start);
    x.push(Array.from({ length: 2 * half }, (_, i) => (i < half ? nominal[i].x[k] : nominal[i - half].y[k])));
  });
  const step = { t, x, terrain: result.terrain.nominal };
  return { survived: true, steps: cycles, fall_reason: null, trajectory: Array.from({ length: cycles }, () => step) };
}

export function mountAnimation(panel, { id, result, phase, shared }) {
  const scene = SCENES[phase.drawing?.type];
  if (!scene) {
    panel.append(el('section', { class: 'card' }, el('p', { id: 'anim-unavailable', text: `There is no drawing of ${result.model.name} to animate.` })));
    return () => {};
  }
  const canvas = el('canvas', { id: 'walker-canvas', role: 'img', 'aria-label': `Animation of the ${scene.who} on the terrain` });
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

  // The walker shown: a simulation's recorded walker (its index) or the nominal tape ('tape').
  let geometry = null, walkerIndex = 'tape', walker = null, unit = result.terrain.unit;
  let time = 0, playing = false, raf = 0, lastTs = null;
  let sim = null, simId = null;
  const tape = tapeWalker(phase, result);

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
    walkerSelect.append(el('option', { value: 'tape', text: `nominal tape (${tape.steps} cycles)` }));
    const recorded = sim ? sim.walkers.map((w, i) => ({ w, i })).filter(({ w }) => w.trajectory.length > 0) : [];
    for (const { w, i } of recorded) {
      walkerSelect.append(el('option', { value: String(i), text: `${i + 1} (${w.survived ? 'survived' : `fell after ${w.steps}`})` }));
    }
    if (!sim) {
      empty.textContent = 'No simulation of this solve yet: the nominal tape is shown, repeated on the nominal terrain. Run one in the Rollouts tab (with recorded walkers) to watch it on random terrain.';
    } else if (recorded.length === 0) {
      empty.textContent = `Simulation ${simId} recorded no trajectories (run one with "Record walkers" > 0): the nominal tape is shown.`;
    } else {
      empty.textContent = `Simulation ${simId}: ${recorded.length} recorded walker${recorded.length === 1 ? '' : 's'}, or the nominal tape.`;
    }
    selectWalker(recorded.length > 0 ? recorded[0].i : 'tape');
    setPlaying(false);
    draw();
  }

  function selectWalker(i) {
    walkerIndex = i;
    walkerSelect.value = String(i);
    walker = i === 'tape' ? tape : sim.walkers[i];
    unit = i === 'tape' ? result.terrain.unit : sim.terrain_unit;
    geometry = scene.geometry(walker, { phase, result }, unit);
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
    scene.draw(ctx, geometry, pose, { width: cssWidth, height: cssHeight, unit });
    // Heads-up text.
    const step = geometry.steps[pose.step];
    const atEnd = time >= geometry.duration - 1e-9;
    const who = walkerIndex === 'tape' ? 'nominal tape' : `${scene.who} ${walkerIndex + 1}`;
    let text = `${who} · step ${pose.step + 1} of ${geometry.steps.length} ${walkerIndex === 'tape' ? 'cycles' : 'recorded'} · ${scene.terrainText(step, unit, pose, geometry)} · t = ${time.toFixed(3)} s`;
    if (atEnd) text += walker.survived || step.impact ? ' · end of the steps' : ` · fell: ${fallReasonText(phase.viewer.words, walker.fall_reason)}`;
    ctx.textAlign = 'left';
    ctx.font = '14px system-ui, sans-serif';
    ctx.fillStyle = COLORS.black;
    ctx.fillText(text, 12, 22);
    info.textContent = text;
    scrubber.value = String(Math.round((1000 * time) / Math.max(geometry.duration, 1e-9)));
  }

  playButton.addEventListener('click', () => setPlaying(!playing));
  restartButton.addEventListener('click', () => { time = 0; draw(); setPlaying(true); });
  walkerSelect.addEventListener('change', () => {
    setPlaying(false);
    selectWalker(walkerSelect.value === 'tape' ? 'tape' : Number(walkerSelect.value));
  });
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

  load();
  if (!shared.simulationResult) {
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
