// The web view (/ and /docs) in headless Chromium (Debian's, driven by
// playwright-core; no browser download) against a running drcd with tokens:
// the token form, a controller created and stepped over HTTP (curl) drawn
// point by point from its events, an experiment's progress reaching done and
// its result and trajectories, the API docs; no console error, no failed or
// foreign request. Every number checked on a chart is compared with the one
// curl sent or drcd answered. Screenshots go to the artifacts folder.
// Usage: node tests/web_view_test.mjs BASE_URL TOKEN EXAMPLES_DIR ARTIFACTS_DIR [CHROMIUM]

import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { chromium } from 'playwright-core';

const [base, token, examples, artifacts, browserPath = '/usr/bin/chromium'] = process.argv.slice(2);
if (!artifacts) {
  console.error('usage: node tests/web_view_test.mjs BASE_URL TOKEN EXAMPLES_DIR ARTIFACTS_DIR [CHROMIUM]');
  process.exit(2);
}
const started = Date.now();
const note = (message) => console.log(`web view [${((Date.now() - started) / 1000).toFixed(1)}s]: ${message}`);
class TestFailure extends Error {}
const fail = (message) => { throw new TestFailure(message); };
const waitMs = 30000;

/** curl METHOD PATH [BODY]: drcd's JSON answer, failing on an unexpected HTTP status. */
function curl(method, urlPath, body, expected = [200, 201, 202]) {
  const args = ['-sS', '-m', '60', '-X', method, '-H', `Authorization: Bearer ${token}`,
                '-w', '\n%{http_code}', `${base}${urlPath}`];
  if (body !== undefined) args.push('-H', 'Content-Type: application/json', '--data-binary', JSON.stringify(body));
  const out = execFileSync('curl', args, { encoding: 'utf8' });
  const split = out.lastIndexOf('\n');
  const code = Number(out.slice(split + 1));
  const text = out.slice(0, split);
  if (!expected.includes(code)) fail(`curl ${method} ${urlPath}: HTTP ${code}: ${text}`);
  return text ? JSON.parse(text) : null;
}

const near = (a, b) => a === b || (Number.isFinite(a) && Number.isFinite(b) && Math.abs(a - b) <= 1e-9 * Math.max(1, Math.abs(b)));
const nonNull = (series) => series.filter((v) => v !== null && v !== undefined).length;

const origin = new URL(base).origin;
const problems = [];           // console errors, page errors, failed and foreign requests
const deferred = [];           // failures reported after the remaining checks ran
let tokenSubmitted = false;
let expected401 = 0;           // the 401s before the token was typed: the way the page learns it needs one

const launchArgs = process.getuid && process.getuid() === 0 ? ['--no-sandbox'] : [];
const browser = await chromium.launch({ executablePath: browserPath, headless: true, args: launchArgs });
let exitCode = 0;
try {
  const context = await browser.newContext({ viewport: { width: 1280, height: 800 } });
  // Nothing but drcd itself: any other address is refused and reported.
  await context.route('**/*', (route) => {
    const url = route.request().url();
    if (url.startsWith(origin) || url.startsWith('data:')) return route.continue();
    problems.push(`a request outside drcd: ${url}`);
    return route.abort();
  });
  const page = await context.newPage();
  page.on('console', (message) => {
    if (message.type() !== 'error') return;
    const text = message.text();
    if (!tokenSubmitted && /status of 401/.test(text)) return;  // counted by the response handler
    problems.push(`console error: ${text}`);
  });
  page.on('pageerror', (error) => problems.push(`page error: ${error.message}`));
  page.on('response', (response) => {
    if (response.status() < 400) return;
    if (response.status() === 401 && !tokenSubmitted && new URL(response.url()).pathname.startsWith('/v1/')) {
      expected401++;
      return;
    }
    problems.push(`HTTP ${response.status()} for ${response.url()}`);
  });
  page.on('requestfailed', (request) => {
    const failure = request.failure()?.errorText || '';
    // Leaving a controller closes its event stream: that abort is the page's own.
    if (failure === 'net::ERR_ABORTED' && /\/events$/.test(new URL(request.url()).pathname)) return;
    problems.push(`request failed: ${request.method()} ${request.url()}: ${failure}`);
  });
  // page.waitForFunction, failing with what was awaited.
  const waitUntil = async (what, predicate, arg = null, timeout = waitMs) => {
    try {
      await page.waitForFunction(predicate, arg, { timeout });
    } catch (error) {
      fail(`${what} (not within ${timeout / 1000} s: ${String(error.message).split('\n')[0]})`);
    }
  };
  const readChart = (name) => page.evaluate((n) => {
    const chart = window.drcCharts && window.drcCharts[n];
    return chart ? { labels: chart.series.map((s) => s.label), data: chart.data.map((s) => Array.from(s)) } : null;
  }, name);
  const series = (chart, label) => {
    const index = chart.labels.indexOf(label);
    if (index < 0) fail(`no series "${label}" in the chart: ${chart.labels.join(', ')}`);
    return chart.data[index];
  };
  // Every chart sized to its card: each figure's uPlot root, plot area
  // (.u-wrap) and canvases within the figure's content box, and the plot area
  // as wide as that box to the pixel (a chart measured before the cards beside
  // it were laid out, or before a window resize, is wider and runs into its
  // neighbours, or narrower). [] when all fit, else what does not.
  const chartsOutsideCards = () => page.evaluate(() => {
    const wrong = [];
    const figures = [...document.querySelectorAll('figure.chart')];
    for (const figure of figures) {
      const box = figure.getBoundingClientRect();
      const style = getComputedStyle(figure);
      const left = box.left + parseFloat(style.borderLeftWidth) + parseFloat(style.paddingLeft);
      const right = box.right - parseFloat(style.borderRightWidth) - parseFloat(style.paddingRight);
      const name = figure.dataset.chart;
      const parts = [...figure.querySelectorAll('.uplot, .u-wrap, .u-wrap canvas')];
      if (parts.length < 3) wrong.push(`${name}: no uPlot chart in its figure`);
      for (const part of parts) {
        const r = part.getBoundingClientRect();
        const what = `${name} ${part.tagName.toLowerCase()}.${part.className || '-'}`;
        if (r.left < left - 0.5 || r.right > right + 0.5) {
          wrong.push(`${what} spans x ${r.left.toFixed(1)}..${r.right.toFixed(1)} outside its card's ${left.toFixed(1)}..${right.toFixed(1)}`);
        }
      }
      const wrap = figure.querySelector('.u-wrap');
      if (wrap && wrap.getBoundingClientRect().width < right - left - 1.5) {
        wrong.push(`${name}: plot ${wrap.getBoundingClientRect().width.toFixed(1)} px wide in a ${(right - left).toFixed(1)} px card`);
      }
    }
    return figures.length === 0 ? ['no chart on the page'] : wrong;
  });
  const checkChartsFit = async (what, count) => {
    let wrong = [];
    const until = Date.now() + 5000;
    for (;;) {
      wrong = await chartsOutsideCards();
      const figures = await page.locator('figure.chart').count();
      if (wrong.length === 0 && figures === count) break;
      if (Date.now() > until) {
        fail(`${what}: ${figures} charts (expected ${count}), not each inside its card:\n  ${wrong.join('\n  ')}`);
      }
      await page.waitForTimeout(100);
    }
    note(`${what}: each of the ${count} charts inside its card`);
  };
  const shot = async (name) => {
    const file = path.join(artifacts, `${name}.png`);
    await page.screenshot({ path: file });
    note(`screenshot ${file}`);
  };

  // ---- the page and the token form ---------------------------------------------
  const controllerBody = JSON.parse(fs.readFileSync(path.join(examples, 'controller-pbox.json'), 'utf8'));
  const created = curl('POST', '/v1/controllers', controllerBody);
  const id = created.id;
  note(`controller ${id} created over HTTP`);
  await page.goto(`${base}/`);
  await page.locator('#token-panel').waitFor({ state: 'visible', timeout: waitMs });
  if (expected401 < 1) fail('the token form appeared without drcd answering 401');
  const label = await page.getByLabel('Token', { exact: true }).count();
  if (label !== 1) fail('the token input has no accessible label "Token"');
  tokenSubmitted = true;
  await page.getByLabel('Token', { exact: true }).fill(token);
  await page.getByRole('button', { name: 'Use token' }).click();
  await page.locator('#token-panel').waitFor({ state: 'hidden', timeout: waitMs });
  const stored = await page.evaluate(() => sessionStorage.getItem('drc.token'));
  if (stored !== token) fail(`the token is not kept in sessionStorage: ${stored}`);
  note(`the token form appeared after ${expected401} 401(s) and took the token`);

  // ---- the page's SSE parser, on a stream cut at every byte -------------------------
  const parsed = await page.evaluate(async () => {
    const { SseParser } = await import('/web/events.js');
    const stream = ': keepalive\r\nevent: step\r\nid: 7\r\ndata: {"step": 7,\r\ndata: "x": [1, 2]}\r\n\r\n' +
                   'event: dropped\ndata: {"missed": 3}\n\n: keepalive\n\nevent: reset\rdata: {}\r\r';
    const runs = [];
    for (let cut = 0; cut <= stream.length; cut++) {
      const events = [];
      const parser = new SseParser((e) => events.push(e));
      parser.push(stream.slice(0, cut));
      parser.push(stream.slice(cut));
      parser.end();
      runs.push(JSON.stringify(events));
    }
    return runs;
  });
  const wanted = JSON.stringify([{ event: 'step', data: '{"step": 7,\n"x": [1, 2]}', id: '7' },
                                 { event: 'dropped', data: '{"missed": 3}', id: null },
                                 { event: 'reset', data: '{}', id: null }]);
  const wrong = parsed.findIndex((run) => run !== wanted);
  if (wrong >= 0) fail(`the SSE parser, the stream cut at ${wrong}: ${parsed[wrong]}, not ${wanted}`);
  note(`the page's SSE parser reads CRLF, CR and LF streams cut at each of ${parsed.length} places alike`);

  // ---- the controllers ------------------------------------------------------------
  const link = page.locator('#controllers-table a', { hasText: id });
  await link.waitFor({ timeout: waitMs });
  const listed = await page.locator(`#controllers-table .steps[data-id="${id}"]`).innerText();
  if (listed !== '0') fail(`the list shows ${listed} steps for a new controller`);
  await shot('controllers');

  // ---- one controller, live --------------------------------------------------------
  await link.click();
  await waitUntil('the controller page connected to its events', () => document.querySelector('.connection')?.dataset.state === 'open');
  await waitUntil('the state chart built from the controller event', () => window.drcCharts && window.drcCharts.state);
  const A = controllerBody.system.A;
  const B = controllerBody.system.B;
  const horizon = controllerBody.horizon;
  let x = controllerBody.initial_state.slice();
  const sent = [];
  const answers = [];
  // The plant: x+ = A x + B u + a small deterministic disturbance.
  const plantStep = (state, u, k) => state.map((_, i) =>
    A[i].reduce((s, a, j) => s + a * state[j], 0) + B[i].reduce((s, b, j) => s + b * u[j], 0) + 0.05 * Math.sin(k + i));
  const steps = 4;
  for (let k = 0; k < steps; k++) {
    const answer = curl('POST', `/v1/controllers/${id}/step`, { x });
    sent.push(x);
    answers.push(answer);
    // The chart must hold k + 1 measured points, the ones curl sent, as the step event arrives.
    await waitUntil(`step ${k} (curl) drawn: the state chart holding ${k + 1} measured points`, ([count]) => {
      const chart = window.drcCharts.state;
      return chart && chart.data[1].filter((v) => v !== null && v !== undefined).length === count;
    }, [k + 1]);
    x = plantStep(x, answer.u, k);
  }
  const checkController = async (what) => {
    const state = await readChart('state');
    if (!state) fail(`${what}: no state chart`);
    const ks = state.data[0];
    for (let i = 0; i < sent[0].length; i++) {
      const measured = series(state, `x${i + 1}(k)`);
      const nominal = series(state, `z${i + 1}(k) nominal`);
      for (let k = 0; k < sent.length; k++) {
        const at = ks.indexOf(k);
        if (at < 0) fail(`${what}: step ${k} is not on the state chart's axis`);
        if (!near(measured[at], sent[k][i])) fail(`${what}: x${i + 1}(${k}) plotted ${measured[at]}, curl sent ${sent[k][i]}`);
        if (!near(nominal[at], answers[k].nominal_state[i])) {
          fail(`${what}: z${i + 1}(${k}) plotted ${nominal[at]}, drcd answered ${answers[k].nominal_state[i]}`);
        }
      }
      if (nonNull(measured) !== sent.length) fail(`${what}: ${nonNull(measured)} measured points for ${sent.length} steps`);
      const predicted = series(state, `z${i + 1} predicted`);
      const last = answers[answers.length - 1];
      if (nonNull(predicted) !== last.predicted_nominal.length || last.predicted_nominal.length !== horizon + 1) {
        fail(`${what}: ${nonNull(predicted)} predicted points, drcd predicted ${last.predicted_nominal.length} (N = ${horizon})`);
      }
      const lastAt = ks.indexOf(last.step);
      for (let j = 0; j < last.predicted_nominal.length; j++) {
        if (!near(predicted[lastAt + j], last.predicted_nominal[j][i])) fail(`${what}: predicted z${i + 1} ${j} steps ahead`);
      }
    }
    const inputs = await readChart('inputs');
    const u1 = series(inputs, 'u1(k)');
    answers.forEach((answer, k) => {
      if (!near(u1[inputs.data[0].indexOf(k)], answer.u[0])) fail(`${what}: u1(${k}) is not drcd's ${answer.u[0]}`);
    });
    if (!series(inputs, 'u1 upper bound').every((v) => v === controllerBody.input_bounds.upper[0])) {
      fail(`${what}: the input's upper bound is not ${controllerBody.input_bounds.upper[0]}`);
    }
    // The linear constraints a.x <= b of the create body, against the state.
    for (const [index, entry] of controllerBody.constraints.entries()) {
      const chart = await readChart(`constraint-${index}`);
      if (!chart) fail(`${what}: no chart for linear constraint ${index + 1}`);
      const { a, b } = entry.constraint;
      const ax = series(chart, 'a·x(k)');
      sent.forEach((xk, k) => {
        const expected = a.reduce((s, ai, i) => s + ai * xk[i], 0);
        if (!near(ax[chart.data[0].indexOf(k)], expected)) fail(`${what}: a·x(${k}) of constraint ${index + 1} is not ${expected}`);
      });
      if (!series(chart, 'bound b').every((v) => v === b)) fail(`${what}: the bound of constraint ${index + 1} is not ${b}`);
    }
  };
  await checkController('live');
  await page.mouse.move(10, 10);
  await shot('controller-live');
  const points = await page.locator('figure[data-chart="state"]').getAttribute('data-points');
  note(`${steps} steps over HTTP drawn as they arrived (state chart: ${points} values)`);

  // A page opened mid-run draws the steps so far at once (the stream replays them), token kept.
  await page.reload();
  await waitUntil(`the reloaded page replaying the ${steps} steps so far`, ([count]) => {
    const chart = window.drcCharts && window.drcCharts.state;
    return chart && chart.data[1].filter((v) => v !== null && v !== undefined).length === count;
  }, [steps]);
  if (await page.locator('#token-panel').isVisible()) fail('the reloaded page asked for the token again');
  await checkController('reloaded');
  note('a reload replays the steps so far, with the token kept in the session');
  for (let k = steps; k < 14; k++) {
    const answer = curl('POST', `/v1/controllers/${id}/step`, { x });
    sent.push(x);
    answers.push(answer);
    x = plantStep(x, answer.u, k);
  }
  await waitUntil(`all ${sent.length} steps drawn`,
    ([count]) => window.drcCharts.state.data[1].filter((v) => v !== null).length === count, [sent.length]);
  await checkController('after 14 steps');
  const summary = await page.locator('#controller-summary').innerText();
  if (!summary.includes(`Last step k\n${sent.length - 1}`) && !summary.includes(`Last step k\t${sent.length - 1}`)) {
    fail(`the summary does not show the last step ${sent.length - 1}: ${summary}`);
  }
  await checkChartsFit('the controller view', 2 + controllerBody.constraints.filter((e) => e.constraint.type === 'linear').length);
  await page.mouse.move(10, 10);
  await shot('controller');

  // A reset over HTTP: the trajectory starts over, from the reset's state.
  const restart = [2, -1];
  curl('POST', `/v1/controllers/${id}/reset`, { initial_state: restart });
  await waitUntil('the chart cleared by the reset event',
    () => window.drcCharts.state.data[1].filter((v) => v !== null).length === 0);
  const afterReset = curl('POST', `/v1/controllers/${id}/step`, { x: restart });
  await waitUntil('the first step after the reset drawn',
    () => window.drcCharts.state.data[1].filter((v) => v !== null).length === 1);
  const restarted = await readChart('state');
  const k0 = restarted.data[0].indexOf(afterReset.step);
  if (k0 < 0 || !near(series(restarted, 'x1(k)')[k0], restart[0]) || !near(series(restarted, 'x2(k)')[k0], restart[1])) {
    fail(`after the reset the chart does not start at ${JSON.stringify(restart)}: ${JSON.stringify(restarted.data)}`);
  }
  note(`a reset over HTTP cleared the chart; the next step (k = ${afterReset.step}) drawn alone`);

  // ---- an experiment ------------------------------------------------------------------
  const experimentBody = JSON.parse(fs.readFileSync(path.join(examples, 'experiment-small.json'), 'utf8'));
  const experiment = curl('POST', '/v1/experiments', experimentBody);
  note(`experiment ${experiment.id} (${experimentBody.runs} runs of ${experimentBody.steps} steps) created over HTTP`);
  await page.goto(`${base}/#/experiments`);
  const bar = page.locator(`progress[data-id="${experiment.id}"]`);
  await bar.waitFor({ timeout: waitMs });
  const seen = new Set();
  const deadline = Date.now() + 120000;
  for (;;) {
    const status = await bar.getAttribute('data-status');
    seen.add(status);
    if (status === 'done') break;
    if (status === 'failed' || status === 'cancelled') fail(`the experiment ended ${status}`);
    if (Date.now() > deadline) fail('the experiment did not reach done on the page in 120 s');
    await page.waitForTimeout(100);
  }
  const value = await bar.evaluate((element) => element.value);
  if (value !== 1) fail(`the progress bar of a done experiment is at ${value}`);
  note(`progress bar states seen: ${[...seen].join(' -> ')}, at ${value} when done`);
  const finished = curl('GET', `/v1/experiments/${experiment.id}`);
  if (finished.status !== 'done') fail(`GET says ${finished.status} where the page says done`);
  await waitUntil('the satisfaction and cost charts of the done experiment', () => window.drcCharts.satisfaction && window.drcCharts.cost);
  const satisfaction = await readChart('satisfaction');
  const cost = await readChart('cost');
  const at = satisfaction.data[0].length - 1;  // the newest experiment is last (oldest first)
  if (!near(satisfaction.data[1][at], finished.result.satisfaction)) {
    fail(`satisfaction plotted ${satisfaction.data[1][at]}, drcd's ${finished.result.satisfaction}`);
  }
  if (!near(cost.data[1][at], finished.result.mean_cost)) fail(`mean cost plotted ${cost.data[1][at]}, drcd's ${finished.result.mean_cost}`);
  await checkChartsFit('the experiments view', 2);
  await shot('experiments');

  await page.locator('#experiments-table a', { hasText: experiment.id }).click();
  await waitUntil("the experiment's satisfaction by step chart", () => window.drcCharts['satisfaction-by-step']);
  const bySteps = await readChart('satisfaction-by-step');
  const expectedBySteps = finished.result.satisfaction_by_step;
  if (bySteps.data[1].length !== expectedBySteps.length || !bySteps.data[1].every((v, k) => near(v, expectedBySteps[k]))) {
    fail(`satisfaction by step plotted ${bySteps.data[1]}, drcd's ${expectedBySteps}`);
  }
  // satisfaction_by_step holds the steps k = 1..T.
  if (!bySteps.data[0].every((k, i) => k === i + 1)) fail(`satisfaction by step drawn at k = ${bySteps.data[0]}, not 1..T`);
  const trajectories = finished.result.trajectories;
  if (!trajectories || !Array.isArray(trajectories.states) || trajectories.states.length === 0) {
    // Checked last, so that the rest of the pages is still tested.
    deferred.push(`the finished experiment's result holds no trajectories: ${JSON.stringify(finished.result).slice(0, 300)}`);
  } else {
    await waitUntil("the experiment's trajectory chart", () => window.drcCharts['trajectories-states']);
    const drawn = await readChart('trajectories-states');
    const stride = trajectories.stride || 1;
    let lines = 0;
    trajectories.states.forEach((rows, run) => {
      for (let i = 0; i < rows[0].length; i++) {
        const line = drawn.data[1 + lines];
        lines++;
        rows.forEach((row, r) => {
          if (drawn.data[0][r] !== r * stride) fail(`trajectory row ${r} is not at step ${r * stride}`);
          if (!near(line[r], row[i])) fail(`run ${trajectories.runs[run]} x${i + 1} row ${r}: plotted ${line[r]}, drcd's ${row[i]}`);
        });
      }
    });
    if (drawn.data.length - 1 !== lines) fail(`${drawn.data.length - 1} trajectory lines for ${lines} (runs x components)`);
    if (trajectories.states.length !== Math.min(5, experimentBody.runs)) {
      fail(`${trajectories.states.length} sampled runs of ${experimentBody.runs}: the contract samples the first 5`);
    }
    note(`experiment view: satisfaction by step and ${lines} trajectory lines of runs ${trajectories.runs.join(', ')} as drcd sent them`);
  }
  const experimentCharts = 1 + (trajectories && Array.isArray(trajectories.states) && trajectories.states.length > 0 ? 2 : 0);
  await checkChartsFit('the experiment view', experimentCharts);
  await shot('experiment');
  // A narrower window: two cards a row, each wider than a third of 1280 px;
  // the charts follow their cards.
  await page.setViewportSize({ width: 900, height: 800 });
  await checkChartsFit('the experiment view at 900 px', experimentCharts);
  await page.setViewportSize({ width: 1280, height: 800 });
  await checkChartsFit('the experiment view back at 1280 px', experimentCharts);

  // ---- a deleted controller, seen live ----------------------------------------------------
  await page.goto(`${base}/#/controllers/${id}`);
  await waitUntil('the controller page connected again', () => document.querySelector('.connection')?.dataset.state === 'open');
  curl('DELETE', `/v1/controllers/${id}`, undefined, [200, 204]);
  await waitUntil('the page seeing the deleted event', () => document.querySelector('.connection')?.dataset.state === 'gone');
  const alert = await page.locator('.alert').innerText();
  if (!alert.includes('deleted')) fail(`a deleted controller's page says: ${alert}`);
  note('the controller deleted over HTTP: its page says so and stops following');

  // ---- /docs --------------------------------------------------------------------------------
  await page.goto(`${base}/docs`);
  const stepOperation = page.getByText('/v1/controllers/{id}/step', { exact: true }).first();
  await stepOperation.waitFor({ timeout: 3 * waitMs });  // Swagger UI renders 2600 lines of YAML
  await page.waitForFunction((here) => document.querySelector('.servers select')?.value === here, origin,
    { timeout: waitMs }).catch(() => {});
  const servers = await page.locator('.servers select').inputValue();
  if (!servers.startsWith(origin)) fail(`"Try it out" would call ${servers}, not this drcd ${origin}`);
  const operations = await page.locator('.opblock').count();
  if (operations < 15) fail(`/docs shows ${operations} operations`);
  note(`/docs renders ${operations} operations of api/openapi.yaml, "Try it out" on ${origin}`);
  await page.locator('#operations-tag-controllers, .opblock-tag-section').first().scrollIntoViewIfNeeded();
  await shot('docs');

  if (deferred.length > 0) fail(deferred.join('\n'));
  if (problems.length > 0) fail(`the pages reported:\n  ${problems.join('\n  ')}`);
  note('no console error, no failed or foreign request');
  note('ok');
} catch (error) {
  console.error(`FAIL: ${error instanceof TestFailure ? error.message : error.stack}`);
  if (problems.length > 0 && !(error instanceof TestFailure && error.message.startsWith('the pages reported'))) {
    console.error(`the pages also reported:\n  ${problems.join('\n  ')}`);
  }
  exitCode = 1;
} finally {
  await browser.close();
}
process.exit(exitCode);
