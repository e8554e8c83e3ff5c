// uPlot (the global `uPlot` of uPlot.iife.min.js) wrapped for the views: line
// charts and a points-with-error-bars chart over named categories, each kept
// to the width of its figure. Every chart is also kept in window.drcCharts
// under its name, and its figure carries data-points (the non-null values it
// plots), so that a test can read what is drawn.

const palette = ['#1f77b4', '#d62728', '#2ca02c', '#9467bd', '#ff7f0e', '#17becf', '#8c564b', '#e377c2'];

/** The i-th colour of the palette. */
export function colour(i) {
  return palette[i % palette.length];
}

window.drcCharts = window.drcCharts || {};

// Steps are integers: no ticks at 2.5.
const stepIncrements = [1, 2, 5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000, 10000, 20000, 50000, 100000];

function countValues(data) {
  let count = 0;
  for (let s = 1; s < data.length; s++) {
    for (const value of data[s]) if (value !== null && value !== undefined && Number.isFinite(value)) count++;
  }
  return count;
}

function figure(parent, name, title, description) {
  const element = document.createElement('figure');
  element.className = 'chart';
  element.dataset.chart = name;
  element.setAttribute('role', 'img');
  element.setAttribute('aria-label', `${title}: ${description}`);
  const caption = document.createElement('figcaption');
  caption.textContent = title;
  element.append(caption);
  parent.append(element);
  return element;
}

// The width a chart may take inside its figure: the figure's content box (its
// width less its padding), or null while the figure is not laid out.
function widthOf(element) {
  if (!element.isConnected || element.clientWidth === 0) return null;
  const style = getComputedStyle(element);
  const padding = (parseFloat(style.paddingLeft) || 0) + (parseFloat(style.paddingRight) || 0);
  return Math.max(120, Math.floor(element.clientWidth - padding));
}

/**
 * Keeps a chart as wide as its figure: a figure is measured when it is made,
 * but its grid card narrows as the view adds the cards beside it (and as the
 * window is resized), so a ResizeObserver follows the figure's width. The new
 * size is set in the next animation frame: setting it inside the observer
 * would change the figure's height (the legend wraps) during the observation.
 * Returns the function that stops following.
 */
function fitToFigure(chart, element, height) {
  let frame = 0;
  const fit = () => {
    frame = 0;
    const width = widthOf(element);
    if (width !== null && width !== chart.width) chart.setSize({ width, height });
  };
  const observer = new ResizeObserver(() => {
    if (!frame) frame = requestAnimationFrame(fit);
  });
  observer.observe(element);
  return () => {
    observer.disconnect();
    if (frame) cancelAnimationFrame(frame);
  };
}

/**
 * A line chart under parent. series: [{label, stroke, dash, width, points, scale}],
 * data as uPlot's ([xs, ...ys], nulls for gaps). Returns {chart, setData, destroy}.
 */
export function lineChart(parent, { name, title, description, xLabel, yLabel, series, height = 220 }) {
  const element = figure(parent, name, title, description);
  const options = {
    width: widthOf(element) ?? 600,
    height,
    cursor: { drag: { x: true, y: false } },
    legend: { live: false },
    scales: { x: { time: false } },
    axes: [
      { label: xLabel, grid: { stroke: '#eee' }, incrs: stepIncrements },
      { label: yLabel, grid: { stroke: '#eee' }, size: 60 },
    ],
    series: [
      { label: xLabel },
      ...series.map((s, i) => ({
        label: s.label,
        stroke: s.stroke || colour(i),
        width: s.width ?? 1.5,
        dash: s.dash,
        spanGaps: false,
        points: { show: s.points ?? false, size: 5, fill: s.stroke || colour(i) },
      })),
    ],
  };
  const empty = [[], ...series.map(() => [])];
  const chart = new uPlot(options, empty, element);
  window.drcCharts[name] = chart;
  element.dataset.points = '0';
  const unfit = fitToFigure(chart, element, height);
  return {
    chart,
    element,
    setData(data) {
      chart.setData(data);
      element.dataset.points = String(countValues(data));
    },
    destroy() {
      unfit();
      if (window.drcCharts[name] === chart) delete window.drcCharts[name];
      chart.destroy();
      element.remove();
    },
  };
}

/**
 * Values with +-error bars over categories (e.g. experiments): points at
 * 0..n-1, whiskers drawn by a draw hook, category names on the x axis.
 */
export function errorBarChart(parent, { name, title, description, yLabel, categories, values, errors,
                                        range, height = 220 }) {
  const element = figure(parent, name, title, description);
  const xs = categories.map((_, i) => i);
  const whiskers = (u) => {
    const { ctx } = u;
    ctx.save();
    ctx.strokeStyle = colour(0);
    ctx.lineWidth = 1.5 * devicePixelRatio;
    for (let i = 0; i < xs.length; i++) {
      const value = values[i];
      const error = errors[i];
      if (value === null || error === null || !Number.isFinite(value) || !Number.isFinite(error)) continue;
      const x = u.valToPos(i, 'x', true);
      const top = u.valToPos(value + error, 'y', true);
      const bottom = u.valToPos(value - error, 'y', true);
      const cap = 6 * devicePixelRatio;
      ctx.beginPath();
      ctx.moveTo(x, top); ctx.lineTo(x, bottom);
      ctx.moveTo(x - cap, top); ctx.lineTo(x + cap, top);
      ctx.moveTo(x - cap, bottom); ctx.lineTo(x + cap, bottom);
      ctx.stroke();
    }
    ctx.restore();
  };
  const finite = values.map((v, i) => [v, errors[i] ?? 0]).filter(([v]) => Number.isFinite(v));
  const low = Math.min(...finite.map(([v, e]) => v - e));
  const high = Math.max(...finite.map(([v, e]) => v + e));
  const pad = Math.max((high - low) * 0.15, Math.abs(high) * 0.02, 1e-3);
  const options = {
    width: widthOf(element) ?? 600,
    height,
    scales: {
      x: { time: false, range: () => [-0.5, Math.max(categories.length - 0.5, 0.5)] },
      y: { range: range || (() => (finite.length ? [low - pad, high + pad] : [0, 1])) },
    },
    axes: [
      { splits: () => xs, values: (_, splits) => splits.map((s) => categories[s] ?? ''), grid: { show: false } },
      { label: yLabel, grid: { stroke: '#eee' }, size: 60 },
    ],
    series: [
      { label: 'experiment', value: (_, i) => (i === null ? '' : categories[i] ?? '') },
      { label: yLabel, stroke: colour(0), width: 0, paths: () => null,
        points: { show: true, size: 9, fill: colour(0) } },
    ],
    legend: { show: false },
    hooks: { draw: [whiskers] },
  };
  const data = [xs, values.map((v) => (Number.isFinite(v) ? v : null))];
  const chart = new uPlot(options, data, element);
  window.drcCharts[name] = chart;
  element.dataset.points = String(countValues(data));
  const unfit = fitToFigure(chart, element, height);
  return {
    chart,
    element,
    destroy() {
      unfit();
      if (window.drcCharts[name] === chart) delete window.drcCharts[name];
      chart.destroy();
      element.remove();
    },
  };
}
