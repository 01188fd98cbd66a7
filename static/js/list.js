// The live list of solves: label, state, model, objective, what tells them apart (Q, R, K, the
// terrain range), value and times, refreshed by polling. Succeeded solves of one model can be
// ticked and opened side by side in the compare view.

import { api } from './api.js';
import { clear, el, formatDuration, formatNumber, formatTime, jobDuration, poll, stateBadge, tableWrap } from './dom.js';
import { labelText, SameModelSelection, terrainRangeText, weightsText } from './summary.js';

const POLL_MS = 2000;
const PAGE = 50;

export function mountList(view, ctx) {
  const selected = new SameModelSelection();
  let pages = 1;
  let filter = '';

  const body = el('tbody');
  const status = el('p', { class: 'hint', role: 'status', 'aria-live': 'polite' });
  const more = el('button', { type: 'button', class: 'secondary', hidden: true, text: 'Load more',
    onclick: () => { pages += 1; refresh(); } });
  const compareButton = el('button', { type: 'button', id: 'compare-selected', disabled: true,
    text: 'Compare selected',
    onclick: () => ctx.navigate(`#/compare?ids=${selected.ids().join(',')}`) });
  const refusal = el('p', { class: 'field-error', id: 'compare-refused', role: 'alert', hidden: true });
  const stateFilter = el('select', { id: 'state-filter', 'aria-label': 'Filter by state',
    onchange: () => { filter = stateFilter.value; pages = 1; refresh(); } },
    ['', 'queued', 'running', 'succeeded', 'failed', 'cancelled'].map((s) => el('option', { value: s, text: s || 'all states' })));

  const table = el('table', { class: 'jobs', id: 'solves-table' },
    el('caption', { class: 'sr-only', text: 'Solves, newest first' }),
    el('thead', {}, el('tr', {},
      el('th', { scope: 'col' }, el('span', { class: 'sr-only', text: 'Select for comparison' })),
      el('th', { scope: 'col', text: 'Solve' }),
      el('th', { scope: 'col', text: 'State' }),
      el('th', { scope: 'col', text: 'Model' }),
      el('th', { scope: 'col', text: 'Objective' }),
      el('th', { scope: 'col', class: 'num', text: 'Value' }),
      el('th', { scope: 'col', text: 'Label' }),
      el('th', { scope: 'col', text: 'Q' }),
      el('th', { scope: 'col', text: 'R' }),
      el('th', { scope: 'col', class: 'num', text: 'K' }),
      el('th', { scope: 'col', text: 'Terrain' }),
      el('th', { scope: 'col', class: 'num', text: 'Iterations' }),
      el('th', { scope: 'col', text: 'Submitted' }),
      el('th', { scope: 'col', class: 'num', text: 'Time' }))),
    body);

  view.append(
    el('section', { class: 'card' },
      el('div', { class: 'card-head' },
        el('h2', { text: 'Solves' }),
        el('div', { class: 'toolbar' }, stateFilter, compareButton,
          el('a', { class: 'button', href: '#/new', text: 'New solve' }))),
      refusal, tableWrap(table),
      more, status));

  function render(items) {
    clear(body);
    if (items.length === 0) {
      body.append(el('tr', {}, el('td', { colspan: 14, class: 'empty' },
        'No solves yet. ', el('a', { href: '#/new', text: 'Submit one' }), '.')));
    }
    for (const job of items) {
      const box = el('input', { type: 'checkbox', 'aria-label': `Select solve ${job.id} for comparison`,
        disabled: job.state !== 'succeeded', dataset: { solveId: job.id } });
      box.checked = selected.has(job.id);
      box.addEventListener('change', () => {
        let refused = null;
        if (box.checked) refused = selected.tick(job.id, job.model);
        else selected.untick(job.id);
        if (refused) box.checked = false;
        refusal.textContent = refused || '';
        refusal.hidden = !refused;
        compareButton.disabled = selected.size < 2;
      });
      const summary = job.summary || {};
      body.append(el('tr', { dataset: { solveId: job.id, state: job.state } },
        el('td', {}, box),
        el('td', {}, el('a', { href: `#/solves/${job.id}`, class: 'mono', text: job.id })),
        el('td', {}, stateBadge(job.state), job.cancel_requested && job.state === 'running' ? ' cancelling' : ''),
        el('td', { text: job.model }),
        el('td', { text: job.objective || '' }),
        el('td', { class: 'num', text: job.objective_value !== null ? formatNumber(job.objective_value, 5) : '—' }),
        el('td', { dataset: { column: 'label' }, text: labelText(summary) }),
        el('td', { dataset: { column: 'Q' }, text: weightsText(summary.Q) }),
        el('td', { dataset: { column: 'R' }, text: weightsText(summary.R) }),
        el('td', { class: 'num', dataset: { column: 'samples' }, text: summary.samples ?? '—' }),
        el('td', { dataset: { column: 'terrain' }, text: terrainRangeText(summary) }),
        el('td', { class: 'num', text: job.progress ? job.progress.iteration : '—' }),
        el('td', { text: formatTime(job.created_at) }),
        el('td', { class: 'num', text: formatDuration(jobDuration(job)) })));
    }
    compareButton.disabled = selected.size < 2;
  }

  async function refresh() {
    const items = [];
    let cursor = null, hasMore = false;
    for (let page = 0; page < pages; ++page) {
      const bodyJson = await api.listSolves({ limit: PAGE, cursor, state: filter || undefined });
      items.push(...bodyJson.items);
      cursor = bodyJson.next_cursor;
      if (!cursor) break;
    }
    hasMore = Boolean(cursor);
    more.hidden = !hasMore;
    render(items);
    const active = items.filter((j) => j.state === 'queued' || j.state === 'running').length;
    status.textContent = `${items.length} solve${items.length === 1 ? '' : 's'} shown` +
      (active ? `, ${active} queued or running` : '') + ` · updated ${new Date().toLocaleTimeString()}`;
  }

  const stop = poll(async () => {
    try {
      await refresh();
    } catch (e) {
      status.textContent = `Cannot list the solves: ${e.message}`;
    }
  }, POLL_MS);
  return stop;
}
