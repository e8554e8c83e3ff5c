// The experiments (#/experiments) with their progress, and when done their
// satisfaction and mean cost with +-1 standard error per experiment; one
// experiment (#/experiments/{id}) with its satisfaction by step and the
// sampled trajectories (result.trajectories).

import { api } from './api.js';
import { colour, errorBarChart, lineChart } from './charts.js';
import { el, every, fmt, fmtVector, showError, table } from './dom.js';

const active = (status) => status === 'queued' || status === 'running';

/** An experiment's name: its id, and its constraint methods when drcd echoes the request. */
export function experimentLabel(experiment, idLength = Infinity) {
  const body = experiment.body || experiment.request;
  const methods = body && Array.isArray(body.constraints)
    ? [...new Set(body.constraints.map((c) => c && c.method && c.method.name).filter(Boolean))]
    : [];
  const id = experiment.id.length > idLength ? `${experiment.id.slice(0, idLength)}…` : experiment.id;
  return methods.length ? `${id} (${methods.join(', ')})` : id;
}

function progressBar(experiment) {
  const progress = Number.isFinite(experiment.progress) ? experiment.progress : 0;
  return el('span', { class: 'progress-cell' },
    el('progress', { max: 1, value: progress, 'aria-label': `progress of ${experiment.id}`,
                     'data-id': experiment.id, 'data-status': experiment.status }),
    ` ${Math.round(progress * 100)}% · ${experiment.runs_done ?? 0}/${experiment.runs} runs · `,
    el('span', { class: `status status-${experiment.status}`, 'data-id': experiment.id }, experiment.status));
}

const plusMinus = (value, error) => (Number.isFinite(value) ? `${fmt(value)} ± ${fmt(error)}` : '–');

/** #/experiments: every experiment of the token; polled each second while one runs. */
export function experimentsView(root) {
  const alert = el('p', { class: 'alert', role: 'alert', hidden: true });
  const holder = el('div', { 'aria-live': 'polite' }, el('p', {}, 'Loading…'));
  const charts = el('div', { class: 'charts charts-pair' });
  root.append(el('h1', {}, 'Experiments'), alert, holder, charts);
  let plotted = '';
  let plots = [];
  let anyActive = true;
  const stop = every(() => (anyActive ? 1000 : 5000), async () => {
    try {
      const { experiments } = await api('/v1/experiments');
      showError(alert, null);
      anyActive = experiments.some((e) => active(e.status));
      holder.replaceChildren(experiments.length === 0
        ? el('p', {}, 'No experiments yet: start one with POST /v1/experiments (see ', el('a', { href: '/docs' }, 'the API docs'), ').')
        : table('Closed-loop experiments of this token, oldest first',
          ['Experiment', 'Progress', 'Steps', 'Satisfaction ± s.e.', 'Mean cost ± s.e.'],
          experiments.map((e) => [
            el('a', { href: `#/experiments/${encodeURIComponent(e.id)}` }, experimentLabel(e)),
            progressBar(e), String(e.steps),
            plusMinus(e.result?.satisfaction, e.result?.standard_error),
            plusMinus(e.result?.mean_cost, e.result?.cost_standard_error),
          ]), { id: 'experiments-table' }));
      const done = experiments.filter((e) => e.status === 'done' && e.result);
      const key = JSON.stringify(done.map((e) => [e.id, e.result.satisfaction, e.result.mean_cost]));
      if (key !== plotted) {
        plotted = key;
        for (const plot of plots) plot.destroy();
        plots = [];
        if (done.length > 0) {
          const categories = done.map((e) => experimentLabel(e, done.length > 2 ? 8 : Infinity));  // short ids when crowded
          plots.push(errorBarChart(charts, {
            name: 'satisfaction', title: 'Satisfaction per experiment (± 1 standard error)',
            description: 'the share of satisfied constraint checks of each finished experiment',
            yLabel: 'satisfaction', categories, range: [0, 1.02],
            values: done.map((e) => e.result.satisfaction), errors: done.map((e) => e.result.standard_error),
          }));
          plots.push(errorBarChart(charts, {
            name: 'cost', title: 'Mean closed-loop cost per experiment (± 1 standard error)',
            description: 'the mean cost of the runs of each finished experiment',
            yLabel: 'mean cost', categories,
            values: done.map((e) => e.result.mean_cost), errors: done.map((e) => e.result.cost_standard_error),
          }));
        }
      }
    } catch (error) {
      showError(alert, error);
    }
  });
  return () => {
    stop();
    for (const plot of plots) plot.destroy();
  };
}

/** Line series of the sampled runs' rows (states or inputs): [xs, ...per run and component]. */
function trajectoryData(rowsByRun, stride) {
  const longest = Math.max(0, ...rowsByRun.map((rows) => rows.length));
  const xs = [];
  for (let r = 0; r < longest; r++) xs.push(r * stride);
  const data = [xs];
  const series = [];
  rowsByRun.forEach((rows, run) => {
    const width = rows.length ? rows[0].length : 0;
    for (let i = 0; i < width; i++) {
      data.push(xs.map((_, r) => (rows[r] && Number.isFinite(rows[r][i]) ? rows[r][i] : null)));
      series.push({ run, component: i });
    }
  });
  return { data, series };
}

/** #/experiments/{id}: progress, result and the sampled trajectories. */
export function experimentView(root, id) {
  const alert = el('p', { class: 'alert', role: 'alert', hidden: true });
  const heading = el('h1', {}, 'Experiment ', el('code', {}, id));
  const status = el('div', { 'aria-live': 'polite' });
  const charts = el('div', { class: 'charts' });
  root.append(el('p', { class: 'crumbs' }, el('a', { href: '#/experiments' }, '← Experiments')),
    heading, alert, status, charts);
  let plots = [];
  let plotted = '';
  let finished = false;
  let stop = () => {};

  function draw(e) {
    const result = e.result;
    const key = JSON.stringify([e.status, result && result.runs, result && result.trajectories && result.trajectories.runs]);
    if (key === plotted) return;
    plotted = key;
    for (const plot of plots) plot.destroy();
    plots = [];
    if (!result) return;
    const bySteps = result.satisfaction_by_step || [];
    const stepsPlot = lineChart(charts, {
      name: 'satisfaction-by-step', title: 'Satisfaction by step (share of runs satisfying every constraint)',
      description: 'satisfaction against the step k', xLabel: 'step k', yLabel: 'satisfaction',
      series: [{ label: 'satisfaction', points: true }],
    });
    // satisfaction_by_step[k - 1] is the share at step k = 1..T (api/openapi.yaml).
    stepsPlot.setData([bySteps.map((_, i) => i + 1), bySteps.map((v) => (Number.isFinite(v) ? v : null))]);
    plots.push(stepsPlot);
    const trajectories = result.trajectories;
    if (trajectories && Array.isArray(trajectories.states) && trajectories.states.length > 0) {
      const stride = trajectories.stride || 1;
      const runs = trajectories.runs || trajectories.states.map((_, i) => i);
      for (const [kind, rowsByRun, symbol] of [['states', trajectories.states, 'x'], ['inputs', trajectories.inputs, 'u']]) {
        if (!Array.isArray(rowsByRun) || rowsByRun.length === 0) continue;
        const { data, series } = trajectoryData(rowsByRun, stride);
        const plot = lineChart(charts, {
          name: `trajectories-${kind}`,
          title: `Sampled ${kind === 'states' ? 'state' : 'input'} trajectories ${symbol}(k) of runs ${runs.join(', ')}` +
            (stride > 1 ? ` (every ${stride}th step)` : ''),
          description: `${series.length} lines, one per run and component`, xLabel: 'step k', yLabel: symbol,
          series: series.map((s) => ({ label: `run ${runs[s.run]} ${symbol}${s.component + 1}`, stroke: colour(s.component),
                                       dash: s.run === 0 ? undefined : [4 + 2 * s.run, 3], points: rowsByRun[0].length < 40 })),
          height: 260,
        });
        plot.setData(data);
        plots.push(plot);
      }
    } else if (e.status === 'done') {
      charts.append(el('p', { class: 'note' }, 'This result holds no sampled trajectories.'));
    }
  }

  stop = every(1000, async () => {
    if (finished) return;
    try {
      const e = await api(`/v1/experiments/${encodeURIComponent(id)}`);
      showError(alert, null);
      heading.replaceChildren('Experiment ', el('code', {}, experimentLabel(e)));
      const r = e.result;
      const rows = [['Progress', progressBar(e)], ['Runs × steps', `${e.runs} × ${e.steps}`]];
      if (r) {
        rows.push(['Satisfaction ± s.e.', plusMinus(r.satisfaction, r.standard_error)],
          ['Satisfaction by constraint', fmtVector(r.satisfaction_by_constraint)],
          ['Mean cost ± s.e.', plusMinus(r.mean_cost, r.cost_standard_error)],
          ['Failed steps', String(r.failed_steps ?? '–')],
          ['Solve time p50 / p99', `${fmt(r.solve_time_p50_ms)} / ${fmt(r.solve_time_p99_ms)} ms`]);
      }
      if (e.error) rows.push(['Error', e.error.detail || JSON.stringify(e.error)]);
      status.replaceChildren(el('dl', { id: 'experiment-summary' },
        rows.flatMap(([term, value]) => [el('dt', {}, term), el('dd', {}, value)])));
      draw(e);
      finished = !active(e.status);
    } catch (error) {
      showError(alert, error);
      if (error.status === 404) finished = true;
    }
  });
  return () => {
    stop();
    for (const plot of plots) plot.destroy();
  };
}
