openapi: 3.1.0
info:
  title: drcd
  version: 0.1.0
  summary: Distributionally robust scenario optimization and tube MPC over HTTP/JSON.
  description: |
    `drcd` serves the operations of the `drc` command (tighten, solve,
    scenario-count, mmd, radius) with exactly the same request and response
    JSON, plus persistent tube-MPC controllers and closed-loop experiments.

    This file is the single source of truth for the HTTP contract. CI runs
    the daemon behind a validating proxy and fails on any request or
    response that breaks it.

    Conventions:

    - Request objects are strict: an unknown field is an error
      (`additionalProperties: false` everywhere). Numbers must be finite;
      integers may be written as `3` or `3.0`.
    - Matrices are arrays of rows; rows are never empty and all rows of one
      matrix have the same length (not expressible in JSON Schema, checked by
      the daemon with a 422 naming the row).
    - A response number that a diverged solve can make non-finite is written
      as `null` (schemas say `[number, "null"]` where that can happen).
    - Errors are `application/problem+json` (RFC 9457) with the extension
      `field`: the JSON pointer (RFC 6901) of the offending field relative to
      the request body (`""` is the whole body).
    - Status codes: 400 malformed JSON (syntax, duplicate key, nesting deeper
      than 128, a number out of double range); 401 missing or invalid bearer
      token; 404 unknown route or an object that does not exist or belongs to
      another token; 405 a known path with another method (with `Allow`);
      413 a body over the size limit (default 8 MiB, `kDefaultMaxJsonBytes`);
      415 a body that is not `application/json`; 422 valid JSON with invalid
      content (wrong type, missing or unknown field, out-of-range value,
      dimension mismatch, a size limit of the request's content, including
      an array of more than 100000 entries or a body of more than 250000
      arrays, objects and members, refused while the body is parsed; a
      non-object body is 422 at `""`); 429 a per-token quota used up
      (controllers, queued experiment runs); 503 queue full, shutting down or
      the store unavailable (with `Retry-After`); 504 the request's deadline
      passed (default 10 s); 507 the server's disk is full (nothing of the
      request was stored). A user's mistake is never a 500.
  contact:
    name: drc maintainers
    url: https://github.com/drc/drc
  license:
    name: Proprietary
    identifier: LicenseRef-drc-Proprietary
servers:
  - url: http://127.0.0.1:8080
    description: The default `--listen` address (loopback, no tokens needed to start).
security:
  - bearer: []
tags:
  - name: robust
    description: Stateless robust counterparts and DR scenario programs (same JSON as `drc`).
  - name: statistics
    description: Scenario bounds, MMD and ambiguity radii (same JSON as `drc`).
  - name: controllers
    description: Persistent tube-based stochastic MPC controllers.
  - name: experiments
    description: Closed-loop experiments run as background jobs.
  - name: operations
    description: Health, readiness, metrics and this contract.
  - name: web
    description: The web view and the rendered contract, for browsers.

paths:
  /v1/tighten:
    post:
      operationId: tighten
      summary: Robust counterpart of one uncertain constraint
      description: |
        Evaluates the robust counterpart g(x) of `C(x, xi) <= 0` over the
        scenarios at each point, and for a linear constraint returns the closed
        form `a.x <= b_tightened`. Same JSON as `drc tighten`.
      tags: [robust]
      parameters:
        - $ref: '#/components/parameters/Deadline'
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/TightenRequest'
            examples:
              kernel:
                summary: Kernel DRC on the paper's C_exp (examples/tighten-kernel.json)
                value: {"constraint": {"type": "expression", "expr": "-5 + exp(0.1*(x1 + xi1)) - x2 - xi2"}, "scenarios": [[-0.039149, 0.022618], [0.121232, -0.23717], [-0.140517, 0.15266], [-0.171888, -0.075679], [0.239272, 0.237078], [-0.181041, -0.074428], [-0.279691, -0.097178], [0.133596, -0.036039], [0.323023, -0.043615], [-0.179021, -0.004427]], "method": {"name": "kernel", "epsilon": 0.1, "grid": {"points_per_dim": 5, "margin": 0.5}}, "points": [[10, 2]]}
              linear:
                summary: Gradient regularization of a linear constraint (examples/tighten-linear.json)
                value: {"constraint": {"type": "linear", "a": [0, 1], "b": 3}, "scenarios": [[-0.039149, 0.022618], [0.121232, -0.23717], [-0.140517, 0.15266], [-0.171888, -0.075679], [0.239272, 0.237078], [-0.181041, -0.074428], [-0.279691, -0.097178], [0.133596, -0.036039], [0.323023, -0.043615], [-0.179021, -0.004427]], "method": {"name": "gradient", "epsilon": 0.1}, "points": [[10, 2]]}
      responses:
        '200':
          description: The robust values at the points (and the linear closed form).
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/TightenResponse'
              examples:
                kernel:
                  summary: Output of `drc tighten examples/tighten-kernel.json`
                  value: {"epsilon": 0.1, "method": {"epsilon": 0.1, "grid": {"margin": 0.5, "points_per_dim": 5}, "name": "kernel"}, "points": [{"argmax_scenario": 1, "certificate": {"alpha": [1.010619024657431, -0.05242965457291044, -0.2486091325946659, -9.08399081420482, -0.41248064928893646, 9.383030813804197, -0.7286270742787749, -0.6522384065369036, 0.001745865727163204, -0.592173055754283], "bandwidth": 0.30804513282309787, "f0": -3.306165136083385, "rkhs_norm": 0.9996013141515245, "support_points": [[-0.039149, 0.022618], [0.121232, -0.23717], [-0.140517, 0.15266], [-0.171888, -0.075679], [0.239272, 0.237078], [-0.181041, -0.074428], [-0.279691, -0.097178], [0.133596, -0.036039], [0.323023, -0.043615], [-0.179021, -0.004427], [-0.779691, -0.73717], [-0.779691, -0.368608], [-0.779691, -4.599999999999049e-05], [-0.779691, 0.36851599999999995], [-0.779691, 0.737078], [-0.3790125, -0.73717], [-0.3790125, -0.368608], [-0.3790125, -4.599999999999049e-05], [-0.3790125, 0.36851599999999995], [-0.3790125, 0.737078], [0.021666000000000074, -0.73717], [0.021666000000000074, -0.368608], [0.021666000000000074, -4.599999999999049e-05], [0.021666000000000074, 0.36851599999999995], [0.021666000000000074, 0.737078], [0.4223445, -0.73717], [0.4223445, -0.368608], [0.4223445, -4.599999999999049e-05], [0.4223445, 0.36851599999999995], [0.4223445, 0.737078], [0.8230230000000001, -0.73717], [0.8230230000000001, -0.368608], [0.8230230000000001, -4.599999999999049e-05], [0.8230230000000001, 0.36851599999999995], [0.8230230000000001, 0.737078]]}, "gradient": [0.2779999788855101, -0.9999999999999999], "regularizer": 0.09996013143541971, "robust_value": -3.911433200535592, "satisfied": true, "scenario_value": -4.0113933319710116, "x": [10.0, 2.0]}], "scenario_count": 10}
                linear:
                  summary: Output of `drc tighten examples/tighten-linear.json`
                  value: {"epsilon": 0.1, "linear": {"a": [0.0, 1.0], "b_tightened": 2.662922}, "method": {"epsilon": 0.1, "name": "gradient"}, "points": [{"argmax_scenario": 4, "gradient": [0.0, 1.0], "regularizer": 0.1, "robust_value": -0.662922, "satisfied": true, "scenario_value": -0.762922, "x": [10.0, 2.0]}], "scenario_count": 10}
        '400':
          $ref: '#/components/responses/MalformedJson'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '413':
          $ref: '#/components/responses/PayloadTooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          $ref: '#/components/responses/InvalidContent'
        '500':
          $ref: '#/components/responses/Internal'
        '503':
          $ref: '#/components/responses/Overloaded'
        '504':
          $ref: '#/components/responses/DeadlineExceeded'

  /v1/solve:
    post:
      operationId: solve
      summary: Solve a distributionally robust scenario program
      description: |
        Minimizes the objective over box-bounded variables subject to plain and
        robust constraints with the backend `options.solver` chooses (the SQP,
        Ipopt, or by default the SQP with Ipopt as its fallback); `solver` in
        the answer says which answered. An unsuccessful solve is a 200 with
        `status` other than `optimal`, not an error. Same JSON as `drc solve`.
      tags: [robust]
      parameters:
        - $ref: '#/components/parameters/Deadline'
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/SolveRequest'
            examples:
              gradient:
                summary: A robust program with a gradient-regularized constraint (examples/solve.json)
                value: {"variables": {"dimension": 2, "lower": [-5, -5], "upper": [5, 5]}, "objective": {"expr": "(x1 - 2)^2 + (x2 - 1)^2"}, "constraints": [{"constraint": {"type": "expression", "expr": "exp(0.5*(x1 + xi1)) + x2 + xi2 - 3"}, "scenarios": [[-0.039149, 0.022618], [0.121232, -0.23717], [-0.140517, 0.15266], [-0.171888, -0.075679], [0.239272, 0.237078], [-0.181041, -0.074428], [-0.279691, -0.097178], [0.133596, -0.036039], [0.323023, -0.043615], [-0.179021, -0.004427]], "method": {"name": "gradient", "epsilon": 0.1}}]}
      responses:
        '200':
          description: The solver's verdict and the solution.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SolveResponse'
              examples:
                gradient:
                  summary: Output of `drc solve examples/solve.json`
                  value: {"constraints": [{"robust_value": -4.28817728548303e-09, "satisfied": true, "slack": 4.28817728548303e-09}], "iterations": 11, "objective": 0.7858873032032541, "solve_time_ms": 13.111611, "status": "optimal", "x": [1.333372364271133, 0.41562435156331584], "solver": "sqp", "kkt_residual": 2.1e-09}
        '400':
          $ref: '#/components/responses/MalformedJson'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '413':
          $ref: '#/components/responses/PayloadTooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          $ref: '#/components/responses/InvalidContent'
        '500':
          $ref: '#/components/responses/Internal'
        '503':
          $ref: '#/components/responses/Overloaded'
        '504':
          $ref: '#/components/responses/DeadlineExceeded'

  /v1/scenario-count:
    post:
      operationId: scenarioCount
      summary: Number of scenarios for a level and confidence
      description: |
        The simplified bound `2/(1-p) ((d-1) ln 2 - ln beta)` (as a real and
        rounded up) and the exact Campi-Garatti count. Same JSON as
        `drc scenario-count`.
      tags: [statistics]
      parameters:
        - $ref: '#/components/parameters/Deadline'
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/ScenarioCountRequest'
            examples:
              paper:
                summary: p = 0.85, beta = 0.15, d = 2 (examples/scenario-count.json)
                value: {"level": 0.85, "beta": 0.15, "dimension": 2}
      responses:
        '200':
          description: The scenario counts (simplified bound as a real and rounded up, and the exact count).
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ScenarioCountResponse'
              examples:
                paper:
                  summary: Output of `drc scenario-count examples/scenario-count.json`
                  value: {"exact": 22, "simplified": 35, "simplified_bound": 34.53689553927769}
        '400':
          $ref: '#/components/responses/MalformedJson'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '413':
          $ref: '#/components/responses/PayloadTooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          $ref: '#/components/responses/InvalidContent'
        '503':
          $ref: '#/components/responses/Overloaded'
        '504':
          $ref: '#/components/responses/DeadlineExceeded'

  /v1/mmd:
    post:
      operationId: mmd
      summary: Unbiased MMD between two samples
      description: |
        The unbiased U-statistic estimate of MMD^2 with a Gaussian kernel
        (bandwidth by the median heuristic when absent). Same JSON as `drc mmd`.
      tags: [statistics]
      parameters:
        - $ref: '#/components/parameters/Deadline'
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/MmdRequest'
            examples:
              shifted:
                summary: Two small samples (examples/mmd.json)
                value: {"x": [[-0.039149, 0.022618], [0.121232, -0.23717], [-0.140517, 0.15266], [-0.171888, -0.075679], [0.239272, 0.237078]], "y": [[0.318959, -0.074428], [0.22030899999999998, -0.097178], [0.633596, -0.036039], [0.8230230000000001, -0.043615], [0.320979, -0.004427]]}
      responses:
        '200':
          description: The unbiased MMD^2 estimate, its square root and the kernel bandwidth used.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/MmdResponse'
              examples:
                shifted:
                  summary: Output of `drc mmd examples/mmd.json`
                  value: {"bandwidth": 0.39278581162002274, "mmd": 0.6825911327052602, "mmd2_unbiased": 0.46593065444785003}
        '400':
          $ref: '#/components/responses/MalformedJson'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '413':
          $ref: '#/components/responses/PayloadTooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          $ref: '#/components/responses/InvalidContent'
        '503':
          $ref: '#/components/responses/Overloaded'
        '504':
          $ref: '#/components/responses/DeadlineExceeded'

  /v1/radius:
    post:
      operationId: radius
      summary: MMD ambiguity radius (Lemma 1 or bootstrap), optionally under shift
      description: |
        `eps = sqrt(C/N) + sqrt(2 C ln(1/alpha) / N)` (Lemma 1), or with
        `"method": "bootstrap"` the (1 - alpha) quantile of the MMD between
        P_N and its resamples; plus the unbiased MMD between train and shifted
        samples when `shift` is given. Same JSON as `drc radius`.
      tags: [statistics]
      parameters:
        - $ref: '#/components/parameters/Deadline'
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/RadiusRequest'
            examples:
              shifted:
                summary: N = 34 with a shift estimate (examples/radius.json)
                value: {"n": 34, "alpha": 0.05, "kernel_bound": 1, "shift": {"train": [[-0.039149, 0.022618], [0.121232, -0.23717], [-0.140517, 0.15266], [-0.171888, -0.075679], [0.239272, 0.237078]], "test": [[0.318959, -0.074428], [0.22030899999999998, -0.097178], [0.633596, -0.036039], [0.8230230000000001, -0.043615], [0.320979, -0.004427]]}}
              bootstrap:
                summary: The bootstrap radius of 34 samples (examples/radius-bootstrap.json)
                value: {"method": "bootstrap", "alpha": 0.05, "samples": [[-0.19586, -0.036006], [0.1776, -0.267336], [0.105488, -0.096367], [0.149504, -0.049784], [-0.023111, 0.062726], [-0.086768, -0.006378], [-0.031242, 0.203627], [0.041364, -0.247293], [0.045657, 0.027548], [-0.006229, 0.189975], [0.142649, -0.228431], [0.182898, -0.080858], [-0.081432, -0.094367], [-0.039788, 0.093794], [-0.20006, -0.045086], [-0.134086, -0.066413], [-0.100654, 0.052166], [0.078795, -0.181496], [-0.002245, -0.274073], [-0.014411, 0.073438], [-0.067119, 0.320123], [0.039578, -0.147759], [0.022809, -0.135323], [0.043272, -0.048833], [-0.02397, -0.419929], [-0.146376, 0.080384], [0.081907, 0.088194], [0.012732, 0.125072], [0.115008, 0.05279], [0.145015, 0.1115], [-0.08966, 0.059785], [0.120952, -0.045081], [-0.312045, -0.062556], [0.020385, -0.388914]], "resamples": 200, "seed": 1}
      responses:
        '200':
          description: The radius and its terms.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/RadiusResponse'
              examples:
                shifted:
                  summary: Output of `drc radius examples/radius.json`
                  value: {"concentration": 0.591283703391329, "epsilon": 1.2938942941839735, "method": "lemma1", "shift_mmd": 0.7026105907926445}
                bootstrap:
                  summary: Output of `drc radius examples/radius-bootstrap.json`
                  value: {"bandwidth": 0.24051464023007, "concentration": 0.16253935450049012, "epsilon": 0.16253935450049012, "method": "bootstrap", "resamples": 200, "shift_mmd": 0.0}
        '400':
          $ref: '#/components/responses/MalformedJson'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '413':
          $ref: '#/components/responses/PayloadTooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          $ref: '#/components/responses/InvalidContent'
        '503':
          $ref: '#/components/responses/Overloaded'
        '504':
          $ref: '#/components/responses/DeadlineExceeded'

  /v1/controllers:
    post:
      operationId: createController
      summary: Create a persistent tube MPC controller
      description: |
        Solves the DARE (gain K, terminal weight P), samples or takes the error
        scenarios, precomputes the tightenings and stores the controller. The
        offline work runs on the worker pool. The controller belongs to the
        calling token.
      tags: [controllers]
      parameters:
        - $ref: '#/components/parameters/Deadline'
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/ControllerCreateRequest'
            examples:
              pExp:
                $ref: '#/components/examples/ControllerCreatePExp'
      responses:
        '201':
          description: The controller was created.
          headers:
            Location:
              $ref: '#/components/headers/Location'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Controller'
              examples:
                pExp:
                  $ref: '#/components/examples/ControllerPExp'
        '400':
          $ref: '#/components/responses/MalformedJson'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '413':
          $ref: '#/components/responses/PayloadTooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          $ref: '#/components/responses/InvalidContent'
        '429':
          $ref: '#/components/responses/QuotaExceeded'
        '500':
          $ref: '#/components/responses/Internal'
        '503':
          $ref: '#/components/responses/Overloaded'
        '504':
          $ref: '#/components/responses/DeadlineExceeded'
        '507':
          $ref: '#/components/responses/InsufficientStorage'
    get:
      operationId: listControllers
      summary: List the caller's controllers
      description: Every controller that belongs to the calling token, oldest first.
      tags: [controllers]
      responses:
        '200':
          description: The caller's controllers.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ControllerList'
              examples:
                one:
                  summary: One controller
                  value:
                    controllers:
                      - id: c-7f3a9e
                        gain_K: [[-0.43448324327595583, -1.0284659329503845]]
                        terminal_P: [[2.3671014909478774, 1.1180339887498945], [1.1180339887498945, 2.5874829273253335]]
                        scenario_count: 34
                        state_dimension: 2
                        input_dimension: 1
                        horizon: 10
                        step: 0
                        nominal_state: [10, 0]
        '401':
          $ref: '#/components/responses/Unauthorized'
        '503':
          $ref: '#/components/responses/Overloaded'

  /v1/controllers/{id}:
    parameters:
      - $ref: '#/components/parameters/ControllerId'
    get:
      operationId: getController
      summary: Show one controller
      description: The controller's gains, sizes and current step k and nominal state z(k).
      tags: [controllers]
      responses:
        '200':
          description: The controller, with its current step k and nominal state z(k).
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Controller'
              examples:
                pExp:
                  $ref: '#/components/examples/ControllerPExpAfterStep'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '503':
          $ref: '#/components/responses/Overloaded'
    delete:
      operationId: deleteController
      summary: Delete one controller
      description: Removes the controller and its stored state for good.
      tags: [controllers]
      responses:
        '204':
          description: The controller and its stored state are gone; no body.
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '503':
          $ref: '#/components/responses/Overloaded'
        '507':
          $ref: '#/components/responses/InsufficientStorage'

  /v1/controllers/{id}/events:
    parameters:
      - $ref: '#/components/parameters/ControllerId'
    get:
      operationId: controllerEvents
      summary: The controller's live steps (server-sent events)
      description: |
        A `text/event-stream` (server-sent events) that stays open. The first
        event, `controller`, is the Controller with `body`, the controller
        object it was created from. Then, oldest first, the steps this daemon
        took on it since its last reset (at most the last 256), and from then
        on every step as it is taken, over HTTP or DDS: `step` events (`id:`
        the step's k) whose data is the StepResponse plus `x`, the measured
        state. `reset` carries the Controller after a reset (the trajectory
        starts over); `deleted` ends the stream; `dropped` ({"missed": n})
        says that this reader was too slow and n events were discarded
        before it read them. A `: keepalive` comment comes every 15 s
        without events. Each event's data is one line of JSON.

        A slow or vanished reader never holds up a step: the daemon buffers a
        bounded number of events per controller and each reader skips what
        it missed. With several replicas on one store, a stream shows the
        steps its replica applied. Browsers' EventSource cannot send a bearer
        token; read the stream with fetch(). At most `--max-event-streams`
        (default 16) streams are open at once: beyond, 503 with Retry-After.
      tags: [controllers]
      responses:
        '200':
          description: The event stream (until the controller is deleted or the client leaves).
          content:
            text/event-stream:
              schema:
                type: string
                description: >-
                  Server-sent events: `event: controller|step|reset|deleted|dropped`, an optional `id:` (k of a
                  step) and one `data:` line of JSON, each followed by a blank line.
              examples:
                first:
                  summary: The first two events of a controller that took one step
                  value: |+
                    event: controller
                    data: {"id":"c1","step":1,"body":{}}

                    event: step
                    id: 0
                    data: {"step":0,"x":[10,0],"u":[-3.2]}

        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '503':
          $ref: '#/components/responses/Overloaded'

  /v1/controllers/{id}/step:
    parameters:
      - $ref: '#/components/parameters/ControllerId'
    post:
      operationId: stepController
      summary: One control step at a measured state
      description: |
        Solves the tube MPC problem at measurement x(k) and nominal z(k),
        applies `u = K (x - z) + v_0`, stores z(k+1) = z_1 and k + 1 durably,
        then answers. A failed solve is a 200 with `status` other than
        `optimal` and `fallback: true` (the shifted previous plan), never an
        error; in real-time mode (`options.real_time_iterations` > 0) a
        feasible last iterate is applied with `status: iteration_limit` and
        `fallback: false`. Steps of one controller run in order.
      tags: [controllers]
      parameters:
        - $ref: '#/components/parameters/Deadline'
        - $ref: '#/components/parameters/IdempotencyKey'
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/StepRequest'
            examples:
              first:
                summary: The first measurement x(0) = (10, 0)
                value:
                  x: [10, 0]
      responses:
        '200':
          description: The control action and the plan.
          headers:
            Idempotent-Replayed:
              $ref: '#/components/headers/IdempotentReplayed'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/StepResponse'
              examples:
                first:
                  $ref: '#/components/examples/StepPExp'
        '400':
          $ref: '#/components/responses/MalformedJson'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '413':
          $ref: '#/components/responses/PayloadTooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          $ref: '#/components/responses/InvalidContent'
        '500':
          $ref: '#/components/responses/Internal'
        '503':
          $ref: '#/components/responses/Overloaded'
        '504':
          $ref: '#/components/responses/DeadlineExceeded'
        '507':
          $ref: '#/components/responses/InsufficientStorage'

  /v1/controllers/{id}/reset:
    parameters:
      - $ref: '#/components/parameters/ControllerId'
    post:
      operationId: resetController
      summary: Start a controller again from a state
      description: Sets z(0) = x(0) = `initial_state` and k = 0; the scenarios and gains stay.
      tags: [controllers]
      parameters:
        - $ref: '#/components/parameters/IdempotencyKey'
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/ResetRequest'
            examples:
              again:
                summary: Back to (10, 0)
                value:
                  initial_state: [10, 0]
      responses:
        '200':
          description: The controller after the reset.
          headers:
            Idempotent-Replayed:
              $ref: '#/components/headers/IdempotentReplayed'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Controller'
              examples:
                pExp:
                  $ref: '#/components/examples/ControllerPExp'
        '400':
          $ref: '#/components/responses/MalformedJson'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '413':
          $ref: '#/components/responses/PayloadTooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          $ref: '#/components/responses/InvalidContent'
        '503':
          $ref: '#/components/responses/Overloaded'
        '507':
          $ref: '#/components/responses/InsufficientStorage'

  /v1/experiments:
    post:
      operationId: createExperiment
      summary: Start a closed-loop experiment
      description: |
        Queues R independent runs of T steps of the controller against the
        plant `x+ = (A + lambda D) x + B_p u + w_p`. Runs are computed in
        chunks on the worker pool behind interactive work; poll the
        experiment for progress and (partial) results.
      tags: [experiments]
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/ExperimentCreateRequest'
            examples:
              kernel:
                $ref: '#/components/examples/ExperimentCreateKernel'
      responses:
        '202':
          description: Accepted and queued.
          headers:
            Location:
              $ref: '#/components/headers/Location'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Experiment'
              examples:
                queued:
                  $ref: '#/components/examples/ExperimentQueued'
        '400':
          $ref: '#/components/responses/MalformedJson'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '413':
          $ref: '#/components/responses/PayloadTooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          $ref: '#/components/responses/InvalidContent'
        '429':
          $ref: '#/components/responses/QuotaExceeded'
        '503':
          $ref: '#/components/responses/Overloaded'
        '507':
          $ref: '#/components/responses/InsufficientStorage'
    get:
      operationId: listExperiments
      summary: List the caller's experiments
      description: Every experiment that belongs to the calling token, oldest first.
      tags: [experiments]
      responses:
        '200':
          description: The caller's experiments.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ExperimentList'
              examples:
                two:
                  summary: A finished and a queued experiment
                  value:
                    experiments:
                      - id: e-0a9b11
                        status: done
                        progress: 1
                        runs: 2
                        runs_done: 2
                        steps: 5
                        result:
                          runs: 2
                          steps: 5
                          satisfaction: 0.5
                          standard_error: 0.09999999999999998
                          satisfaction_by_constraint: [0.9, 0.6]
                          satisfaction_by_step: [1, 0.5, 0.5, 0, 0.5]
                          mean_cost: 393.56367677393746
                          cost_standard_error: 2.4917586410377908
                          failed_steps: 0
                          solve_time_p50_ms: 436.609696
                          solve_time_p99_ms: 1434.125691
                      - id: e-51c2d0
                        status: queued
                        progress: 0
                        runs: 5
                        runs_done: 0
                        steps: 20
        '401':
          $ref: '#/components/responses/Unauthorized'
        '503':
          $ref: '#/components/responses/Overloaded'

  /v1/experiments/{id}:
    parameters:
      - $ref: '#/components/parameters/ExperimentId'
    get:
      operationId: getExperiment
      summary: Progress and results of one experiment
      description: |
        `result` aggregates the runs finished so far: partial while
        `running`, final when `done`; absent while `queued` or when no run
        has finished.
      tags: [experiments]
      responses:
        '200':
          description: The experiment.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Experiment'
              examples:
                running:
                  $ref: '#/components/examples/ExperimentRunning'
                done:
                  $ref: '#/components/examples/ExperimentDone'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '503':
          $ref: '#/components/responses/Overloaded'
    delete:
      operationId: cancelExperiment
      summary: Cancel one experiment
      description: |
        Cancels a queued or running experiment (its status becomes
        `cancelled`, the runs finished so far stay in `result`); a finished
        experiment is returned unchanged.
      tags: [experiments]
      responses:
        '200':
          description: The experiment after the cancellation.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Experiment'
              examples:
                cancelled:
                  $ref: '#/components/examples/ExperimentCancelled'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '503':
          $ref: '#/components/responses/Overloaded'
        '507':
          $ref: '#/components/responses/InsufficientStorage'

  /healthz:
    get:
      operationId: health
      summary: Liveness
      description: 200 while the process serves HTTP. Needs no token.
      tags: [operations]
      security: []
      responses:
        '200':
          description: Alive, with the daemon's version.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Health'
              examples:
                ok:
                  summary: Alive
                  value:
                    status: ok
                    version: 0.1.0

  /readyz:
    get:
      operationId: ready
      summary: Readiness
      description: |
        200 when the store is open, at least one worker is alive and, with
        DDS on, the DDS participant is alive; 503 (for example while
        starting or shutting down) otherwise. `dds` tells the DDS endpoint's
        domain and its matched plants. Needs no token.
      tags: [operations]
      security: []
      responses:
        '200':
          description: Ready to serve.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Readiness'
              examples:
                ready:
                  summary: Two workers, an empty queue, DDS on loopback with one plant
                  value:
                    status: ready
                    workers: 2
                    workers_alive: 2
                    queue_depth: 0
                    queue_capacity: 64
                    dds:
                      enabled: true
                      domain: 0
                      participant: alive
                      config: loopback
                      control_subscribers: 1
                      state_publishers: 1
                      waiting_measurements: 0
        '503':
          $ref: '#/components/responses/NotReady'

  /metrics:
    get:
      operationId: metrics
      summary: Prometheus metrics
      description: |
        Prometheus text exposition format 0.0.4: requests by route and code,
        latency histograms, solve time, queue depth, workers alive and
        restarted, controllers. Needs no token.
      tags: [operations]
      security: []
      responses:
        '200':
          description: The metrics in Prometheus text format (durations in seconds, as Prometheus names them).
          content:
            text/plain; version=0.0.4:
              schema:
                type: string
              examples:
                sample:
                  summary: An excerpt
                  value: |
                    # HELP drcd_requests_total HTTP requests by route and status code.
                    # TYPE drcd_requests_total counter
                    drcd_requests_total{route="/v1/tighten",code="200"} 3
                    # HELP drcd_queue_depth Requests waiting for a worker.
                    # TYPE drcd_queue_depth gauge
                    drcd_queue_depth 0

  /v1/openapi.yaml:
    get:
      operationId: getOpenApi
      summary: This contract
      description: The `api/openapi.yaml` the daemon was built with, byte for byte.
      tags: [operations]
      responses:
        '200':
          description: This OpenAPI document (YAML), byte for byte as built in.
          content:
            application/yaml:
              schema:
                type: string
              examples:
                head:
                  summary: Its first line
                  value: "openapi: 3.1.0\n"
        '401':
          $ref: '#/components/responses/Unauthorized'

  /:
    get:
      operationId: webView
      summary: The web view
      description: >-
        The browser page of this daemon (its files are compiled into drcd, no CDN): the controllers with their last
        steps, one controller's state, nominal tube and inputs against its constraints as steps arrive, and the
        experiments with their progress and results. Needs no token; the page asks for one when the API answers 401
        and keeps it for the browser session.
      tags: [web]
      security: []
      responses:
        '200':
          description: The page.
          content:
            text/html:
              schema:
                type: string
                description: An HTML document.
              examples:
                page:
                  summary: The document's start
                  value: "<!doctype html>"

  /docs:
    get:
      operationId: apiDocs
      summary: This contract, rendered
      description: >-
        Swagger UI (served by drcd from its own files) on `/v1/openapi.yaml`. Needs no token; trying an operation
        that needs one asks for it.
      tags: [web]
      security: []
      responses:
        '200':
          description: The page.
          content:
            text/html:
              schema:
                type: string
                description: An HTML document.
              examples:
                page:
                  summary: The document's start
                  value: "<!doctype html>"

  /web/{asset}:
    parameters:
      - name: asset
        in: path
        required: true
        description: A file of the web view or of /docs, e.g. `app.js` or `swagger-ui.css`.
        schema:
          type: string
    get:
      operationId: webAsset
      summary: A file of the web view
      description: >-
        The scripts, styles and libraries of `/` and `/docs`, compiled into drcd (`web/manifest.txt`). Needs no token.
      tags: [web]
      security: []
      responses:
        '200':
          description: The file, with the media type of its extension.
          content:
            text/javascript:
              schema:
                type: string
                description: A script.
              examples:
                page:
                  summary: A script's start
                  value: "'use strict';"
            text/css:
              schema:
                type: string
                description: A style sheet.
              examples:
                page:
                  summary: A style sheet's start
                  value: ":root { color-scheme: light dark; }"
            text/html:
              schema:
                type: string
                description: An HTML document.
              examples:
                page:
                  summary: The document's start
                  value: "<!doctype html>"
        '404':
          $ref: '#/components/responses/NotFound'

components:
  securitySchemes:
    bearer:
      type: http
      scheme: bearer
      description: |
        A token from the daemon's `--tokens` file (one per line). Objects
        (controllers, experiments) belong to the token that created them;
        other tokens get 404 for them.

  parameters:
    Deadline:
      name: Drc-Deadline-Ms
      in: header
      required: false
      description: |
        This request's deadline in milliseconds from its arrival, overriding
        the daemon's default (10 s). When it passes the request gets 504 and
        its running solve is stopped. At most the daemon's
        `--max-deadline-ms` (default 60000); a larger value is 422 at
        `/headers/drc-deadline-ms`.
      schema:
        type: integer
        minimum: 1
        maximum: 3600000
      example: 2000
    ControllerId:
      name: id
      in: path
      required: true
      description: The controller's id, as returned by createController.
      schema:
        $ref: '#/components/schemas/Id'
    ExperimentId:
      name: id
      in: path
      required: true
      description: The experiment's id, as returned by createExperiment.
      schema:
        $ref: '#/components/schemas/Id'
    IdempotencyKey:
      name: Idempotency-Key
      in: header
      required: false
      description: |
        Makes the request safe to repeat (after a dropped connection, a
        timeout, a daemon restart): its answer is stored durably with the
        state it produced, and a repeat with the same key and the same body
        gets that stored answer (same status and body, with
        `Idempotent-Replayed: true`) instead of a second step. The same key
        with another body is a 422 at `/headers/idempotency-key`. Keys are
        per controller; the newest 32 of each controller are kept.
      schema:
        type: string
        minLength: 1
        maxLength: 64
        pattern: '^[A-Za-z0-9._~-]{1,64}$'
      example: step-0007

  headers:
    Location:
      required: true
      description: The URL path of the created object.
      schema:
        type: string
        format: uri-reference
    RetryAfter:
      required: true
      description: Seconds after which a retry may succeed.
      schema:
        type: integer
        minimum: 0
    IdempotentReplayed:
      required: false
      description: '`true` when this is the stored answer of an earlier request with the same Idempotency-Key (no step was taken now).'
      schema:
        type: string
        enum: ['true']
    WwwAuthenticate:
      required: true
      description: 'The challenge: `Bearer` (RFC 6750), with `error="invalid_token"` for a wrong token.'
      schema:
        type: string
        pattern: '^Bearer( |$)'

  responses:
    MalformedJson:
      description: >-
        The body is not one strict JSON document, or (type malformed-request)
        the HTTP framing was refused before routing, e.g. two Content-Length
        fields; the connection is then closed.
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
          examples:
            syntax:
              summary: A syntax error
              value:
                type: urn:drc:problem:malformed-json
                title: Malformed JSON
                status: 400
                detail: "malformed JSON at byte 12: syntax error while parsing object - unexpected '}'; expected string literal"
                field: ''
            duplicate:
              summary: A repeated key
              value:
                type: urn:drc:problem:malformed-json
                title: Malformed JSON
                status: 400
                detail: duplicate field
                field: /method/epsilon
            framing:
              summary: A request smuggling shape
              value:
                type: urn:drc:problem:malformed-request
                title: Malformed request
                status: 400
                detail: more than one Content-Length field
                field: /headers/content-length
    Unauthorized:
      description: No bearer token, or one the daemon does not know.
      headers:
        WWW-Authenticate:
          $ref: '#/components/headers/WwwAuthenticate'
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
          examples:
            missing:
              summary: No Authorization header
              value:
                type: urn:drc:problem:unauthorized
                title: Unauthorized
                status: 401
                detail: a valid bearer token is required
    NotFound:
      description: No such route or object, or the object belongs to another token.
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
          examples:
            controller:
              summary: An unknown controller
              value:
                type: urn:drc:problem:not-found
                title: Not found
                status: 404
                detail: no controller c-unknown
    PayloadTooLarge:
      description: The body exceeds the daemon's size limit (default 8 MiB).
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
          examples:
            big:
              summary: A 9 MiB body
              value:
                type: urn:drc:problem:payload-too-large
                title: Payload too large
                status: 413
                detail: JSON text of 9437184 bytes exceeds the limit of 8388608 bytes
    UnsupportedMediaType:
      description: The body is not sent as `application/json`.
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
          examples:
            text:
              summary: text/plain sent
              value:
                type: urn:drc:problem:unsupported-media-type
                title: Unsupported media type
                status: 415
                detail: the body must be application/json
    InvalidContent:
      description: |
        Valid JSON whose content is wrong: a wrong type, a missing or unknown
        field, an out-of-range value, a dimension mismatch, a non-finite
        number, or a content size limit. `field` points at the culprit.
        Type `urn:drc:problem:resource-limit` when the request's estimated
        solver working set exceeds 1 GiB (`api::kMaxWorkingSetBytes`);
        `field` is then the size that contributes most (`/horizon`,
        `/scenarios/count`, `/scenarios`, `/constraints/i/scenarios`,
        `/variables/dimension`).
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
          examples:
            enum:
              summary: An unknown constraint type
              value:
                type: urn:drc:problem:invalid-argument
                title: Invalid request
                status: 422
                detail: must be one of linear, expression, svm, mlp
                field: /constraint/type
            unknown:
              summary: A misspelt field
              value:
                type: urn:drc:problem:invalid-argument
                title: Invalid request
                status: 422
                detail: unknown field
                field: /method/epsilonn
            limit:
              summary: Too many scenarios
              value:
                type: urn:drc:problem:resource-limit
                title: Request too large
                status: 422
                detail: the number of rows exceeds the limit of 10000
                field: /scenarios
            parse_limit:
              summary: An array longer than any the request model holds
              value:
                type: urn:drc:problem:resource-limit
                title: Request too large
                status: 422
                detail: has more than 100000 entries
                field: /scenarios
    Internal:
      description: A failure that is not the caller's (a bug, a worker that died twice).
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
          examples:
            kernel:
              summary: The kernel majorant could not be solved
              value:
                type: urn:drc:problem:internal
                title: Internal error
                status: 500
                detail: the kernel majorant solve ended numerical_error
                field: /points/0
    Overloaded:
      description: The queue is full, the daemon is shutting down or its store is unavailable (busy, out of memory, an I/O error other than a full disk); retry after `Retry-After` seconds.
      headers:
        Retry-After:
          $ref: '#/components/headers/RetryAfter'
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
          examples:
            full:
              summary: Queue full
              value:
                type: urn:drc:problem:overloaded
                title: Service overloaded
                status: 503
                detail: the queue of 64 requests is full
    NotReady:
      description: Not ready (starting, shutting down, no worker alive, store not open).
      headers:
        Retry-After:
          $ref: '#/components/headers/RetryAfter'
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
          examples:
            starting:
              summary: No worker alive yet
              value:
                type: urn:drc:problem:unavailable
                title: Not ready
                status: 503
                detail: no worker is alive
    QuotaExceeded:
      description: |
        The calling token holds as much as its quota allows
        (`--max-controllers` controllers, `--max-experiment-runs` unfinished
        experiment runs); `field` names the request field when one applies.
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
          examples:
            controllers:
              summary: Too many controllers
              value:
                type: urn:drc:problem:quota-exceeded
                title: Quota exceeded
                status: 429
                detail: the quota of 1000 controllers per token is used up; delete one first
            runs:
              summary: Too many queued runs
              value:
                type: urn:drc:problem:quota-exceeded
                title: Quota exceeded
                status: 429
                detail: the token has 99990 queued experiment runs; 20 more would exceed its quota of 100000; wait for them or cancel some
                field: /runs
    InsufficientStorage:
      description: |
        The server's disk (or database) is full: nothing of this request was
        stored, and what was acknowledged before is kept. Not the caller's
        fault; a repeat succeeds once the operator frees room.
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
          examples:
            full:
              summary: Disk full
              value:
                type: urn:drc:problem:insufficient-storage
                title: Insufficient storage
                status: 507
                detail: 'store ./drcd-data/drcd.sqlite3: step [COMMIT]: database or disk is full (sqlite code 13)'
    DeadlineExceeded:
      description: The request's deadline passed before an answer; its solve was stopped.
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
          examples:
            late:
              summary: Over the default 10 s
              value:
                type: urn:drc:problem:deadline-exceeded
                title: Deadline exceeded
                status: 504
                detail: the deadline of 10000 ms passed

  examples:
    ControllerCreatePExp:
      summary: The P-exp controller (examples/controller-pexp.json) with Kernel DRC (34 sampled error scenarios)
      value:
        system:
          A: [[1, 1], [0, 1]]
          B: [[0.5], [1]]
        cost:
          Q: [[1, 0], [0, 1]]
          R: [[1]]
        horizon: 10
        constraints:
          - constraint:
              type: expression
              expr: -5 + exp(0.1*(x1 + xi1)) - x2 - xi2
            method:
              name: kernel
              epsilon: 0.1
        input_bounds:
          lower: [-10]
          upper: [10]
        noise:
          covariance: [[0.1, 0], [0, 0.1]]
        scenarios:
          count: 34
        initial_state: [10, 0]
        seed: 1
    ControllerPExp:
      summary: A new controller (its gain and terminal cost from the discrete Riccati equation of the P-exp system)
      value:
        id: c-7f3a9e
        gain_K: [[-0.43448324327595583, -1.0284659329503845]]
        terminal_P: [[2.3671014909478774, 1.1180339887498945], [1.1180339887498945, 2.5874829273253335]]
        scenario_count: 34
        state_dimension: 2
        input_dimension: 1
        horizon: 10
        step: 0
        nominal_state: [10, 0]
    ControllerPExpAfterStep:
      summary: The same controller after one step
      value:
        id: c-7f3a9e
        gain_K: [[-0.43448324327595583, -1.0284659329503845]]
        terminal_P: [[2.3671014909478774, 1.1180339887498945], [1.1180339887498945, 2.5874829273253335]]
        scenario_count: 34
        state_dimension: 2
        input_dimension: 1
        horizon: 10
        step: 1
        nominal_state: [8.3, -3.4]
    StepPExp:
      summary: The first step (illustrative numbers)
      value:
        step: 0
        u: [-3.4]
        v: [-3.4]
        nominal_state: [10, 0]
        predicted_nominal:
          - [10, 0]
          - [8.3, -3.4]
          - [5.4, -2.4]
          - [3.1, -2.2]
          - [1.4, -1.2]
          - [0.5, -0.6]
          - [0.1, -0.2]
          - [0, -0.05]
          - [-0.02, 0]
          - [-0.01, 0.01]
          - [0, 0]
        status: optimal
        fallback: false
        solve_time_ms: 15.2
        iterations: 14
        objective: 276.558784802708
        solver: sqp
        kkt_residual: 3.4e-09
    ExperimentCreateKernel:
      summary: Table 1, Kernel DRC, lambda = 0.1, 5 runs of 20 steps
      value:
        system:
          A: [[1, 1], [0, 1]]
          B: [[0.5], [1]]
        cost:
          Q: [[1, 0], [0, 1]]
          R: [[1]]
        horizon: 10
        constraints:
          - constraint:
              type: expression
              expr: abs(x2 + xi2) - 3
            method:
              name: kernel
              epsilon: 0.1
          - constraint:
              type: expression
              expr: -5 + exp(0.1*(x1 + xi1)) - x2 - xi2
            method:
              name: kernel
              epsilon: 0.1
        input_bounds:
          lower: [-10]
          upper: [10]
        noise:
          covariance: [[0.1, 0], [0, 0.1]]
        scenarios:
          level: 0.85
          beta: 0.15
        initial_state: [10, 0]
        seed: 1
        plant:
          mismatch_lambda: 0.1
        runs: 5
        steps: 20
    ExperimentQueued:
      summary: Just accepted
      value:
        id: e-51c2d0
        status: queued
        progress: 0
        runs: 5
        runs_done: 0
        steps: 20
    ExperimentRunning:
      summary: Two of five runs done (partial result)
      value:
        id: e-51c2d0
        status: running
        progress: 0.4
        runs: 5
        runs_done: 2
        steps: 20
        result:
          runs: 2
          steps: 20
          satisfaction: 0.975
          standard_error: 0.025
          satisfaction_by_constraint: [1, 0.975]
          satisfaction_by_step: [1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 0.5, 1]
          mean_cost: 393.56367677393746
          cost_standard_error: 2.4917586410377908
          failed_steps: 0
          solve_time_p50_ms: 436.609696
          solve_time_p99_ms: 1434.125691
    ExperimentDone:
      summary: Finished
      value:
        id: e-0a9b11
        status: done
        progress: 1
        runs: 2
        runs_done: 2
        steps: 5
        result:
          runs: 2
          steps: 5
          satisfaction: 0.5
          standard_error: 0.09999999999999998
          satisfaction_by_constraint: [0.9, 0.6]
          satisfaction_by_step: [1, 0.5, 0.5, 0, 0.5]
          mean_cost: 393.56367677393746
          cost_standard_error: 2.4917586410377908
          failed_steps: 0
          solve_time_p50_ms: 436.609696
          solve_time_p99_ms: 1434.125691
    ExperimentCancelled:
      summary: Cancelled after one run
      value:
        id: e-51c2d0
        status: cancelled
        progress: 0.2
        runs: 5
        runs_done: 1
        steps: 20
        result:
          runs: 1
          steps: 20
          satisfaction: 1
          standard_error: 0
          satisfaction_by_constraint: [1, 1]
          satisfaction_by_step: [1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1]
          mean_cost: 391.07
          cost_standard_error: 0
          failed_steps: 0
          solve_time_p50_ms: 431.2
          solve_time_p99_ms: 1320.4

  schemas:
    # ---- building blocks -----------------------------------------------------
    Id:
      type: string
      description: An opaque object id chosen by the daemon.
      pattern: '^[A-Za-z0-9._~-]{1,128}$'
      examples: [c-7f3a9e]
    Count:
      type: integer
      description: A non-negative `int`.
      minimum: 0
      maximum: 2147483647
    PositiveInt:
      description: A positive `int` (1 to 2147483647); a count, dimensionless.
      type: integer
      minimum: 1
      maximum: 2147483647
    NonNegative:
      description: A number >= 0.
      type: number
      minimum: 0
    Positive:
      description: A number > 0.
      type: number
      exclusiveMinimum: 0
    Probability:
      type: number
      description: A probability strictly between 0 and 1.
      exclusiveMinimum: 0
      exclusiveMaximum: 1
    UnitInterval:
      description: A fraction in [0, 1], dimensionless.
      type: number
      minimum: 0
      maximum: 1
    NullableNumber:
      type: [number, 'null']
      description: A number; `null` when the solver produced a non-finite value.
    Vector:
      description: A vector of numbers (its length and unit are stated where it is used).
      type: array
      items:
        type: number
    NullableVector:
      description: A vector whose entries are `null` where the solver produced a non-finite value.
      type: array
      items:
        $ref: '#/components/schemas/NullableNumber'
    Matrix:
      type: array
      description: >-
        A matrix as the array of its rows (row-major), rows of equal, non-zero length; its dimensions and unit are
        stated where it is used.
      items:
        type: array
        minItems: 1
        items:
          type: number
    Expression:
      type: string
      description: |
        A formula over x1..xn (and xi1..xim in a constraint): `+ - * / ^`,
        unary signs, parentheses, numbers, `pi`, and exp log sqrt abs sin cos
        tan tanh sinh cosh atan pow min max. At most 4096 bytes, nesting 64,
        2048 syntax nodes (ExpressionLimits).
      minLength: 1
      maxLength: 4096
      examples: ['-5 + exp(0.1*(x1 + xi1)) - x2 - xi2']
    ScenarioMatrix:
      type: array
      description: Scenarios xi_1..xi_N, one per row (N <= 10000, m <= 64; ServiceLimits).
      minItems: 1
      maxItems: 10000
      items:
        type: array
        minItems: 1
        maxItems: 64
        items:
          type: number
    SampleMatrix:
      type: array
      description: A sample for an unbiased MMD, one point per row (2 to 10000 rows, at most 64 columns).
      minItems: 2
      maxItems: 10000
      items:
        type: array
        minItems: 1
        maxItems: 64
        items:
          type: number
    StateVector:
      type: array
      description: A vector of the state (or input) dimension, 1 to 64 entries.
      minItems: 1
      maxItems: 64
      items:
        type: number
    SmallMatrix:
      type: array
      description: A matrix of at most 64 x 64 (system, cost and noise matrices).
      minItems: 1
      maxItems: 64
      items:
        type: array
        minItems: 1
        maxItems: 64
        items:
          type: number

    # ---- constraints and methods ----------------------------------------------
    Constraint:
      description: An uncertain constraint C(x, xi) <= 0.
      oneOf:
        - $ref: '#/components/schemas/LinearConstraint'
        - $ref: '#/components/schemas/ExpressionConstraint'
        - $ref: '#/components/schemas/SvmConstraint'
        - $ref: '#/components/schemas/MlpConstraint'
      discriminator:
        propertyName: type
        mapping:
          linear: '#/components/schemas/LinearConstraint'
          expression: '#/components/schemas/ExpressionConstraint'
          svm: '#/components/schemas/SvmConstraint'
          mlp: '#/components/schemas/MlpConstraint'
    LinearConstraint:
      type: object
      description: '`a.x + g.xi - b`; an absent or empty `g` means `g = a`.'
      additionalProperties: false
      required: [type, a, b]
      properties:
        type:
          description: 'Discriminator: `linear`.'
          const: linear
        a:
          description: The coefficients a of the decision x, length n (one per entry of x); C is in the units of a.x.
          type: array
          minItems: 1
          items:
            $ref: '#/components/schemas/LinearCoefficient'
        g:
          description: >-
            The coefficients g of the uncertainty xi, length m (one per scenario column); absent or empty means g = a
            (then m = n).
          type: array
          items:
            $ref: '#/components/schemas/LinearCoefficient'
        b:
          description: The offset b of C(x, xi) = a.x + g.xi - b, in the units of C.
          type: number
    LinearCoefficient:
      type: number
      description: At most 1e150 in magnitude, so that squares and norms of `a` and `g` stay finite.
      minimum: -1.0e+150
      maximum: 1.0e+150
    ExpressionConstraint:
      type: object
      description: A formula over x1..xn and xi1..xim.
      additionalProperties: false
      required: [type, expr]
      properties:
        type:
          description: 'Discriminator: `expression`.'
          const: expression
        expr:
          description: >-
            C(x, xi) as a formula: x1..xn are the entries of the decision x, xi1..xim those of a scenario (the columns
            of `scenarios`); C <= 0 is the constraint.
          $ref: '#/components/schemas/Expression'
    SvmConstraint:
      type: object
      description: '`sum_l c_l exp(-gamma ||s_l - s||^2) + intercept` with `s = x + xi`.'
      additionalProperties: false
      required: [type, support_vectors, coefficients, gamma]
      properties:
        type:
          description: 'Discriminator: `svm`.'
          const: svm
        support_vectors:
          description: The support vectors s_l, L x n (one per row, each of the length of s = x + xi, row-major rows).
          allOf:
            - $ref: '#/components/schemas/Matrix'
          minItems: 1
        coefficients:
          description: The coefficients c_l, one per support vector (length L), in the units of C.
          type: array
          minItems: 1
          items:
            type: number
        intercept:
          description: The constant added to the kernel sum, in the units of C.
          type: number
          default: 0
        gamma:
          description: The Gaussian kernel's gamma in exp(-gamma ||s_l - s||^2), in 1 / (units of s)^2.
          $ref: '#/components/schemas/Positive'
    MlpConstraint:
      type: object
      description: A network of `s = x + xi` with a scalar output; layers chain and the last has one output.
      additionalProperties: false
      required: [type, layers]
      properties:
        type:
          description: 'Discriminator: `mlp`.'
          const: mlp
        layers:
          description: >-
            The dense layers from the input s = x + xi (the first layer's weights have one column per entry of s) to
            the scalar output C (the last layer has one row).
          type: array
          minItems: 1
          items:
            $ref: '#/components/schemas/Layer'
    Layer:
      type: object
      description: '`out = activation(weights in + bias)`; weights has one row per output.'
      additionalProperties: false
      required: [weights, bias]
      properties:
        weights:
          description: 'W, outputs x inputs: one row per output of the layer, one column per input (row-major rows).'
          allOf:
            - $ref: '#/components/schemas/Matrix'
          minItems: 1
        bias:
          description: The bias, one per row of weights (one per output of the layer).
          type: array
          minItems: 1
          items:
            type: number
        activation:
          description: Applied to every output; `identity` applies none.
          type: string
          enum: [tanh, relu, softplus, sigmoid, identity]
          default: identity
    Method:
      description: The robust counterpart to use.
      oneOf:
        - $ref: '#/components/schemas/ScenarioMethod'
        - $ref: '#/components/schemas/RegularizedMethod'
        - $ref: '#/components/schemas/KernelMethod'
      discriminator:
        propertyName: name
        mapping:
          scenario: '#/components/schemas/ScenarioMethod'
          gradient: '#/components/schemas/RegularizedMethod'
          rkhs_norm: '#/components/schemas/RegularizedMethod'
          kernel: '#/components/schemas/KernelMethod'
    ScenarioMethod:
      type: object
      description: '`max_j C(x, xi_j)`; `epsilon` is accepted and ignored.'
      additionalProperties: false
      required: [name]
      properties:
        name:
          description: 'Discriminator: `scenario` (no radius: the sampled scenarios alone).'
          const: scenario
        epsilon:
          description: Accepted for symmetry with the other methods and ignored (the scenario method has no radius).
          allOf:
            - $ref: '#/components/schemas/NonNegative'
          maximum: 1.0e+150
    RegularizedMethod:
      type: object
      description: '`gradient` (Wasserstein-1 motivated) or `rkhs_norm` (SVM constraints only) with radius `epsilon`.'
      additionalProperties: false
      required: [name, epsilon]
      properties:
        name:
          description: >-
            `gradient`: max_j C(x, xi_j) + epsilon max_j ||grad_xi C(x, xi_j)||; `rkhs_norm`: max_j C(x, xi_j) +
            epsilon ||C||_H (SVM constraints only).
          type: string
          enum: [gradient, rkhs_norm]
        epsilon:
          description: >-
            The ambiguity radius: a Wasserstein-1 distance in the units of xi for `gradient`, an MMD (in the kernel's
            RKHS norm, dimensionless) for `rkhs_norm`.
          allOf:
            - $ref: '#/components/schemas/NonNegative'
          maximum: 1.0e+150
    KernelMethod:
      type: object
      description: Kernel DRC (Corollary 4) with a Gaussian kernel; bandwidth by the median heuristic when absent.
      additionalProperties: false
      required: [name, epsilon]
      properties:
        name:
          description: 'Discriminator: `kernel`.'
          const: kernel
        epsilon:
          description: >-
            The MMD radius, in the Gaussian kernel's RKHS norm (dimensionless), at most 100: with the Gaussian kernel
            every MMD is at most sqrt(2), so larger radii describe the same ambiguity set.
          allOf:
            - $ref: '#/components/schemas/NonNegative'
          maximum: 100
        bandwidth:
          description: >-
            The Gaussian sigma, k(a, b) = exp(-||a - b||^2 / (2 sigma^2)), in the units of xi; in [1e-150, 1e150] so
            that 2 sigma^2 is a normal double.
          type: number
          minimum: 1.0e-150
          maximum: 1.0e+150
        grid:
          description: The support points beyond the scenarios at which the majorant h must dominate C.
          $ref: '#/components/schemas/Grid'
    Grid:
      type: object
      description: The support-point grid (per dimension; random points in the box for m > 3; at most 50000 points).
      additionalProperties: false
      properties:
        points_per_dim:
          description: >-
            Grid points per uncertainty dimension (for m <= 3; for m > 3, points_per_dim^3 random points in the box
            instead); a count.
          type: integer
          minimum: 2
          maximum: 64
          default: 7
        margin:
          description: >-
            How far the grid's box extends beyond the scenarios' range in every coordinate, in the units of xi. At
            most 1e150; a margin that puts a grid point where the constraint is not finite is a 422 at this field.
          type: number
          minimum: 0
          maximum: 1.0e+150
          default: 1

    # ---- tighten ----------------------------------------------------------------
    TightenRequest:
      description: >-
        POST /v1/tighten: one uncertain constraint, its scenarios, the robust method and the decisions to evaluate at.
      type: object
      additionalProperties: false
      required: [constraint, scenarios, method]
      properties:
        constraint:
          description: The uncertain constraint C(x, xi) <= 0.
          $ref: '#/components/schemas/Constraint'
        scenarios:
          description: The scenarios xi_1..xi_N, N x m (one per row), in the units of xi.
          $ref: '#/components/schemas/ScenarioMatrix'
        method:
          description: The robust counterpart g(x) to evaluate and its radius.
          $ref: '#/components/schemas/Method'
        points:
          type: array
          description: >-
            Decisions x to evaluate at, one per row (at most 10000 rows, each of the same length n <= 64), in the
            units of x; may be empty or absent.
          maxItems: 10000
          items:
            type: array
            minItems: 1
            maxItems: 64
            items:
              type: number
    TightenResponse:
      description: The robust counterpart at each requested point (and, for a linear constraint, its closed form).
      type: object
      additionalProperties: false
      required: [method, epsilon, scenario_count, points]
      properties:
        method:
          description: The method as applied, with its defaults filled in.
          $ref: '#/components/schemas/Method'
        epsilon:
          type: number
          description: >-
            The radius used (0 for `scenario`): a Wasserstein-1 distance in the units of xi for `gradient`, an MMD in
            the kernel's RKHS norm (dimensionless) for `rkhs_norm` and `kernel`.
        scenario_count:
          description: N, the number of scenarios used.
          $ref: '#/components/schemas/Count'
        linear:
          description: 'Linear constraints only: the tightened closed form `a.x <= b_tightened`.'
          $ref: '#/components/schemas/LinearTightening'
        points:
          description: One result per entry of `points`, in order.
          type: array
          items:
            $ref: '#/components/schemas/TightenPoint'
    LinearTightening:
      type: object
      description: For a linear constraint, `a.x <= b_tightened`.
      additionalProperties: false
      required: [a, b_tightened]
      properties:
        a:
          description: The decision coefficients a, length n (as in the request).
          $ref: '#/components/schemas/Vector'
        b_tightened:
          description: 'The tightened right-hand side: g(x) <= 0 exactly when a.x <= b_tightened; in the units of C.'
          type: number
        status:
          description: 'Kernel method only: how the majorant solve at x = 0 ended; as in TightenPoint.'
          $ref: '#/components/schemas/SolveStatus'
    TightenPoint:
      description: The robust counterpart g(x) at one decision x.
      type: object
      additionalProperties: false
      required: [x, scenario_value, regularizer, robust_value, satisfied, argmax_scenario, gradient]
      properties:
        x:
          description: The decision x, length n (as requested).
          $ref: '#/components/schemas/Vector'
        scenario_value:
          type: number
          description: max_j C(x, xi_j), in the units of C.
        regularizer:
          type: number
          description: 'robust_value - scenario_value: what robustness adds, in the units of C.'
        robust_value:
          type: number
          description: g(x), the robust counterpart of C at x, in the units of C.
        satisfied:
          type: boolean
          description: robust_value <= 0.
        argmax_scenario:
          allOf:
            - $ref: '#/components/schemas/Count'
          description: The 0-based scenario attaining `scenario_value`.
        gradient:
          allOf:
            - $ref: '#/components/schemas/Vector'
          description: d g / d x, length n, in units of C per unit of x.
        certificate:
          description: 'Kernel method only: the majorant h that certifies `robust_value`, checkable without the solver.'
          $ref: '#/components/schemas/KernelCertificate'
        status:
          description: |
            Kernel method only: how the majorant solve ended. When it is not
            `optimal` the point holds the constant majorant `h = max_s C(x, z_s)`
            (alpha = 0), a valid but conservative bound, instead of an error.
          $ref: '#/components/schemas/SolveStatus'
    KernelCertificate:
      type: object
      description: |
        `h = f0 + sum_l alpha_l k(xi_l, .)`; check `h(z) >= C(x, z)` at every
        support point and `max_j h(xi_j) + epsilon * rkhs_norm <= 0`.
      additionalProperties: false
      required: [f0, alpha, bandwidth, support_points, rkhs_norm]
      properties:
        f0:
          description: The constant term f0 of h, in the units of C.
          type: number
        alpha:
          allOf:
            - $ref: '#/components/schemas/Vector'
          description: The weights alpha_l, one per scenario in their order (length N), in the units of C.
        bandwidth:
          description: The Gaussian kernel's sigma, k(a, b) = exp(-||a - b||^2 / (2 sigma^2)), in the units of xi.
          type: number
        support_points:
          description: >-
            The support points z_s at which h >= C was imposed, S x m: the N scenarios first, then the grid (row-major
            rows).
          $ref: '#/components/schemas/Matrix'
        rkhs_norm:
          description: >-
            ||h||_H = sqrt(alpha' K alpha), K the scenarios' Gram matrix; the certificate's robust value is max_j
            h(xi_j) + epsilon * rkhs_norm.
          type: number

    # ---- solve ------------------------------------------------------------------
    SolveRequest:
      description: >-
        POST /v1/solve: a scenario program: minimize the objective over box-bounded variables subject to plain and
        robust constraints.
      type: object
      additionalProperties: false
      required: [variables, objective]
      properties:
        variables:
          description: 'The decision variables x: their number and box bounds.'
          $ref: '#/components/schemas/Variables'
        objective:
          description: The function of x to minimize.
          $ref: '#/components/schemas/Objective'
        constraints:
          description: The constraints, plain or robust (at most 2000); may be empty or absent.
          type: array
          maxItems: 2000
          items:
            $ref: '#/components/schemas/ProgramConstraint'
        options:
          description: The NLP backend and its settings; defaults when absent.
          $ref: '#/components/schemas/SolveOptions'
    Variables:
      type: object
      description: '`lower`, `upper`, `initial`: empty or absent, or `dimension` entries; lower <= upper.'
      additionalProperties: false
      required: [dimension]
      properties:
        dimension:
          description: n, the number of decision variables.
          type: integer
          minimum: 1
          maximum: 5000
        lower:
          description: 'Lower bounds on x, length n (empty or absent: unbounded below); in the units of x.'
          allOf:
            - $ref: '#/components/schemas/Vector'
          maxItems: 5000
        upper:
          description: 'Upper bounds on x, length n (empty or absent: unbounded above); in the units of x.'
          allOf:
            - $ref: '#/components/schemas/Vector'
          maxItems: 5000
        initial:
          description: 'The starting point, length n (empty or absent: zeros clipped to the bounds); in the units of x.'
          allOf:
            - $ref: '#/components/schemas/Vector'
          maxItems: 5000
    Objective:
      type: object
      description: Exactly one of `expr` and `quadratic`.
      additionalProperties: false
      oneOf:
        - required: [expr]
        - required: [quadratic]
      properties:
        expr:
          description: The objective as a formula over x1..xn.
          $ref: '#/components/schemas/Expression'
        quadratic:
          description: The objective as 0.5 x'Hx + c'x + constant.
          $ref: '#/components/schemas/QuadraticObjective'
    QuadraticObjective:
      type: object
      description: '`0.5 x''Hx + c''x + constant`; H square, c of the same size (zeros when absent).'
      additionalProperties: false
      required: [H]
      properties:
        H:
          description: The Hessian H, n x n (square, row-major rows).
          allOf:
            - $ref: '#/components/schemas/Matrix'
          minItems: 1
          maxItems: 5000
        c:
          description: The linear term c, length n (zeros when absent).
          type: array
          minItems: 1
          maxItems: 5000
          items:
            type: number
        constant:
          description: The constant added to the objective, in the objective's units.
          type: number
          default: 0
    ProgramConstraint:
      type: object
      description: |
        With `scenarios` the constraint is robust (and `method` applies, default
        `scenario`); without, it is plain: C(x) <= 0, or == 0 with `equality`.
      additionalProperties: false
      required: [constraint]
      dependentRequired:
        method: [scenarios]
      if:
        required: [scenarios]
      then:
        properties:
          equality:
            const: false
      properties:
        constraint:
          description: C(x) (plain) or C(x, xi) (robust) over the variables that `variables` selects.
          $ref: '#/components/schemas/Constraint'
        scenarios:
          description: 'The scenarios xi_1..xi_N, N x m (one per row); present: the constraint is robust.'
          $ref: '#/components/schemas/ScenarioMatrix'
        method:
          description: 'Robust constraints only: the robust counterpart (default `scenario`).'
          $ref: '#/components/schemas/Method'
        variables:
          type: array
          description: The 0-based decision variables the constraint's x1..xk refer to; empty or absent means all, in order.
          items:
            $ref: '#/components/schemas/Count'
        equality:
          description: 'Plain constraints only: C(x) == 0 instead of C(x) <= 0.'
          type: boolean
          default: false
    SolveOptions:
      type: object
      description: The NLP backend and its settings.
      additionalProperties: false
      properties:
        solver:
          type: string
          enum: [auto, sqp, ipopt]
          default: auto
          description: >-
            The backend: `sqp` (fast, structure-exploiting), `ipopt` (the reference), or `auto`: the SQP, and
            Ipopt again from the same start (within what is left of `time_limit_s`) when the SQP does not end
            optimal.
        real_time_iterations:
          type: integer
          minimum: 0
          maximum: 100
          default: 0
          description: >-
            SQP only: above 0, exactly this many SQP iterations per solve (real-time iteration); a feasible
            last iterate (constraint violation <= 1e-6) is then the answer, with status `iteration_limit` and
            the `kkt_residual` it reached. A controller step applies it like an optimal one.
        tolerance:
          description: >-
            The KKT tolerance of either backend, in Ipopt's scaling (Ipopt's `tol`, the scaled NLP error);
            dimensionless.
          type: number
          exclusiveMinimum: 0
          default: 1.0e-8
        max_iterations:
          description: Ipopt's iteration limit; the SQP's is min(this, 200). A count.
          allOf:
            - $ref: '#/components/schemas/Count'
          default: 3000
        time_limit_s:
          description: Wall-clock limit of the whole solve (both backends under `auto`), in seconds.
          type: number
          exclusiveMinimum: 0
          default: 10
        print_level:
          description: The backend's verbosity in Ipopt's levels, 0 (silent, the default) to 12; dimensionless.
          type: integer
          minimum: 0
          maximum: 12
          default: 0
    SolverName:
      type: string
      description: The backend that produced the answer.
      enum: [sqp, ipopt]
    SolveStatus:
      type: string
      description: The solver's verdict (not an error of the call).
      enum: [optimal, infeasible, iteration_limit, time_limit, numerical_error, cancelled]
    SolveResponse:
      description: The solver's verdict and the solution (a failed solve is a 200 with `status` other than `optimal`).
      type: object
      additionalProperties: false
      required: [status, x, objective, constraints, iterations, solve_time_ms, solver, kkt_residual]
      properties:
        status:
          description: How the solve ended; the solution is trustworthy only when `optimal`.
          $ref: '#/components/schemas/SolveStatus'
        x:
          description: The solution (the last iterate when not optimal), length n, in the units of x.
          $ref: '#/components/schemas/NullableVector'
        objective:
          description: The objective's value at `x`.
          $ref: '#/components/schemas/NullableNumber'
        constraints:
          type: array
          description: One report per request constraint, in order.
          items:
            $ref: '#/components/schemas/ConstraintReport'
        iterations:
          allOf:
            - $ref: '#/components/schemas/Count'
          description: Iterations of the backend that answered (a count).
        solve_time_ms:
          type: number
          description: Wall-clock time of the NLP solve (both backends under `auto`), in milliseconds.
        solver:
          description: The backend whose answer this is.
          $ref: '#/components/schemas/SolverName'
        kkt_residual:
          allOf:
            - $ref: '#/components/schemas/NullableNumber'
          description: >-
            The KKT residual the answering backend reached (Ipopt's scaled NLP error, dimensionless), comparable with
            the tolerance.
    ConstraintReport:
      description: One request constraint at the returned x.
      type: object
      additionalProperties: false
      required: [robust_value, slack, satisfied]
      properties:
        robust_value:
          description: g(x) for a robust constraint, C(x) for a plain one, at the returned x, in the units of C.
          $ref: '#/components/schemas/NullableNumber'
        slack:
          description: '-robust_value: how far inside the constraint x is (negative: violated), in the units of C.'
          $ref: '#/components/schemas/NullableNumber'
        satisfied:
          description: robust_value <= 1e-6 (|robust_value| <= 1e-6 for an equality).
          type: boolean

    # ---- statistics -------------------------------------------------------------
    ScenarioCountRequest:
      description: 'POST /v1/scenario-count: the level, confidence and dimension of a scenario program.'
      type: object
      additionalProperties: false
      required: [level, beta, dimension]
      properties:
        level:
          allOf:
            - $ref: '#/components/schemas/Probability'
          description: 'The level p in (0, 1): the probability with which the constraint is to hold; dimensionless.'
        beta:
          allOf:
            - $ref: '#/components/schemas/Probability'
          description: >-
            The confidence parameter beta in (0, 1): the bound may fail with probability at most beta; dimensionless.
        dimension:
          allOf:
            - $ref: '#/components/schemas/PositiveInt'
          description: d, the number of decision variables (support constraints) of the scenario program.
    ScenarioCountResponse:
      description: How many scenarios the scenario approach needs.
      type: object
      additionalProperties: false
      required: [simplified_bound, simplified, exact]
      properties:
        simplified_bound:
          description: 2/(1-p) ((d-1) ln 2 - ln beta), not rounded; a number of scenarios.
          type: number
        simplified:
          description: 'ceil(simplified_bound): the smallest integer N meeting the simplified bound.'
          $ref: '#/components/schemas/Count'
        exact:
          description: The smallest N >= d with P(Binomial(N, 1-p) <= d-1) <= beta (Campi and Garatti).
          $ref: '#/components/schemas/Count'
    MmdRequest:
      type: object
      description: '`x` and `y` have rows of the same length.'
      additionalProperties: false
      required: [x, y]
      properties:
        x:
          description: The first sample, one point per row (N_x x m).
          $ref: '#/components/schemas/SampleMatrix'
        y:
          description: The second sample, one point per row (N_y x m, the same m as `x`).
          $ref: '#/components/schemas/SampleMatrix'
        bandwidth:
          description: >-
            The Gaussian kernel's sigma, in the units of the samples; the median heuristic over both samples when
            absent.
          $ref: '#/components/schemas/Positive'
    MmdResponse:
      description: The unbiased MMD estimate between the two samples.
      type: object
      additionalProperties: false
      required: [mmd2_unbiased, mmd, bandwidth]
      properties:
        mmd2_unbiased:
          type: number
          description: The unbiased U-statistic estimate of MMD^2, dimensionless (kernel values); may be negative.
        mmd:
          description: 'sqrt(max(mmd2_unbiased, 0)): the MMD in the kernel''s RKHS norm, dimensionless.'
          type: number
        bandwidth:
          description: The Gaussian sigma used, in the units of the samples.
          type: number
    RadiusRequest:
      type: object
      description: |
        `lemma1` (the default): Lemma 1's bound from `n` and `kernel_bound`.
        `bootstrap`: the (1 - alpha) quantile (the ceil((1 - alpha) B)-th
        smallest) of the biased MMD between P_N and `resamples` resamples of
        `samples` drawn with replacement, under the Gaussian kernel; `n` is
        the row count of `samples` and may be omitted. Each method refuses the
        fields of the other (422). `resamples` times the squared row count
        is at most 2e9 (422 resource-limit at `/resamples` beyond).
      additionalProperties: false
      required: [alpha]
      if:
        required: [method]
        properties:
          method:
            const: bootstrap
      then:
        required: [samples]
        not:
          required: [kernel_bound]
      else:
        required: [n]
        not:
          anyOf:
            - required: [samples]
            - required: [resamples]
            - required: [bandwidth]
            - required: [seed]
      properties:
        method:
          description: >-
            How the concentration term is computed: `lemma1` (closed form) or `bootstrap` (from the samples).
          type: string
          enum: [lemma1, bootstrap]
          default: lemma1
        n:
          allOf:
            - $ref: '#/components/schemas/PositiveInt'
          description: The number of scenarios N; for `bootstrap` it must equal the rows of `samples`.
        alpha:
          allOf:
            - $ref: '#/components/schemas/Probability'
          description: 'The level, dimensionless: the radius holds with probability (about, for `bootstrap`) 1 - alpha.'
        kernel_bound:
          allOf:
            - $ref: '#/components/schemas/Positive'
          description: C = sup k(x, x) (1 for the Gaussian kernel), dimensionless; `lemma1` only.
          default: 1
        samples:
          type: array
          description: >-
            `bootstrap` only: the N samples, one per row (2 to 5000 rows, 1 to 64 columns), in the units of the
            samples.
          minItems: 2
          maxItems: 5000
          items:
            type: array
            minItems: 1
            maxItems: 64
            items:
              type: number
        resamples:
          type: integer
          description: '`bootstrap` only: the number of resamples B (a count).'
          minimum: 1
          maximum: 100000
          default: 200
        bandwidth:
          description: >-
            `bootstrap` only: the Gaussian sigma, in the units of the samples, in [1e-150, 1e150]; the median
            heuristic over `samples` when absent.
          type: number
          minimum: 1.0e-150
          maximum: 1.0e+150
        seed:
          allOf:
            - $ref: '#/components/schemas/Seed'
          description: '`bootstrap` only: seed of the resampling draws; equal seeds give identical radii.'
        shift:
          description: 'Optional: two samples whose unbiased MMD is added to the radius for a distribution shift.'
          $ref: '#/components/schemas/Shift'
    Shift:
      type: object
      description: '`train` and `test` have rows of the same length.'
      additionalProperties: false
      required: [train, test]
      properties:
        train:
          description: The training (model) sample, one point per row.
          $ref: '#/components/schemas/SampleMatrix'
        test:
          description: The shifted (test) sample, one point per row, with as many columns as `train`.
          $ref: '#/components/schemas/SampleMatrix'
        bandwidth:
          description: >-
            The Gaussian sigma of the shift MMD, in the units of the samples; the median heuristic when absent.
          $ref: '#/components/schemas/Positive'
    RadiusResponse:
      description: The MMD ambiguity radius epsilon and its terms (all in the kernel's RKHS norm, dimensionless).
      type: object
      additionalProperties: false
      required: [epsilon, concentration, shift_mmd, method]
      if:
        required: [method]
        properties:
          method:
            const: bootstrap
      then:
        required: [resamples, bandwidth]
      else:
        not:
          anyOf:
            - required: [resamples]
            - required: [bandwidth]
      properties:
        epsilon:
          type: number
          description: 'concentration + shift_mmd: the MMD radius, in the kernel''s RKHS norm (dimensionless).'
        concentration:
          type: number
          description: The Lemma 1 term, or for `bootstrap` the quantile of the bootstrap MMDs; dimensionless.
        shift_mmd:
          type: number
          description: The unbiased MMD between `shift.train` and `shift.test`, dimensionless; 0 without `shift`.
        method:
          description: The method whose concentration term this is.
          type: string
          enum: [lemma1, bootstrap]
        resamples:
          type: integer
          description: '`bootstrap` only: B, the number of resamples.'
          minimum: 1
        bandwidth:
          type: number
          description: '`bootstrap` only: the Gaussian sigma of its MMDs, in the units of the samples.'

    # ---- controllers ------------------------------------------------------------
    System:
      type: object
      description: '`x+ = A x + B u + w`: A is n x n, B is n x m, 1 <= n, m <= 64.'
      additionalProperties: false
      required: [A, B]
      properties:
        A:
          description: 'A, n x n: the model''s state matrix (row-major rows).'
          $ref: '#/components/schemas/SmallMatrix'
        B:
          description: 'B, n x m: the model''s input matrix (row-major rows).'
          $ref: '#/components/schemas/SmallMatrix'
    Cost:
      type: object
      description: Stage cost x'Qx + u'Ru; Q n x n symmetric PSD, R m x m symmetric PD.
      additionalProperties: false
      required: [Q, R]
      properties:
        Q:
          description: 'Q, n x n symmetric positive semidefinite: the state weight (row-major rows).'
          $ref: '#/components/schemas/SmallMatrix'
        R:
          description: 'R, m x m symmetric positive definite: the input weight (row-major rows).'
          $ref: '#/components/schemas/SmallMatrix'
    Horizon:
      type: integer
      description: The MPC horizon N, in steps (1 to 200).
      minimum: 1
      maximum: 200
    StateConstraint:
      type: object
      description: C(z_i, e) <= 0 robustified over the error scenarios e (x and xi both of dimension n).
      additionalProperties: false
      required: [constraint, method]
      properties:
        constraint:
          description: >-
            C(x, xi) with x1..xn the nominal state z_i and xi1..xin the error e (both of the state dimension n).
          $ref: '#/components/schemas/Constraint'
        method:
          description: The robust counterpart over the error scenarios and its radius.
          $ref: '#/components/schemas/Method'
    InputBounds:
      type: object
      description: Bounds on u (length m each; an absent side is unbounded), tightened with the scenarios of K e.
      additionalProperties: false
      properties:
        lower:
          description: 'Lower bounds on u, length m, in the input''s units; absent: unbounded below.'
          $ref: '#/components/schemas/StateVector'
        upper:
          description: 'Upper bounds on u, length m, in the input''s units; absent: unbounded above.'
          $ref: '#/components/schemas/StateVector'
    Noise:
      description: The disturbance w the error scenarios sample.
      oneOf:
        - $ref: '#/components/schemas/GaussianNoise'
        - $ref: '#/components/schemas/BootstrapNoise'
    GaussianNoise:
      type: object
      description: w ~ N(0, covariance), n x n symmetric PSD.
      additionalProperties: false
      required: [covariance]
      properties:
        covariance:
          description: >-
            The covariance of w, n x n symmetric positive semidefinite, in (state units)^2 (row-major rows).
          $ref: '#/components/schemas/SmallMatrix'
    BootstrapNoise:
      type: object
      description: w drawn with replacement from the rows (n columns).
      additionalProperties: false
      required: [samples]
      properties:
        samples:
          description: Draws of w, one per row (1 to 100000 rows of n numbers), in the state's units.
          type: array
          minItems: 1
          maxItems: 100000
          items:
            type: array
            minItems: 1
            maxItems: 64
            items:
              type: number
    ScenarioCountSpec:
      type: object
      description: Sample `count` error trajectories.
      additionalProperties: false
      required: [count]
      properties:
        count:
          description: N_s, the number of error trajectories to sample.
          type: integer
          minimum: 1
          maximum: 100000
    ScenarioLevelSpec:
      type: object
      description: Sample as many error trajectories as the scenario bound for (level, beta) asks (at most 100000).
      additionalProperties: false
      required: [level, beta]
      properties:
        level:
          allOf:
            - $ref: '#/components/schemas/Probability'
          description: >-
            The chance level p in (0, 1): the probability with which each constraint is to hold; dimensionless.
        beta:
          allOf:
            - $ref: '#/components/schemas/Probability'
          description: >-
            The confidence parameter beta in (0, 1): the scenario bound may fail with probability at most beta;
            dimensionless.
        bound:
          type: string
          description: |
            `simplified`: ceil(2/(1-p) ((d-1) ln 2 - ln beta)) (35 for p = 0.85,
            beta = 0.15, d = 2; the paper truncates to 34); `exact`: the
            smallest N of Campi and Garatti's binomial tail (22).
          enum: [simplified, exact]
          default: simplified
        dimension:
          type: integer
          description: d of the bound; 0 or absent means the state dimension n.
          minimum: 0
          maximum: 2147483647
    ScenarioSamplesSpec:
      type: object
      description: These error scenarios (one per row, n columns), used as given for every step.
      additionalProperties: false
      required: [error_samples]
      properties:
        error_samples:
          description: The error scenarios e, one per row (1 to 100000 rows of n numbers), in the state's units.
          type: array
          minItems: 1
          maxItems: 100000
          items:
            type: array
            minItems: 1
            maxItems: 64
            items:
              type: number
    ControllerScenarios:
      description: The offline error scenarios.
      oneOf:
        - $ref: '#/components/schemas/ScenarioCountSpec'
        - $ref: '#/components/schemas/ScenarioLevelSpec'
        - $ref: '#/components/schemas/ScenarioSamplesSpec'
    ExperimentScenarios:
      description: The offline error scenarios of each run (sampled per run, for the run's length plus the horizon).
      oneOf:
        - $ref: '#/components/schemas/ScenarioCountSpec'
        - $ref: '#/components/schemas/ScenarioLevelSpec'
    Seed:
      type: integer
      description: Seed of the scenario (and plant noise) draws; equal seeds give identical numbers.
      minimum: 0
      default: 1
    ControllerCreateRequest:
      description: >-
        POST /v1/controllers: the model, cost, constraints, disturbance and scenarios of a tube MPC controller.
      type: object
      additionalProperties: false
      required: [system, cost, horizon, noise, scenarios, initial_state]
      properties:
        system:
          description: The model x+ = A x + B u + w.
          $ref: '#/components/schemas/System'
        cost:
          description: The stage cost x'Qx + u'Ru.
          $ref: '#/components/schemas/Cost'
        horizon:
          description: The prediction horizon N, in steps.
          $ref: '#/components/schemas/Horizon'
        constraints:
          description: The state constraints, each robustified over the error scenarios; may be empty or absent.
          type: array
          items:
            $ref: '#/components/schemas/StateConstraint'
        input_bounds:
          description: 'Bounds on u; absent: unbounded.'
          $ref: '#/components/schemas/InputBounds'
        noise:
          description: 'The disturbance w (required, even with `error_samples`: the adaptation compares with it).'
          $ref: '#/components/schemas/Noise'
        scenarios:
          description: >-
            How the offline error scenarios are obtained: a count, a level and confidence, or given samples.
          $ref: '#/components/schemas/ControllerScenarios'
        initial_state:
          allOf:
            - $ref: '#/components/schemas/StateVector'
          description: x(0) = z(0), length n, in the state's units.
        seed:
          description: Seed of the scenario draws and of the adaptation's draws.
          $ref: '#/components/schemas/Seed'
        stationary:
          type: boolean
          description: Tighten every stage with the last stored step's scenarios instead of those of time k + i.
          default: false
        deadline_ms:
          type: integer
          description: The default deadline of this controller's steps, in milliseconds.
          minimum: 1
          maximum: 3600000
        options:
          description: The solver options of every step's solve; defaults when absent.
          $ref: '#/components/schemas/SolveOptions'
        adaptation:
          description: 'Online adaptation to the plant; absent: off (the paper''s offline controller).'
          $ref: '#/components/schemas/Adaptation'
    Controller:
      description: 'A stored tube MPC controller: its gains, sizes and where it is (what create, get and reset return).'
      type: object
      additionalProperties: false
      required: [id, gain_K, scenario_count, state_dimension, input_dimension, horizon, step]
      properties:
        id:
          description: The controller's id, used in its URLs.
          $ref: '#/components/schemas/Id'
        gain_K:
          allOf:
            - $ref: '#/components/schemas/Matrix'
          description: The LQR gain K, m x n (row-major rows; the tube feedback u = K (x - z) + v).
        terminal_P:
          allOf:
            - $ref: '#/components/schemas/Matrix'
          description: 'The DARE solution P, n x n (row-major rows): the terminal cost z_N'' P z_N.'
        scenario_count:
          description: N_s, the number of error scenario trajectories it tightens with.
          type: integer
          minimum: 1
          maximum: 100000
        state_dimension:
          description: n, the length of x.
          type: integer
          minimum: 1
          maximum: 64
        input_dimension:
          description: m, the length of u.
          type: integer
          minimum: 1
          maximum: 64
        horizon:
          description: The prediction horizon N, in steps.
          $ref: '#/components/schemas/Horizon'
        step:
          allOf:
            - $ref: '#/components/schemas/Count'
          description: The next step's k (0 after create or reset).
        nominal_state:
          allOf:
            - $ref: '#/components/schemas/Vector'
          description: z(k), the nominal state the next step starts from, length n, in the state's units.
    ControllerList:
      description: The caller's controllers.
      type: object
      additionalProperties: false
      required: [controllers]
      properties:
        controllers:
          description: Every controller of the calling token, oldest first.
          type: array
          items:
            $ref: '#/components/schemas/Controller'
    StepRequest:
      description: 'POST /v1/controllers/{id}/step: the measured state.'
      type: object
      additionalProperties: false
      required: [x]
      properties:
        x:
          allOf:
            - $ref: '#/components/schemas/StateVector'
          description: The measured state x(k), length n, in the state's units.
    ResetRequest:
      description: 'POST /v1/controllers/{id}/reset: the state to start again from.'
      type: object
      additionalProperties: false
      required: [initial_state]
      properties:
        initial_state:
          description: x(0) = z(0), length n, in the state's units.
          $ref: '#/components/schemas/StateVector'
    StepResponse:
      description: 'One control step: the input to apply, the nominal plan and how the solve went.'
      type: object
      additionalProperties: false
      required: [step, u, v, nominal_state, predicted_nominal, status, fallback, solve_time_ms, iterations, objective,
                 solver, kkt_residual]
      properties:
        step:
          allOf:
            - $ref: '#/components/schemas/Count'
          description: k of this step (0 for the first step after create or reset).
        u:
          allOf:
            - $ref: '#/components/schemas/Vector'
          description: The input to apply, u = K (x - z) + v_0, length m, in the input's units.
        v:
          allOf:
            - $ref: '#/components/schemas/Vector'
          description: v_0, the first nominal input of the plan, length m, in the input's units.
        nominal_state:
          allOf:
            - $ref: '#/components/schemas/Vector'
          description: z(k), the nominal state of this step, length n, in the state's units.
        predicted_nominal:
          allOf:
            - $ref: '#/components/schemas/Matrix'
          description: The nominal plan z_0 = z(k) .. z_N, (N + 1) x n (one state per row), in the state's units.
        status:
          description: How this step's solve ended (see `fallback`).
          $ref: '#/components/schemas/SolveStatus'
        fallback:
          type: boolean
          description: True when the solve failed and u comes from the shifted previous plan.
        solve_time_ms:
          description: Wall-clock time of this step's solve (both backends under `auto`), in milliseconds.
          type: number
        iterations:
          allOf:
            - $ref: '#/components/schemas/Count'
          description: Iterations of the backend that answered (a count).
        objective:
          allOf:
            - $ref: '#/components/schemas/NullableNumber'
          description: The plan's cost on the expected states (including x(k)'Q x(k)), in the stage cost's units.
        solver:
          description: The backend whose answer this step used.
          $ref: '#/components/schemas/SolverName'
        kkt_residual:
          allOf:
            - $ref: '#/components/schemas/NullableNumber'
          description: The KKT residual the answering backend reached (Ipopt's scaling, dimensionless).
        adaptation:
          description: What this step's adaptation used; absent when adaptation is off.
          $ref: '#/components/schemas/AdaptationReport'
    Adaptation:
      type: object
      description: >-
        Online adaptation to the plant the controller runs on, from the one-step residuals
        r(k) = x(k+1) - A x(k) - B u(k) it observes (the disturbance that actually drives its tube error).
        The online radius sets every radius-carrying constraint's radius (gradient, rkhs_norm, kernel) to
        clamp(MMD_hat(model noise draws, window) + concentration, floor, ceiling) at every step; the
        scenario refresh redraws the error scenarios through Phi from a bootstrap of the window (while the
        window holds fewer than min_window residuals, padded with model noise draws shifted by the
        residuals' mean). "auto" is the scenario refresh with a radius of the concentration term alone
        (the refreshed scenarios already carry the shift; see the README's tables). A reset empties the window.
        Absent, or mode off: the paper's offline controller.
      additionalProperties: false
      properties:
        mode:
          description: >-
            off: none; radius: the online radius; refresh: the scenario refresh; radius_and_refresh: both; auto: the
            refresh with a radius of the concentration term alone.
          type: string
          enum: ['off', auto, radius, refresh, radius_and_refresh]
          default: 'off'
        window:
          type: integer
          description: Residuals kept (the newest), a count; at least refresh.min_window.
          minimum: 2
          maximum: 2000
          default: 50
        radius:
          description: The online radius's settings (modes radius, radius_and_refresh and auto).
          type: object
          additionalProperties: false
          properties:
            concentration:
              type: string
              description: >-
                lemma1: sqrt(1/N) + sqrt(2 ln(1/alpha)/N) for the scenario count N; bootstrap: the (1 - alpha)
                quantile of MMD(resampled settled scenarios, scenarios) over the first 1000 settled scenarios,
                fixed at create (resamples x scenarios^2 at most 2e9).
              enum: [lemma1, bootstrap]
              default: bootstrap
            alpha:
              description: >-
                The concentration term's level: the radius holds with probability about 1 - alpha; dimensionless.
              allOf:
                - $ref: '#/components/schemas/Probability'
              default: 0.15
            resamples:
              description: Bootstrap resamples B of the concentration term (`bootstrap` only); a count.
              type: integer
              minimum: 1
              maximum: 10000
              default: 200
            floor:
              type: number
              minimum: 0
              default: 0.001
              description: The smallest online radius (an MMD, dimensionless); must be > 0 with a kernel constraint.
            ceiling:
              type: number
              minimum: 0
              default: 1
              description: The largest online radius (an MMD, dimensionless); at least the floor.
            model_samples:
              type: integer
              description: Draws of the model's noise the window is compared with (a count).
              minimum: 2
              maximum: 1000
              default: 200
        refresh:
          description: The scenario refresh's settings (modes refresh, radius_and_refresh and auto).
          type: object
          additionalProperties: false
          properties:
            min_window:
              description: >-
                Residuals needed before the refresh draws from the window alone; below, the pool is padded with model
                draws shifted by the residuals' mean. 1 to `window`.
              type: integer
              minimum: 1
              maximum: 2000
              default: 10
    AdaptationReport:
      type: object
      description: What this step's adaptation used; absent when adaptation is off.
      additionalProperties: false
      required: [radius, shift, concentration, scenario_source, window]
      properties:
        radius:
          type: array
          description: >-
            Per state constraint, the radius of this step's solve: the online radius (an MMD, dimensionless) when the
            mode includes it, else the constraint's own epsilon; 0 for the scenario method.
          items:
            type: number
            minimum: 0
        shift:
          type: number
          minimum: 0
          description: >-
            MMD_hat(model noise draws, window), in the kernel's RKHS norm (dimensionless); 0 below 2 residuals.
        concentration:
          type: number
          minimum: 0
          description: The online radius's concentration term (0 without it), dimensionless.
        scenario_source:
          type: string
          description: >-
            model: the offline scenarios; mixed: a bootstrap of the window padded with model draws;
            residuals: a bootstrap of the window alone.
          enum: [model, mixed, residuals]
        window:
          allOf:
            - $ref: '#/components/schemas/Count'
          description: Residuals in the window now (a count).

    # ---- experiments ------------------------------------------------------------
    Plant:
      type: object
      description: 'The simulated plant `x+ = (A + mismatch_lambda D) x + B_p u + w_p`.'
      additionalProperties: false
      required: [mismatch_lambda]
      properties:
        mismatch_lambda:
          description: >-
            lambda, the model mismatch: the plant's state matrix is A + lambda D; dimensionless (0: the model itself).
          type: number
        mismatch_pattern:
          allOf:
            - $ref: '#/components/schemas/SmallMatrix'
          description: >-
            D, n x n (row-major rows, dimensionless); absent means the identity. All ones is the "lambda on every
            entry of A" reading.
        B:
          allOf:
            - $ref: '#/components/schemas/SmallMatrix'
          description: B_p, the plant's input matrix, n x m (row-major rows); absent means the model's B.
        noise:
          allOf:
            - $ref: '#/components/schemas/Noise'
          description: The plant's disturbance w_p; absent means the model's `noise`.
    ExperimentCreateRequest:
      type: object
      description: A controller body (without per-step fields) plus the plant and the run sizes.
      additionalProperties: false
      required: [system, cost, horizon, noise, scenarios, initial_state, plant, runs, steps]
      properties:
        system:
          description: The controller's model x+ = A x + B u + w.
          $ref: '#/components/schemas/System'
        cost:
          description: The stage cost x'Qx + u'Ru (of the controller and of the reported cost).
          $ref: '#/components/schemas/Cost'
        horizon:
          description: The prediction horizon N, in steps.
          $ref: '#/components/schemas/Horizon'
        constraints:
          description: >-
            The state constraints, each robustified over the error scenarios; satisfaction is measured against them.
          type: array
          items:
            $ref: '#/components/schemas/StateConstraint'
        input_bounds:
          description: 'Bounds on u; absent: unbounded.'
          $ref: '#/components/schemas/InputBounds'
        noise:
          description: The model's disturbance w (the scenarios sample it; the plant's too unless `plant.noise`).
          $ref: '#/components/schemas/Noise'
        scenarios:
          description: 'How many offline error scenarios each run samples: a count, or a level and confidence.'
          $ref: '#/components/schemas/ExperimentScenarios'
        initial_state:
          allOf:
            - $ref: '#/components/schemas/StateVector'
          description: x(0) of every run, length n, in the state's units.
        seed:
          description: >-
            Seed of every run's scenario and plant noise draws (run r draws from (seed, r) alone, so methods compare
            on common random numbers).
          $ref: '#/components/schemas/Seed'
        stationary:
          description: Tighten every stage with the last stored step's scenarios instead of those of time k + i.
          type: boolean
          default: false
        options:
          description: The solver options of every step's solve; defaults when absent.
          $ref: '#/components/schemas/SolveOptions'
        adaptation:
          description: 'Online adaptation to the plant; absent: off.'
          $ref: '#/components/schemas/Adaptation'
        plant:
          description: The simulated plant the controller runs against.
          $ref: '#/components/schemas/Plant'
        runs:
          allOf:
            - $ref: '#/components/schemas/PositiveInt'
          description: R, the number of independent runs.
        steps:
          type: integer
          description: T, the steps per run (T + horizon <= 100000).
          minimum: 1
          maximum: 99999
    ExperimentStatus:
      description: >-
        queued: waiting for a worker; running: runs being computed; done: every run finished; failed: a run failed
        (see `error`); cancelled: stopped by DELETE.
      type: string
      enum: [queued, running, done, failed, cancelled]
    Experiment:
      description: 'A closed-loop experiment: its progress and (partial) result.'
      type: object
      additionalProperties: false
      required: [id, status, progress, runs, runs_done, steps]
      properties:
        id:
          description: The experiment's id, used in its URL.
          $ref: '#/components/schemas/Id'
        status:
          description: Where the experiment is.
          $ref: '#/components/schemas/ExperimentStatus'
        progress:
          allOf:
            - $ref: '#/components/schemas/UnitInterval'
          description: runs_done / runs, a fraction in [0, 1].
        runs:
          allOf:
            - $ref: '#/components/schemas/PositiveInt'
          description: R, the runs requested.
        runs_done:
          allOf:
            - $ref: '#/components/schemas/Count'
          description: Runs finished so far.
        steps:
          description: T, the steps per run (as requested).
          type: integer
          minimum: 1
          maximum: 99999
        result:
          description: >-
            The aggregate over the runs finished so far: partial while running, final when done; absent until a run
            finished.
          $ref: '#/components/schemas/ClosedLoopResult'
        error:
          description: 'Status failed only: why, as a problem detail.'
          $ref: '#/components/schemas/Problem'
    ExperimentList:
      description: The caller's experiments.
      type: object
      additionalProperties: false
      required: [experiments]
      properties:
        experiments:
          description: Every experiment of the calling token, oldest first.
          type: array
          items:
            $ref: '#/components/schemas/Experiment'
    ClosedLoopResult:
      type: object
      description: The aggregate over the finished runs (ClosedLoopResult).
      additionalProperties: false
      required: [runs, steps, satisfaction, standard_error, satisfaction_by_constraint, satisfaction_by_step,
                 mean_cost, cost_standard_error, failed_steps, solve_time_p50_ms, solve_time_p99_ms]
      properties:
        runs:
          description: The number of finished runs aggregated here.
          $ref: '#/components/schemas/Count'
        steps:
          description: T, the steps per run.
          $ref: '#/components/schemas/Count'
        satisfaction:
          allOf:
            - $ref: '#/components/schemas/UnitInterval'
          description: >-
            The fraction of (run, step) pairs, k = 1..T, with every constraint satisfied at x(k); dimensionless.
        standard_error:
          type: number
          minimum: 0
          description: The standard error of `satisfaction` across runs (0 for one run); dimensionless.
        satisfaction_by_constraint:
          description: >-
            Per state constraint, in request order: the fraction of (run, step) pairs, k = 1..T, where it holds.
          type: array
          items:
            $ref: '#/components/schemas/UnitInterval'
        satisfaction_by_step:
          type: array
          description: 'Per step k = 1..T (length T): the fraction of runs with every constraint satisfied at x(k).'
          items:
            $ref: '#/components/schemas/UnitInterval'
        mean_cost:
          description: >-
            The mean over runs of each run's cost sum_{k<T} x(k)'Q x(k) + u(k)'R u(k) (plant states, applied inputs),
            in the stage cost's units; null if not finite.
          $ref: '#/components/schemas/NullableNumber'
        cost_standard_error:
          description: >-
            The standard error of `mean_cost` across runs (0 for one run), in the stage cost's units; null if not
            finite.
          $ref: '#/components/schemas/NullableNumber'
        failed_steps:
          allOf:
            - $ref: '#/components/schemas/Count'
          description: Steps, over all runs, whose solve was not optimal (a count).
        solve_time_p50_ms:
          description: The median wall-clock solve time of one step, over every step of every run, in milliseconds.
          type: number
        solve_time_p99_ms:
          description: The 99th percentile of the steps' wall-clock solve times, in milliseconds.
          type: number
        radius_by_step:
          type: array
          description: >-
            With adaptation, length T: the mean over runs of each step's radius (the mean over the constraints that
            have one, as in AdaptationReport.radius).
          items:
            type: number
            minimum: 0
        refreshed_by_step:
          type: array
          description: With adaptation, length T; the fraction of runs whose step drew its scenarios from the residuals.
          items:
            $ref: '#/components/schemas/UnitInterval'
        trajectories:
          description: A bounded sample of the first runs' trajectories, to draw; absent until one of them finished.
          $ref: '#/components/schemas/TrajectorySample'

    TrajectorySample:
      type: object
      description: >-
        The trajectories an experiment keeps to draw: runs 0..4 (those finished), each thinned by `stride` so that a
        run holds at most 20000 numbers (states, nominal states and inputs together).
      additionalProperties: false
      required: [runs, stride, states, nominal, inputs]
      properties:
        runs:
          type: array
          description: The sampled runs' indices (0-based), ascending; the arrays below have one entry per run here.
          maxItems: 5
          items:
            $ref: '#/components/schemas/Count'
        stride:
          type: integer
          minimum: 1
          description: Rows are the steps k = 0, stride, 2 stride, ...; 1 keeps every step.
        states:
          type: array
          description: Per sampled run, the plant states x(k) as rows of n numbers (the state's units), k = 0..T.
          items:
            $ref: '#/components/schemas/Matrix'
        nominal:
          type: array
          description: Per sampled run, the nominal states z(k) as rows of n numbers (the state's units), k = 0..T.
          items:
            $ref: '#/components/schemas/Matrix'
        inputs:
          type: array
          description: Per sampled run, the applied inputs u(k) as rows of m numbers (the input's units), k < T.
          items:
            $ref: '#/components/schemas/Matrix'

    # ---- operations -------------------------------------------------------------
    Health:
      description: The liveness answer.
      type: object
      additionalProperties: false
      required: [status]
      properties:
        status:
          description: Always `ok` (a daemon that cannot answer does not answer at all).
          const: ok
        version:
          description: The daemon's version, e.g. `0.1.0`.
          type: string
    Readiness:
      description: 'The readiness answer: the workers, the queue and the DDS endpoint.'
      type: object
      additionalProperties: false
      required: [status, workers, workers_alive, queue_depth, queue_capacity, dds]
      properties:
        status:
          description: Always `ready` (not ready is a 503 problem).
          const: ready
        workers:
          description: Solver worker processes configured (`--workers`).
          type: integer
          minimum: 1
          maximum: 2
        workers_alive:
          description: Solver worker processes alive now.
          type: integer
          minimum: 0
          maximum: 2
        queue_depth:
          description: Jobs waiting for a worker now (interactive and batch).
          $ref: '#/components/schemas/Count'
        queue_capacity:
          description: Jobs that may wait beyond the running ones before requests get 503 (`--queue`).
          $ref: '#/components/schemas/PositiveInt'
        dds:
          description: The DDS endpoint's state.
          $ref: '#/components/schemas/DdsReadiness'

    DdsReadiness:
      type: object
      description: The DDS endpoint (api/drc.idl). Absent details when it is off (`--dds off`).
      additionalProperties: false
      required: [enabled]
      properties:
        enabled:
          description: Whether the DDS endpoint runs (`--dds`); the other fields are present only when it does.
          type: boolean
        domain:
          description: The DDS domain id joined.
          type: integer
          minimum: 0
          maximum: 230
        participant:
          description: >-
            alive: the participant and its readers and writers answer; down: they do not (readiness then fails).
          type: string
          enum: [alive, down]
        config:
          type: string
          enum: [loopback, custom]
          description: "loopback: the embedded configuration (lo only, no multicast, peer 127.0.0.1)."
        control_subscribers:
          description: DDS readers matched by the daemon's control writer (plants listening for inputs).
          $ref: '#/components/schemas/Count'
        state_publishers:
          description: DDS writers matched by the daemon's state reader (plants publishing measurements).
          $ref: '#/components/schemas/Count'
        waiting_measurements:
          description: State measurements received over DDS and not yet answered.
          $ref: '#/components/schemas/Count'

    # ---- errors -----------------------------------------------------------------
    Problem:
      type: object
      description: An RFC 9457 problem detail.
      additionalProperties: false
      required: [type, title, status, detail]
      properties:
        type:
          type: string
          description: The kind of problem.
          enum:
            - urn:drc:problem:malformed-json
            - urn:drc:problem:unauthorized
            - urn:drc:problem:not-found
            - urn:drc:problem:method-not-allowed
            - urn:drc:problem:payload-too-large
            - urn:drc:problem:unsupported-media-type
            - urn:drc:problem:malformed-request
            - urn:drc:problem:uri-too-long
            - urn:drc:problem:header-fields-too-large
            - urn:drc:problem:invalid-argument
            - urn:drc:problem:resource-limit
            - urn:drc:problem:overloaded
            - urn:drc:problem:deadline-exceeded
            - urn:drc:problem:unavailable
            - urn:drc:problem:internal
            - urn:drc:problem:quota-exceeded
            - urn:drc:problem:insufficient-storage
        title:
          type: string
          description: A short summary of the kind, the same for every occurrence.
        status:
          description: The HTTP status code, the same as the response's.
          type: integer
          minimum: 400
          maximum: 599
        detail:
          type: string
          description: What went wrong in this request (the Status message).
        field:
          description: >-
            The offending field: a JSON pointer into the request body (a header as `/headers/<lower-case name>`);
            absent when no field applies.
          $ref: '#/components/schemas/JsonPointer'
        instance:
          type: string
          format: uri-reference
          description: The request id, as in the log line.
    JsonPointer:
      type: string
      description: RFC 6901 pointer into the request body ("" is the whole body), e.g. `/constraint/expr`.
      pattern: '^(/([^~/]|~[01])*)*$'
      examples: [/scenarios/3/1]
