// The controllers (#/controllers) and one controller live (#/controllers/{id}):
// its measured state x(k), nominal z(k) and predicted nominal z_0..z_N, its
// inputs u(k) against their bounds and every linear constraint a.x <= b
// against the state, redrawn as `step` events arrive.

import { api } from './api.js';
import { colour, lineChart } from './charts.js';
import { el, every, fmt, fmtVector, showError, table } from './dom.js';
import { followEvents } from './events.js';

const listRefreshMs = 3000;
const keptSteps = 2000;  // a page left open for hours keeps drawing the recent steps only

/** #/controllers: the caller's controllers, refreshed every 3 s. */
export function controllersView(root) {
  const alert = el('p', { class: 'alert', role: 'alert', hidden: true });
  const holder = el('div', { 'aria-live': 'polite' }, el('p', {}, 'Loading…'));
  root.append(el('h1', {}, 'Controllers'), alert, holder);
  const stop = every(listRefreshMs, async () => {
    try {
      const { controllers } = await api('/v1/controllers');
      showError(alert, null);
      holder.replaceChildren(controllers.length === 0
        ? el('p', {}, 'No controllers yet: create one with POST /v1/controllers (see ', el('a', { href: '/docs' }, 'the API docs'), ').')
        : table('Tube MPC controllers of this token, oldest first',
          ['Controller', 'States n', 'Inputs m', 'Horizon N', 'Scenarios', 'Steps taken', 'Nominal state z(k)'],
          controllers.map((c) => [
            el('a', { href: `#/controllers/${encodeURIComponent(c.id)}` }, c.id),
            String(c.state_dimension), String(c.input_dimension), String(c.horizon), String(c.scenario_count),
            el('span', { class: 'steps', 'data-id': c.id }, String(c.step)),
            fmtVector(c.nominal_state),
          ]), { id: 'controllers-table' }));
    } catch (error) {
      showError(alert, error);
    }
  });
  return stop;
}

/** The linear constraints of a create body: [{index, a, b, label}]. */
function linearConstraints(body) {
  const constraints = (body && body.constraints) || [];
  const result = [];
  constraints.forEach((entry, index) => {
    const c = entry && entry.constraint;
    if (c && c.type === 'linear' && Array.isArray(c.a) && Number.isFinite(c.b)) {
      const method = entry.method && entry.method.name ? ` (${entry.method.name})` : '';
      result.push({ index, a: c.a, b: c.b, label: `constraint ${index + 1}: [${c.a.join(', ')}]·x ≤ ${c.b}${method}` });
    }
  });
  return result;
}

const dot = (a, x) => (Array.isArray(x) ? a.reduce((sum, ai, i) => sum + ai * (x[i] ?? NaN), 0) : null);
const finiteOrNull = (v) => (v === null || v === undefined || !Number.isFinite(v) ? null : v);

/** #/controllers/{id}: live charts from the controller's events. */
export function controllerView(root, id) {
  const connection = el('span', { class: 'connection', 'data-state': 'connecting' }, 'connecting…');
  const alert = el('p', { class: 'alert', role: 'alert', hidden: true });
  const summary = el('div', { class: 'summary', 'aria-live': 'polite' });
  const charts = el('div', { class: 'charts' });
  const notes = el('div', { class: 'notes' });
  root.append(
    el('p', { class: 'crumbs' }, el('a', { href: '#/controllers' }, '← Controllers')),
    el('h1', {}, 'Controller ', el('code', {}, id), ' ', connection),
    alert, summary, charts, notes);

  let controller = null;   // the Controller JSON (+ body) of the `controller` event
  let steps = new Map();   // k -> the step event's data
  let dropped = 0;
  let plots = null;        // {state, inputs, constraints: [...]}
  let pending = false;

  function build() {
    for (const plot of plots ? [plots.state, plots.inputs, ...plots.constraints] : []) plot.destroy();
    charts.replaceChildren();
    notes.replaceChildren();
    const n = controller.state_dimension;
    const m = controller.input_dimension;
    const body = controller.body || {};
    const stateSeries = [];
    for (let i = 0; i < n; i++) {
      stateSeries.push({ label: `x${i + 1}(k)`, stroke: colour(i), points: true });
      stateSeries.push({ label: `z${i + 1}(k) nominal`, stroke: colour(i), dash: [6, 4] });
      stateSeries.push({ label: `z${i + 1} predicted`, stroke: colour(i), dash: [2, 3], width: 1 });
    }
    const state = lineChart(charts, {
      name: 'state', title: 'State: measured x(k), nominal z(k) and the predicted nominal tube z_0..z_N',
      description: `the ${n} state components against the step k`, xLabel: 'step k', yLabel: 'state',
      series: stateSeries, height: 210,
    });
    const bounds = body.input_bounds || {};
    const inputSeries = [];
    for (let j = 0; j < m; j++) {
      inputSeries.push({ label: `u${j + 1}(k)`, stroke: colour(j), points: true });
      inputSeries.push({ label: `v${j + 1}(k) nominal`, stroke: colour(j), dash: [6, 4] });
      if (Array.isArray(bounds.lower) && Number.isFinite(bounds.lower[j])) {
        inputSeries.push({ label: `u${j + 1} lower bound`, stroke: '#888', dash: [1, 3], bound: ['lower', j] });
      }
      if (Array.isArray(bounds.upper) && Number.isFinite(bounds.upper[j])) {
        inputSeries.push({ label: `u${j + 1} upper bound`, stroke: '#888', dash: [1, 3], bound: ['upper', j] });
      }
    }
    const inputs = lineChart(charts, {
      name: 'inputs', title: 'Inputs u(k) = v(k) + K (x(k) - z(k)) and their bounds',
      description: `the ${m} inputs against the step k`, xLabel: 'step k', yLabel: 'input', series: inputSeries,
    });
    inputs.series = inputSeries;
    const linear = linearConstraints(body);
    const constraints = linear.map((c, i) => {
      const plot = lineChart(charts, {
        name: `constraint-${c.index}`, title: `Constraint ${c.index + 1}: a·x ≤ b with a = [${c.a.join(', ')}], b = ${c.b}`,
        description: 'a·x(k), a·z(k) and the predicted a·z against the bound b',
        xLabel: 'step k', yLabel: 'a·x',
        series: [
          { label: 'a·x(k)', stroke: colour(i), points: true },
          { label: 'a·z(k) nominal', stroke: colour(i), dash: [6, 4] },
          { label: 'a·z predicted', stroke: colour(i), dash: [2, 3], width: 1 },
          { label: 'bound b', stroke: '#c00', width: 2 },
        ],
      });
      plot.constraint = c;
      return plot;
    });
    const others = ((body.constraints) || []).filter((entry) => !(entry && entry.constraint && entry.constraint.type === 'linear'));
    if (others.length > 0) {
      notes.append(el('p', {}, `${others.length} constraint(s) not linear, not drawn: `,
        others.map((entry) => el('code', {}, entry.constraint && (entry.constraint.expr || entry.constraint.type))), '.'));
    }
    if (!controller.body) notes.append(el('p', {}, 'drcd sent no create body: bounds and constraints unknown.'));
    plots = { state, inputs, constraints };
  }

  function redraw() {
    pending = false;
    if (!controller || !plots) return;
    const n = controller.state_dimension;
    const m = controller.input_dimension;
    const ks = [...steps.keys()].sort((a, b) => a - b);
    const first = ks.length ? ks[0] : controller.step;
    const last = ks.length ? ks[ks.length - 1] : controller.step - 1;
    const latest = ks.length ? steps.get(last) : null;
    const predicted = (latest && latest.predicted_nominal) || [];
    const stateEnd = Math.max(last + predicted.length - 1, last, first);
    const xs = [];
    for (let k = first; k <= stateEnd; k++) xs.push(k);
    const predictedAt = (k) => (latest && k >= last && k - last < predicted.length ? predicted[k - last] : null);

    const stateData = [xs];
    for (let i = 0; i < n; i++) {
      stateData.push(xs.map((k) => finiteOrNull(steps.get(k)?.x?.[i])));
      stateData.push(xs.map((k) => finiteOrNull(steps.get(k)?.nominal_state?.[i])));
      stateData.push(xs.map((k) => finiteOrNull(predictedAt(k)?.[i])));
    }
    plots.state.setData(stateData);

    const inputXs = xs.filter((k) => k <= last);
    const bounds = (controller.body && controller.body.input_bounds) || {};
    const inputData = [inputXs];
    for (const s of plots.inputs.series) {
      const j = Number(s.label.match(/\d+/)[0]) - 1;
      if (s.bound) inputData.push(inputXs.map(() => bounds[s.bound[0]][s.bound[1]]));
      else if (s.label.startsWith('u')) inputData.push(inputXs.map((k) => finiteOrNull(steps.get(k)?.u?.[j])));
      else inputData.push(inputXs.map((k) => finiteOrNull(steps.get(k)?.v?.[j])));
    }
    plots.inputs.setData(inputData);

    for (const plot of plots.constraints) {
      const { a, b } = plot.constraint;
      plot.setData([xs,
        xs.map((k) => finiteOrNull(dot(a, steps.get(k)?.x))),
        xs.map((k) => finiteOrNull(dot(a, steps.get(k)?.nominal_state))),
        xs.map((k) => finiteOrNull(dot(a, predictedAt(k)))),
        xs.map(() => b)]);
    }

    const rows = [
      ['Steps taken', String(latest ? latest.step + 1 : controller.step)],
      ['Steps drawn', String(steps.size) + (dropped ? ` (${dropped} skipped: the page was too slow)` : '')],
    ];
    if (latest) {
      rows.push(['Last step k', String(latest.step)], ['x(k)', fmtVector(latest.x)], ['u(k)', fmtVector(latest.u)],
        ['z(k)', fmtVector(latest.nominal_state)],
        ['Status', `${latest.status}${latest.fallback ? ' (fallback)' : ''}`],
        ['Solver', `${latest.solver}, ${latest.iterations} iterations, ${fmt(latest.solve_time_ms)} ms`],
        ['Objective', fmt(latest.objective)], ['KKT residual', fmt(latest.kkt_residual)]);
      if (latest.adaptation && Array.isArray(latest.adaptation.radius)) {
        rows.push(['Adaptive radius', fmtVector(latest.adaptation.radius)]);
      }
    }
    summary.replaceChildren(el('dl', { id: 'controller-summary' },
      rows.flatMap(([term, value]) => [el('dt', {}, term), el('dd', {}, value)])));
  }

  const schedule = () => {
    if (!pending) {
      pending = true;
      requestAnimationFrame(redraw);
    }
  };

  const setConnection = (text, state) => {
    connection.textContent = text;
    connection.dataset.state = state;
  };

  const stream = followEvents(id, {
    controller(data) {
      controller = data;
      steps = new Map();  // a (re)connection replays the buffered steps next
      dropped = 0;
      showError(alert, null);
      build();
      schedule();
    },
    step(data) {
      if (!controller) return;
      steps.set(data.step, data);
      while (steps.size > keptSteps) steps.delete(steps.keys().next().value);  // the oldest (arrival order)
      schedule();
    },
    reset(data) {
      if (!controller) return;
      controller = { ...data, body: controller.body };
      steps = new Map();
      schedule();
    },
    dropped(data) {
      dropped += Number(data.missed) || 0;
      schedule();
    },
    deleted() {
      showError(alert, `Controller ${id} was deleted.`);
    },
    status(text, state) {
      setConnection(text, state);
      if (state === 'gone' && !controller) showError(alert, `Controller ${id} was not found.`);
    },
  });

  return () => {
    stream.close();
    for (const plot of plots ? [plots.state, plots.inputs, ...plots.constraints] : []) plot.destroy();
  };
}
