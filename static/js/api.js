// The HTTP API under /api/v1 (server/api.cc). Every call returns parsed JSON or throws ApiError,
// which carries the RFC 9457 problem details the server sent (title, detail, errors[].pointer).

export class ApiError extends Error {
  constructor(status, problem) {
    super(problem?.detail || problem?.title || `HTTP ${status}`);
    this.status = status;
    this.problem = problem || {};
  }
  // The JSON pointer of the offending field ("" for the whole document), or null.
  get pointer() {
    const errors = this.problem.errors;
    if (Array.isArray(errors) && errors.length > 0 && typeof errors[0].pointer === 'string') {
      return errors[0].pointer;
    }
    return null;
  }
}

// A server started with --token answers 401 to API calls without it: ask once, keep it for the
// browser session, and send it as a bearer token.
const TOKEN_KEY = 'rlc-token';

async function request(method, path, body, retried = false) {
  const init = { method, headers: { Accept: 'application/json' } };
  const token = sessionStorage.getItem(TOKEN_KEY);
  if (token) init.headers.Authorization = `Bearer ${token}`;
  if (body !== undefined) {
    init.headers['Content-Type'] = 'application/json';
    init.body = typeof body === 'string' ? body : JSON.stringify(body);
  }
  let response;
  try {
    response = await fetch(path, init);
  } catch (e) {
    throw new ApiError(0, { title: 'Network error', detail: `cannot reach the server (${e.message})` });
  }
  const type = response.headers.get('Content-Type') || '';
  let payload = null;
  if (response.status !== 204) {
    const text = await response.text();
    if (type.includes('json')) {
      try {
        payload = JSON.parse(text);
      } catch {
        payload = null;
      }
    } else {
      payload = text;
    }
  }
  if (response.status === 401 && !retried) {
    const given = window.prompt('This rlc server needs its access token:');
    if (given) {
      sessionStorage.setItem(TOKEN_KEY, given.trim());
      return request(method, path, body, true);
    }
  }
  if (!response.ok) {
    const problem = payload && typeof payload === 'object' ? payload : { title: `HTTP ${response.status}`, detail: String(payload || '') };
    throw new ApiError(response.status, problem);
  }
  return payload;
}

export const api = {
  models: () => request('GET', '/api/v1/models'),
  describeModel: (model) => request('POST', '/api/v1/models/describe', { model }),
  problemSchema: () => request('GET', '/api/v1/schemas/problem'),
  listSolves: (params = {}) => request('GET', '/api/v1/solves' + query(params)),
  submitSolve: (problem) => request('POST', '/api/v1/solves', problem),
  solve: (id) => request('GET', `/api/v1/solves/${encodeURIComponent(id)}`),
  result: (id) => request('GET', `/api/v1/solves/${encodeURIComponent(id)}/result`),
  progress: (id) => request('GET', `/api/v1/solves/${encodeURIComponent(id)}/progress`),
  phase: (id) => request('GET', `/api/v1/solves/${encodeURIComponent(id)}/phase`),
  log: (id) => request('GET', `/api/v1/solves/${encodeURIComponent(id)}/log`),
  cancelSolve: (id) => request('POST', `/api/v1/solves/${encodeURIComponent(id)}/cancel`),
  deleteSolve: (id) => request('DELETE', `/api/v1/solves/${encodeURIComponent(id)}`),
  submitSimulation: (body) => request('POST', '/api/v1/simulations', body),
  listSimulations: (params = {}) => request('GET', '/api/v1/simulations' + query(params)),
  simulation: (id) => request('GET', `/api/v1/simulations/${encodeURIComponent(id)}`),
  simulationResult: (id) => request('GET', `/api/v1/simulations/${encodeURIComponent(id)}/result`),
  submitSweep: (body) => request('POST', '/api/v1/sweeps', body),
  sweep: (id) => request('GET', `/api/v1/sweeps/${encodeURIComponent(id)}`),
  sweepResult: (id) => request('GET', `/api/v1/sweeps/${encodeURIComponent(id)}/result`),
  cancelSweep: (id) => request('POST', `/api/v1/sweeps/${encodeURIComponent(id)}/cancel`),
  examples: () => request('GET', '/api/v1/examples'),
};

function query(params) {
  const entries = Object.entries(params).filter(([, v]) => v !== undefined && v !== null && v !== '');
  if (entries.length === 0) return '';
  return '?' + entries.map(([k, v]) => `${encodeURIComponent(k)}=${encodeURIComponent(v)}`).join('&');
}

// Every page of a list, following next_cursor (bounded, so a huge store cannot hang the page).
export async function listAll(fetchPage, params = {}, maxPages = 20) {
  const items = [];
  let cursor = null;
  for (let page = 0; page < maxPages; ++page) {
    const body = await fetchPage({ ...params, cursor });
    items.push(...body.items);
    cursor = body.next_cursor;
    if (!cursor) break;
  }
  return items;
}
