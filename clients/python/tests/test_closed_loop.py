"""The Python client's closed loop on drcd = `drc-dds plant --in-process`, to 1e-9.

drc-dds draws the plant noise w(k) with drcd's seeded C++ generator, which
Python cannot reproduce; it prints each run's realized states x(0..T) and
inputs u(0..T-1), so the disturbances are recovered exactly enough from its
own plant equation, w(k) = x(k+1) - (A + lambda I) x(k) - B u(k), and
replayed by the Python plant (drc_client.LinearPlant). The Python loop then
takes its inputs from drcd over HTTP and moves its own plant with them:
equal inputs, states, cost and satisfaction show both loops are the same
loop. A second run checks the reset between runs (drc-dds resets its
controller to x(0) there, keeping the scenarios).
"""

from __future__ import annotations

import json
import math
import subprocess
import unittest

from drc_client import LinearPlant, replayed_disturbance, run_closed_loop
from drc_client.plant import mat_vec

import support

STEPS = 15
RUNS = 2
LAMBDA = 0.1
SEED = 3


class ClosedLoopEqualsInProcess(unittest.TestCase):
    def test_pexp_loop_over_http_equals_drc_dds_in_process(self) -> None:
        controller_file = support.source() / "examples" / "controller-pexp.json"
        body = support.example("controller-pexp")
        completed = subprocess.run(
            [support.setting("DRC_TEST_DRC_DDS"), "plant", "--controller", str(controller_file), "--in-process",
             "--steps", str(STEPS), "--runs", str(RUNS), "--lambda", str(LAMBDA), "--seed", str(SEED)],
            capture_output=True, text=True, timeout=120)
        self.assertEqual(completed.returncode, 0, completed.stderr)
        local = json.loads(completed.stdout)
        self.assertEqual((local["transport"], local["runs"], local["steps"]), ("in_process", RUNS, STEPS))
        self.assertEqual(len(local["states"]), RUNS)

        a, b = body["system"]["A"], body["system"]["B"]
        q, r = body["cost"]["Q"], body["cost"]["R"]
        a_plant = [[a[i][j] + (LAMBDA if i == j else 0.0) for j in range(2)] for i in range(2)]
        costs: list[float] = []
        met_steps = 0
        client = support.client(timeout=60)
        with client.create_controller(body) as controller:
            for run in range(RUNS):
                states = local["states"][run]
                inputs = [[u] for u in local["inputs"][run]]  # m = 1: one number per step
                self.assertEqual((len(states), len(inputs)), (STEPS + 1, STEPS))
                self.assertEqual(states[0], body["initial_state"])
                noise = [
                    [x1 - ax - bu for x1, ax, bu in zip(states[k + 1], mat_vec(a_plant, states[k]), mat_vec(b, inputs[k]))]
                    for k in range(STEPS)
                ]
                # The recovered noise looks like the model's: N(0, 0.1 I), not zero, not huge.
                self.assertTrue(all(0 < math.hypot(*w) < 2.5 for w in noise), noise)
                if run > 0:
                    self.assertEqual(controller.reset(body["initial_state"]).step, 0)
                plant = LinearPlant(a, b, body["initial_state"], LAMBDA, disturbance=replayed_disturbance(noise))
                trace = run_closed_loop(controller, plant, STEPS)
                for k in range(STEPS):
                    support.relative_close(self, trace.inputs[k][0], inputs[k][0], f"run {run} u({k})")
                    self.assertEqual(trace.answers[k].step, k)
                    self.assertEqual(trace.answers[k].status, "optimal")
                for k in range(STEPS + 1):
                    for i in range(2):
                        support.relative_close(self, trace.states[k][i], states[k][i], f"run {run} x({k})[{i}]")
                costs.append(trace.cost(q, r))
                # The P-exp constraint -5 + exp(0.1 x1) - x2 <= 0 at x(1..T), evaluated here.
                met_steps += sum(1 for x in trace.states[1:] if -5 + math.exp(0.1 * x[0]) - x[1] <= 0)
                self.assertEqual(controller.get().step, STEPS)
        support.relative_close(self, sum(costs) / RUNS, local["mean_cost"], "mean cost")
        support.relative_close(self, met_steps / (RUNS * STEPS), local["satisfaction"], "satisfaction")
        self.assertEqual(local["failed_steps"], 0)


if __name__ == "__main__":
    unittest.main()
