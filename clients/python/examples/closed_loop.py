#!/usr/bin/env python3
"""The paper's closed loop against a drcd, plotted.

Creates the controller of --controller (a POST /v1/controllers body, by
default examples/controller-pexp.json: the P-exp system with its
exponential state constraint) on drcd, runs --steps steps of the plant
x(k+1) = (A + lambda I) x(k) + B u(k) + w(k), w Gaussian with the
controller's noise covariance (Python's generator seeded --seed), deletes
the controller, prints a JSON summary and draws three panels into
--output: the phase plane with the constraint boundary, the states with
the nominal tube center z(k) and the realized tube, and the inputs with
their bounds. With --runs R it also runs the same loop as a drcd experiment
of R runs (drcd's own noise draws), waits for it with a progress line, and
draws the runs drcd sampled (the result's trajectories) in gray.

    python3 closed_loop.py --server http://127.0.0.1:8080 --runs 5 --output closed_loop.png
"""

from __future__ import annotations

import argparse
import json
import math
import os
import pathlib
import re
import sys
from typing import Any, Callable

from drc_client import Client, LinearPlant, gaussian_disturbance, run_closed_loop

REPOSITORY = pathlib.Path(__file__).resolve().parents[3]
SAFE_FUNCTIONS = {name: getattr(math, name) for name in
                  ("exp", "log", "sqrt", "sin", "cos", "tan", "tanh", "sinh", "cosh", "atan", "pow")}
SAFE_FUNCTIONS.update(abs=abs, min=min, max=max, pi=math.pi)


def constraint_function(spec: dict[str, Any]) -> Callable[[list[float]], float] | None:
    """C(x, 0) of a state constraint as a Python function (linear or expression), None if unknown."""
    constraint = spec.get("constraint", {})
    if constraint.get("type") == "linear":
        a, b = constraint["a"], constraint["b"]
        return lambda x: sum(ai * xi for ai, xi in zip(a, x)) - b
    if constraint.get("type") == "expression":
        text = constraint["expr"].replace("^", "**")
        text = re.sub(r"\bxi\d+\b", "0", text)
        if not re.fullmatch(r"[\sx0-9.+\-*/(),a-z_]*", text):
            return None
        code = compile(text, "<constraint>", "eval")
        return lambda x: float(eval(code, {"__builtins__": {}}, {**SAFE_FUNCTIONS,
                                                                  **{f"x{i + 1}": v for i, v in enumerate(x)}}))
    return None


def main() -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--server", default=os.environ.get("DRC_SERVER", "http://127.0.0.1:8080"))
    parser.add_argument("--token", default=os.environ.get("DRC_TOKEN"), help="bearer token (default $DRC_TOKEN)")
    parser.add_argument("--controller", default=str(REPOSITORY / "examples" / "controller-pexp.json"))
    parser.add_argument("--steps", type=int, default=30)
    parser.add_argument("--lambda", dest="mismatch", type=float, default=0.1, help="plant mismatch A + lambda I")
    parser.add_argument("--seed", type=int, default=1, help="seed of the plant noise (Python's generator)")
    parser.add_argument("--output", default="closed_loop.png", help="the figure (PNG)")
    parser.add_argument("--runs", type=int, default=0,
                        help="also run an experiment of RUNS runs on drcd (its noise) and draw its sampled runs")
    args = parser.parse_args()

    import matplotlib

    matplotlib.use("Agg")  # the figure goes to a file: no display needed
    import matplotlib.pyplot as plt

    body = json.loads(pathlib.Path(args.controller).read_text())
    client = Client(args.server, token=args.token, timeout=60.0)
    covariance = body["noise"].get("covariance") or [[0.0] * len(body["initial_state"])] * len(body["initial_state"])
    plant = LinearPlant(body["system"]["A"], body["system"]["B"], body["initial_state"], args.mismatch,
                        disturbance=gaussian_disturbance(covariance, args.seed))
    with client.create_controller(body) as controller:
        trace = run_closed_loop(controller, plant, args.steps,
                                progress=lambda k, _: print(f"\rstep {k + 1}/{args.steps}", end="", file=sys.stderr))
    print(file=sys.stderr)

    experiment = None
    if args.runs > 0:
        request = {k: v for k, v in body.items() if k != "deadline_ms"}
        request.update(plant={"mismatch_lambda": args.mismatch}, runs=args.runs, steps=args.steps)
        experiment = client.wait(client.create_experiment(request), poll_interval=0.2,
                                 progress=lambda e: print(f"experiment {e.status}: {e.runs_done}/{e.runs} runs",
                                                          file=sys.stderr))

    constraints = [constraint_function(c) for c in body.get("constraints", [])]
    met = [all(c(x) <= 0 for c in constraints if c) for x in trace.states[1:]]
    summary = {
        "steps": args.steps,
        "cost": trace.cost(body["cost"]["Q"], body["cost"]["R"]),
        "satisfaction": sum(met) / len(met),
        "failed_steps": sum(1 for a in trace.answers if a.status != "optimal"),
        "output": args.output,
    }
    if experiment is not None and experiment.result is not None:
        summary["experiment"] = {"status": experiment.status, "runs": experiment.result.runs,
                                 "satisfaction": experiment.result.satisfaction,
                                 "mean_cost": experiment.result.mean_cost}

    ks = list(range(args.steps + 1))
    figure, (phase, states, inputs) = plt.subplots(1, 3, figsize=(15, 4.5))
    xs = [x[0] for x in trace.states]
    ys = [x[1] for x in trace.states] if len(trace.states[0]) > 1 else [0.0] * len(xs)
    sampled = experiment.result.trajectories if experiment and experiment.result else None
    for index, run in enumerate(sampled.states if sampled else []):
        phase.plot([x[0] for x in run], [x[1] if len(x) > 1 else 0 for x in run], color="gray", lw=0.7,
                   alpha=0.6, label="experiment runs (drcd)" if index == 0 else None)
    phase.plot(xs, ys, "o-", ms=3, label="x(k)")
    phase.plot([z[0] for z in trace.nominal], [z[1] if len(z) > 1 else 0 for z in trace.nominal], "s--", ms=2,
               label="z(k) (tube center)")
    first_plan = trace.predicted[0]
    phase.plot([z[0] for z in first_plan], [z[1] if len(z) > 1 else 0 for z in first_plan], ":", label="first plan")
    if len(trace.states[0]) == 2 and any(constraints):
        import numpy as np

        gx = np.linspace(min(xs) - 1, max(xs) + 1, 120)
        gy = np.linspace(min(ys) - 2, max(ys) + 2, 120)
        for c in constraints:
            if c:
                values = np.array([[c([a, b]) for a in gx] for b in gy])
                phase.contour(gx, gy, values, levels=[0.0], colors="red")
                phase.contourf(gx, gy, values, levels=[0.0, values.max() + 1], colors="red", alpha=0.1)
    phase.set(xlabel="x1", ylabel="x2", title="phase plane (red: constraint violated)")
    phase.legend(fontsize=8)

    for i in range(len(trace.states[0])):
        xi = [x[i] for x in trace.states]
        zi = [z[i] for z in trace.nominal]
        width = max(abs(x[i] - z[i]) for x, z in zip(trace.states, trace.nominal))
        line, = states.plot(ks, xi, label=f"x{i + 1}")
        states.plot(ks[:-1], zi, "--", color=line.get_color(), label=f"z{i + 1}")
        states.fill_between(ks[:-1], [z - width for z in zi], [z + width for z in zi], color=line.get_color(),
                            alpha=0.15)
    states.set(xlabel="k", title="states, nominal z and tube z ± max|x − z|")
    states.legend(fontsize=8)

    for j in range(len(trace.inputs[0])):
        inputs.step(ks[:-1], [u[j] for u in trace.inputs], where="post", label=f"u{j + 1}")
        inputs.step(ks[:-1], [a.v[j] for a in trace.answers], "--", where="post", label=f"v{j + 1} (nominal)")
    bounds = body.get("input_bounds")
    if bounds:
        for value in bounds["lower"] + bounds["upper"]:
            inputs.axhline(value, color="gray", lw=0.8, ls=":")
    inputs.set(xlabel="k", title="inputs and bounds")
    inputs.legend(fontsize=8)
    figure.suptitle(f"tube MPC on drcd: lambda = {args.mismatch}, cost {summary['cost']:.1f}, "
                    f"satisfaction {summary['satisfaction']:.2f}")
    figure.tight_layout()
    figure.savefig(args.output, dpi=100)
    print(json.dumps(summary))
    return 0


if __name__ == "__main__":
    sys.exit(main())
