// Small DOM and formatting helpers shared by the views.

// el('div', {class: 'x', onclick: fn}, child, 'text', ...)
export function el(tag, attrs = {}, ...children) {
  const node = document.createElement(tag);
  for (const [key, value] of Object.entries(attrs || {})) {
    if (value === undefined || value === null || value === false) continue;
    if (key === 'class') node.className = value;
    else if (key === 'dataset') Object.assign(node.dataset, value);
    else if (key.startsWith('on') && typeof value === 'function') node.addEventListener(key.slice(2), value);
    else if (key === 'text') node.textContent = value;
    // Through the CSSOM: a style attribute would be refused by the page's Content-Security-Policy.
    else if (key === 'style') node.style.cssText = value;
    else if (value === true) node.setAttribute(key, '');
    else node.setAttribute(key, value);
  }
  for (const child of children.flat()) {
    if (child === undefined || child === null || child === false) continue;
    node.append(child instanceof Node ? child : document.createTextNode(String(child)));
  }
  return node;
}

export function clear(node) {
  while (node.firstChild) node.firstChild.remove();
  return node;
}

export function formatNumber(v, digits = 4) {
  if (v === null || v === undefined || Number.isNaN(v)) return '—';
  if (typeof v !== 'number') return String(v);
  if (v === 0) return '0';
  const a = Math.abs(v);
  if (a >= 1e5 || a < 1e-3) return v.toExponential(digits - 1);
  return String(Number(v.toPrecision(digits)));
}

export function formatTime(unixSeconds) {
  if (!unixSeconds) return '—';
  const d = new Date(unixSeconds * 1000);
  const pad = (n) => String(n).padStart(2, '0');
  return `${d.getFullYear()}-${pad(d.getMonth() + 1)}-${pad(d.getDate())} ${pad(d.getHours())}:${pad(d.getMinutes())}:${pad(d.getSeconds())}`;
}

export function formatDuration(seconds) {
  if (seconds === null || seconds === undefined || !Number.isFinite(seconds)) return '—';
  if (seconds < 60) return `${seconds.toFixed(1)} s`;
  const m = Math.floor(seconds / 60);
  return `${m} min ${Math.round(seconds - 60 * m)} s`;
}

// How long a job ran (or has been running).
export function jobDuration(job) {
  if (!job.started_at) return null;
  const end = job.finished_at || Date.now() / 1000;
  return end - job.started_at;
}

export function stateBadge(state) {
  return el('span', { class: `badge state-${state}`, text: state });
}

let toastTimer = null;
export function toast(message) {
  const node = document.getElementById('toast');
  if (!node) return;
  node.textContent = message;
  node.hidden = false;
  clearTimeout(toastTimer);
  toastTimer = setTimeout(() => { node.hidden = true; }, 6000);
}

// A poller that runs fn every `ms` until stopped; skips a tick while the previous one runs and
// while the page is hidden.
export function poll(fn, ms) {
  let stopped = false, busy = false, timer = null;
  const tick = async () => {
    if (stopped) return;
    if (!busy && !document.hidden) {
      busy = true;
      try {
        const again = await fn();
        if (again === false) stopped = true;
      } catch (e) {
        console.warn('poll failed:', e.message);
      } finally {
        busy = false;
      }
    }
    if (!stopped) timer = setTimeout(tick, ms);
  };
  tick();
  return () => { stopped = true; clearTimeout(timer); };
}

// A table in a horizontally scrolling box that says so when the table is wider than the box: a
// hint above it and shaded edges where columns are hidden (data-overflowing, kept current as the
// box or the table changes size).
export function tableWrap(...children) {
  const hint = el('p', { class: 'hint scroll-hint', hidden: true, text: 'Wider than the page: scroll sideways for more columns.' });
  const box = el('div', { class: 'table-wrap', tabindex: '0' }, ...children);
  const update = () => {
    const over = box.scrollWidth > box.clientWidth + 1;
    hint.hidden = !over;
    if (over) box.dataset.overflowing = 'true';
    else delete box.dataset.overflowing;
  };
  const observer = new ResizeObserver(update);
  observer.observe(box);
  new MutationObserver(() => {
    for (const child of box.children) observer.observe(child);
    update();
  }).observe(box, { childList: true, subtree: true });
  for (const child of box.children) observer.observe(child);
  return el('div', { class: 'table-scroll' }, hint, box);
}
