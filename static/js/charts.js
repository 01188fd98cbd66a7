// Chart.js helpers: a colour-blind-safe palette (Okabe and Ito), shared options, a registry of
// the live charts (window.rlcCharts, read by the browser test to compare plotted data with the
// API's), and PNG export with an opaque background.

const Chart = window.Chart;

export const COLORS = {
  blue: '#0072B2',
  vermillion: '#D55E00',
  green: '#009E73',
  purple: '#CC79A7',
  orange: '#E69F00',
  sky: '#56B4E9',
  black: '#1f2328',
  grey: '#6e7781',
};
// Series colours in order (yellow left out: unreadable on white).
export const SERIES = [COLORS.blue, COLORS.vermillion, COLORS.green, COLORS.purple, COLORS.orange, COLORS.sky, COLORS.black];

export function withAlpha(hex, alpha) {
  const n = parseInt(hex.slice(1), 16);
  return `rgba(${(n >> 16) & 255}, ${(n >> 8) & 255}, ${n & 255}, ${alpha})`;
}

// Paints the canvas white under the chart, so exported PNGs are not transparent.
const opaqueBackground = {
  id: 'rlcBackground',
  beforeDraw(chart) {
    const { ctx } = chart;
    ctx.save();
    ctx.globalCompositeOperation = 'destination-over';
    ctx.fillStyle = '#ffffff';
    ctx.fillRect(0, 0, chart.width, chart.height);
    ctx.restore();
  },
};

if (Chart) {
  Chart.register(opaqueBackground);
  Chart.defaults.font.family = 'system-ui, -apple-system, "Segoe UI", Roboto, "Helvetica Neue", Arial, sans-serif';
  Chart.defaults.font.size = 13;
  Chart.defaults.color = '#1f2328';
  Chart.defaults.borderColor = 'rgba(31, 35, 40, 0.12)';
  Chart.defaults.animation = false;
  Chart.defaults.maintainAspectRatio = false;
  Chart.defaults.plugins.legend.labels.usePointStyle = true;
  // Legend entries in dataset order (Chart.js sorts them by draw order otherwise).
  Chart.defaults.plugins.legend.labels.sort = (a, b) => a.datasetIndex - b.datasetIndex;
}

// id -> Chart, for the tests and for export.
const registry = {};
window.rlcCharts = registry;

export function makeChart(id, canvas, config) {
  destroyChart(id);
  canvas.setAttribute('role', 'img');
  canvas.dataset.chartId = id;
  const chart = new Chart(canvas, config);
  registry[id] = chart;
  return chart;
}

export function getChart(id) {
  return registry[id] || null;
}

export function destroyChart(id) {
  if (registry[id]) {
    registry[id].destroy();
    delete registry[id];
  }
}

export function destroyCharts(prefix = '') {
  for (const id of Object.keys(registry)) if (id.startsWith(prefix)) destroyChart(id);
}

// Axis options for a linear axis with a title.
export function axis(title, extra = {}) {
  return { type: 'linear', title: { display: true, text: title }, ...extra };
}

// Tick labels of a logarithmic axis: 1, 2 and 5 times powers of ten, short.
export function logTick(value) {
  if (!(value > 0)) return '';
  const exponent = Math.floor(Math.log10(value) + 1e-9);
  const mantissa = Math.round(value / 10 ** exponent);
  if (![1, 2, 5].includes(mantissa) || Math.abs(value / 10 ** exponent - mantissa) > 1e-6) return '';
  if (exponent < -2 || exponent > 4) return mantissa === 1 ? `1e${exponent}` : '';
  return String(Number(value.toPrecision(2)));
}

// Points [{x, y}] from two arrays.
export function xy(xs, ys) {
  const out = new Array(xs.length);
  for (let i = 0; i < xs.length; ++i) out[i] = { x: xs[i], y: ys[i] };
  return out;
}

export function lineDataset(key, label, data, color, extra = {}) {
  return {
    rlcKey: key, label, data, showLine: true, borderColor: color, backgroundColor: color,
    borderWidth: 2, pointRadius: 0, pointHoverRadius: 3, pointStyle: 'line', spanGaps: false, ...extra,
  };
}

export function pointDataset(key, label, data, color, pointStyle, extra = {}) {
  return {
    rlcKey: key, label, data, showLine: false, borderColor: color, backgroundColor: withAlpha(color, 0.35),
    pointStyle, pointRadius: 6, pointHoverRadius: 8, borderWidth: 2, ...extra,
  };
}

// A card with a title, an export button and a canvas; returns {card, canvas}.
export function chartCard(title, id, { description = '', height = 340, exportName } = {}) {
  const card = document.createElement('section');
  card.className = 'card chart-card';
  const head = document.createElement('div');
  head.className = 'card-head';
  const h = document.createElement('h3');
  h.textContent = title;
  head.append(h);
  const button = document.createElement('button');
  button.type = 'button';
  button.className = 'secondary small';
  button.textContent = 'PNG';
  button.title = `Export "${title}" as PNG`;
  button.setAttribute('aria-label', `Export ${title} as PNG`);
  button.dataset.exportChart = id;
  button.addEventListener('click', () => exportChartPng(id, exportName || id));
  head.append(button);
  card.append(head);
  if (description) {
    const p = document.createElement('p');
    p.className = 'hint';
    p.textContent = description;
    card.append(p);
  }
  const box = document.createElement('div');
  box.className = 'chart-box';
  box.style.height = `${height}px`;
  const canvas = document.createElement('canvas');
  canvas.setAttribute('aria-label', title);
  box.append(canvas);
  card.append(box);
  return { card, canvas };
}

export function exportChartPng(id, name) {
  const chart = registry[id];
  if (!chart) return;
  downloadUrl(chart.toBase64Image('image/png', 1), `${name}.png`);
}

export function downloadUrl(url, filename) {
  const a = document.createElement('a');
  a.href = url;
  a.download = filename;
  document.body.append(a);
  a.click();
  a.remove();
}

export function downloadText(text, filename, type) {
  const url = URL.createObjectURL(new Blob([text], { type }));
  downloadUrl(url, filename);
  setTimeout(() => URL.revokeObjectURL(url), 10000);
}
