// The viewer's entry point: a hash router over five views.
//   #/                      the live list of solves
//   #/new[?from=ID]         the submit form (optionally starting from a solve's problem)
//   #/solves/ID[/TAB]       one solve: progress, figures, rollouts, animation
//   #/compare[?ids=A,B]     several solves on the same axes
//   #/sweeps[/ID]           submit or open a sweep; one sweep's status, table and plot

import { api } from './api.js';
import { clear, el } from './dom.js';
import { destroyCharts } from './charts.js';
import { mountList } from './list.js';
import { mountForm } from './form.js';
import { mountSolve } from './solve.js';
import { mountCompare } from './compare.js';
import { mountSweeps } from './sweeps.js';

let cleanup = null;
// What the server says once per page: fetched on first use, again after a failure.
function once(load) {
  let promise = null;
  return () => {
    if (!promise) {
      promise = load().catch((e) => {
        promise = null;
        throw e;
      });
    }
    return promise;
  };
}

export const models = once(() => api.models().then((body) => body.models));
// The problem's JSON Schema, which the form checks against (validate.js).
export const problemSchema = once(() => api.problemSchema());
// The examples the viewer offers (examples/catalog.json); none when they cannot be had.
const loadExamples = once(() => api.examples());
export function examples() {
  return loadExamples().catch((e) => {
    console.warn('no examples:', e.message);
    return { examples: [], sweeps: [] };
  });
}

function parseHash() {
  const raw = location.hash.replace(/^#/, '') || '/';
  const [path, queryText = ''] = raw.split('?');
  const params = Object.fromEntries(new URLSearchParams(queryText));
  const parts = path.split('/').filter(Boolean).map(decodeURIComponent);
  return { parts, params };
}

async function route() {
  if (cleanup) {
    try { cleanup(); } catch (e) { console.warn(e); }
    cleanup = null;
  }
  destroyCharts();
  delete document.body.dataset.solveState;
  delete document.body.dataset.tab;
  const view = document.getElementById('view');
  clear(view);
  const { parts, params } = parseHash();
  let name = 'list';
  const ctx = { models, problemSchema, examples, navigate };
  try {
    if (parts.length === 0 || parts[0] === 'solves' && parts.length === 1) {
      cleanup = mountList(view, ctx);
    } else if (parts[0] === 'new') {
      name = 'new';
      cleanup = await mountForm(view, ctx, params);
    } else if (parts[0] === 'solves') {
      name = 'solve';
      cleanup = mountSolve(view, ctx, parts[1], parts[2] || null);
    } else if (parts[0] === 'compare') {
      name = 'compare';
      cleanup = await mountCompare(view, ctx, params.ids ? params.ids.split(',').filter(Boolean) : []);
    } else if (parts[0] === 'sweeps') {
      name = 'sweeps';
      cleanup = await mountSweeps(view, ctx, parts[1] || null);
    } else {
      view.append(el('section', { class: 'card' }, el('h2', { text: 'Not found' }),
        el('p', {}, 'No such page. ', el('a', { href: '#/', text: 'Back to the solves' }))));
    }
  } catch (e) {
    view.append(el('section', { class: 'card error-box', role: 'alert' }, el('h2', { text: 'Could not load this page' }),
      el('p', { text: e.message })));
  }
  document.body.dataset.view = name;
  for (const a of document.querySelectorAll('[data-nav]')) {
    if (a.dataset.nav === name) a.setAttribute('aria-current', 'page');
    else a.removeAttribute('aria-current');
  }
}

export function navigate(hash, { replace = false } = {}) {
  if (replace) {
    history.replaceState(null, '', hash);
    route();
  } else if (location.hash === hash) {
    route();
  } else {
    location.hash = hash;
  }
}

async function checkServer() {
  const node = document.getElementById('server-status');
  try {
    const response = await fetch('/healthz');
    node.textContent = response.ok ? 'server ok' : `server: HTTP ${response.status}`;
    node.className = `server-status ${response.ok ? 'ok' : 'bad'}`;
  } catch {
    node.textContent = 'server unreachable';
    node.className = 'server-status bad';
  }
}

window.addEventListener('hashchange', route);
route();
checkServer();
setInterval(checkServer, 15000);
