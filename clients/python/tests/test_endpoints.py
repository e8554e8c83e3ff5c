"""Every endpoint of api/openapi.yaml through drc_client, against the live drcd."""

from __future__ import annotations

import math
import sys
import unittest

import drc_client
from drc_client import (
    Controller,
    ControllerInfo,
    DeadlineExceeded,
    Experiment,
    InvalidRequest,
    MalformedJson,
    NotFound,
    StepResult,
    Unauthorized,
    UnsupportedMediaType,
    parse_metrics,
)

import support


class InstalledPackage(unittest.TestCase):
    def test_imported_from_the_venv_with_its_marker(self) -> None:
        # The wrapper installed the package with pip: it must come from there, typed.
        self.assertTrue(drc_client.__file__.startswith(sys.prefix), drc_client.__file__)
        marker = drc_client.__file__.replace("__init__.py", "py.typed")
        with open(marker, encoding="utf-8"):
            pass


class StatelessOperations(unittest.TestCase):
    """The same numbers as the README's `drc` examples (tests/CMakeLists.txt's readme_example_*)."""

    def setUp(self) -> None:
        self.client = support.client()

    def test_scenario_count_by_keywords_and_by_body(self) -> None:
        by_keywords = self.client.scenario_count(level=0.85, beta=0.15, dimension=2)
        self.assertEqual(by_keywords.exact, 22)
        self.assertEqual(by_keywords.simplified, 35)
        # 2/(1-p) ((d-1) ln 2 - ln beta), computed here.
        support.relative_close(self, by_keywords.simplified_bound, 2 / 0.15 * (math.log(2) - math.log(0.15)),
                               "simplified bound")
        self.assertEqual(self.client.scenario_count(support.example("scenario-count")), by_keywords)

    def test_tighten_linear_and_kernel(self) -> None:
        linear = self.client.tighten(support.example("tighten-linear"))
        assert linear.b_tightened is not None
        self.assertAlmostEqual(linear.b_tightened, 2.662922, places=6)
        self.assertEqual(linear.scenario_count, 10)
        self.assertEqual(linear.points[0].x, [10.0, 2.0])
        self.assertTrue(linear.points[0].satisfied)
        kernel = self.client.tighten(support.example("tighten-kernel"), deadline_ms=30000)
        self.assertIsNone(kernel.b_tightened)
        self.assertTrue(kernel.points[0].satisfied)
        self.assertIn("alpha", kernel.points[0].certificate or {})

    def test_solve(self) -> None:
        answer = self.client.solve(support.example("solve"))
        self.assertEqual(answer.status, "optimal")
        self.assertEqual(len(answer.x), 2)
        # The objective is (x1 - 2)^2 + (x2 - 1)^2 at the answer's x.
        assert answer.objective is not None
        support.relative_close(self, answer.objective, (answer.x[0] - 2) ** 2 + (answer.x[1] - 1) ** 2, "objective")
        self.assertTrue(all(c.satisfied for c in answer.constraints))

    def test_mmd(self) -> None:
        answer = self.client.mmd(support.example("mmd"))
        self.assertAlmostEqual(answer.mmd2_unbiased, 0.46593, places=5)
        support.relative_close(self, answer.mmd, math.sqrt(answer.mmd2_unbiased), "mmd = sqrt(mmd2)")

    def test_radius_lemma1_and_bootstrap(self) -> None:
        lemma1 = self.client.radius(support.example("radius"))
        self.assertEqual(lemma1.method, "lemma1")
        # sqrt(C/N) + sqrt(2 C ln(1/alpha) / N), C = 1, N = 34, alpha = 0.05.
        support.relative_close(self, lemma1.concentration, math.sqrt(1 / 34) + math.sqrt(2 * math.log(20) / 34),
                               "Lemma 1")
        bootstrap = self.client.radius(support.example("radius-bootstrap"))
        self.assertEqual((bootstrap.method, bootstrap.resamples), ("bootstrap", 200))
        self.assertAlmostEqual(bootstrap.concentration, 0.16254, places=5)


class Controllers(unittest.TestCase):
    def setUp(self) -> None:
        self.client = support.client()

    def test_create_step_reset_get_list_delete(self) -> None:
        controller = self.client.create_controller(support.example("controller-pexp"))
        self.assertIsInstance(controller, Controller)
        info = controller.info
        assert info is not None
        self.assertEqual((info.state_dimension, info.input_dimension, info.horizon, info.step), (2, 1, 10, 0))
        self.assertEqual(info.nominal_state, [10.0, 0.0])
        self.assertIn(controller.id, [c.id for c in self.client.list_controllers()])

        first = controller.step([10, 0])
        self.assertIsInstance(first, StepResult)
        self.assertEqual((first.step, first.status, first.fallback, first.replayed), (0, "optimal", False, False))
        self.assertEqual(len(first.predicted_nominal), 11)
        self.assertEqual(first.nominal_state, [10.0, 0.0])
        # u = K (x - z) + v_0 with x = z at step 0: u = v_0.
        support.relative_close(self, first.u[0], first.v[0], "u = v at x = z")
        self.assertAlmostEqual(first.u[0], -1.5711, places=4)  # the README's first step

        second = controller.step([9.9, -2.9])
        # u = K (x - z(1)) + v_0, z(1) the first plan's z_1: checked with the gain drcd reported.
        z1 = first.predicted_nominal[1]
        self.assertEqual(second.nominal_state, z1)
        feedback = sum(k * (x - z) for k, x, z in zip(info.gain_K[0], [9.9, -2.9], z1))
        support.relative_close(self, second.u[0], feedback + second.v[0], "u = K (x - z) + v")
        self.assertEqual(controller.get().step, 2)
        self.assertEqual(self.client.get_controller(controller.id).nominal_state, second.predicted_nominal[1])

        after_reset = controller.reset([10, 0])
        self.assertIsInstance(after_reset, ControllerInfo)
        self.assertEqual((after_reset.step, after_reset.nominal_state), (0, [10.0, 0.0]))
        again = controller.step([10, 0])
        self.assertEqual((again.step, again.u), (0, first.u))  # the same scenarios: the same first step

        controller.delete()
        with self.assertRaises(NotFound) as caught:
            controller.get()
        self.assertEqual(caught.exception.status, 404)
        self.assertEqual(caught.exception.type, "urn:drc:problem:not-found")
        self.assertNotIn(controller.id, [c.id for c in self.client.list_controllers()])

    def test_context_manager_deletes(self) -> None:
        with self.client.create_controller(support.example("controller-pbox")) as controller:
            self.assertEqual(controller.step([10, 0]).step, 0)
            handle = self.client.controller(controller.id)
            self.assertEqual(handle.get().step, 1)
        with self.assertRaises(NotFound):
            self.client.get_controller(controller.id)
        with self.assertRaises(NotFound):
            self.client.delete_controller(controller.id)

    def test_idempotency_key(self) -> None:
        with self.client.create_controller(support.example("controller-pexp")) as controller:
            taken = controller.step([10, 0], idempotency_key="py-step-0")
            repeated = controller.step([10, 0], idempotency_key="py-step-0")
            self.assertFalse(taken.replayed)
            self.assertTrue(repeated.replayed)
            self.assertEqual(repeated.u, taken.u)
            self.assertEqual(controller.get().step, 1)  # one step, not two
            with self.assertRaises(InvalidRequest) as caught:
                controller.step([9, 0], idempotency_key="py-step-0")
            self.assertEqual(caught.exception.field, "/headers/idempotency-key")
            reset = controller.reset([10, 0], idempotency_key="py-reset-0")
            self.assertEqual(reset.step, 0)
            self.assertEqual(controller.reset([10, 0], idempotency_key="py-reset-0").step, 0)

    def test_deadline_header(self) -> None:
        body = support.example("controller-pexp")
        body["constraints"][0]["method"] = {"name": "kernel", "epsilon": 0.1}  # a solve of 5 ms and more
        with self.client.create_controller(body) as controller:
            with self.assertRaises(InvalidRequest) as caught:
                controller.step([10, 0], deadline_ms=3_600_000)  # above drcd's --max-deadline-ms
            self.assertEqual(caught.exception.field, "/headers/drc-deadline-ms")
            self.assertEqual(caught.exception.status, 422)
            with self.assertRaises(DeadlineExceeded) as late:
                controller.step([10, 0], deadline_ms=1)
            self.assertEqual(late.exception.status, 504)
            self.assertEqual(controller.step([10, 0], deadline_ms=30000).step, 0)


class Errors(unittest.TestCase):
    """Problem answers as exceptions carrying drcd's field pointer."""

    def setUp(self) -> None:
        self.client = support.client()

    def test_a_ragged_matrix_names_its_row(self) -> None:
        body = support.example("controller-pexp")
        body["system"]["A"] = [[1, 1], [0]]
        with self.assertRaises(InvalidRequest) as caught:
            self.client.create_controller(body)
        error = caught.exception
        self.assertEqual((error.status, error.type, error.title), (422, "urn:drc:problem:invalid-argument",
                                                                   "Invalid request"))
        self.assertEqual(error.field, "/system/A/1")
        self.assertIn("row 0", error.detail)
        self.assertTrue(error.instance)  # the request id of drcd's log line
        self.assertIn("/system/A/1", str(error))

    def test_dimension_mismatch_unknown_field_and_bad_state(self) -> None:
        body = support.example("controller-pexp")
        body["system"]["A"] = [[1, 1, 0], [0, 1, 0], [0, 0, 1]]
        with self.assertRaises(InvalidRequest) as caught:
            self.client.create_controller(body)
        self.assertEqual(caught.exception.field, "/system/B")
        body = support.example("tighten-linear")
        body["method"]["epsilonn"] = 0.1
        with self.assertRaises(InvalidRequest) as caught:
            self.client.tighten(body)
        self.assertEqual(caught.exception.field, "/method/epsilonn")
        with self.client.create_controller(support.example("controller-pexp")) as controller:
            with self.assertRaises(InvalidRequest) as caught:
                controller.step([1, 2, 3])
            self.assertEqual(caught.exception.field, "/x")
            with self.assertRaises(ValueError):
                controller.step([float("nan"), 0])  # refused before it is sent: JSON has no NaN

    def test_malformed_json_and_media_type(self) -> None:
        with self.assertRaises(MalformedJson) as caught:
            self.client.request("POST", "/v1/tighten", data=b'{"constraint": ')
        self.assertEqual((caught.exception.status, caught.exception.type), (400, "urn:drc:problem:malformed-json"))
        with self.assertRaises(UnsupportedMediaType):
            self.client.request("POST", "/v1/tighten", data=b"{}", headers={"Content-Type": "text/plain"})

    def test_unknown_objects(self) -> None:
        with self.assertRaises(NotFound):
            self.client.get_controller("c-unknown")
        with self.assertRaises(NotFound):
            self.client.step("c-unknown", [10, 0])
        with self.assertRaises(NotFound):
            self.client.get_experiment("e-unknown")


class Tokens(unittest.TestCase):
    def test_401_without_or_with_a_wrong_token(self) -> None:
        for token in (None, "not-a-token"):
            with self.subTest(token=token):
                with self.assertRaises(Unauthorized) as caught:
                    support.client(token=token).list_controllers()
                self.assertEqual(caught.exception.status, 401)
                self.assertTrue(caught.exception.headers.get("www-authenticate", "").startswith("Bearer"))
        with self.assertRaises(Unauthorized):
            support.client(token=None).create_controller(support.example("controller-pexp"))
        # Health needs no token.
        self.assertEqual(support.client(token=None).healthz().status, "ok")

    def test_objects_belong_to_their_token(self) -> None:
        mine = support.client()
        other = support.client(token=support.setting("DRC_TEST_OTHER_TOKEN"))
        with mine.create_controller(support.example("controller-pexp")) as controller:
            self.assertNotIn(controller.id, [c.id for c in other.list_controllers()])
            with self.assertRaises(NotFound):
                other.get_controller(controller.id)
            with self.assertRaises(NotFound):
                other.step(controller.id, [10, 0])
            self.assertEqual(controller.get().step, 0)


class Experiments(unittest.TestCase):
    def setUp(self) -> None:
        self.client = support.client()

    def test_wait_with_progress_until_done(self) -> None:
        body = support.example("experiment-small")  # 4 runs of 10 steps
        created = self.client.create_experiment(body)
        self.assertIsInstance(created, Experiment)
        self.assertEqual((created.runs, created.steps), (4, 10))
        self.assertIn(created.status, ("queued", "running", "done"))
        self.assertIn(created.id, [e.id for e in self.client.list_experiments()])
        seen: list[Experiment] = []
        done = self.client.wait(created, progress=seen.append, poll_interval=0.1, timeout=120)
        self.assertEqual(done.status, "done")
        self.assertTrue(done.finished)
        self.assertEqual((done.runs_done, done.progress), (4, 1.0))
        self.assertTrue(seen and seen[-1].status == "done")
        runs_done = [e.runs_done for e in seen]
        self.assertEqual(runs_done, sorted(runs_done))
        self.assertEqual(len(set((e.status, e.runs_done) for e in seen)), len(seen))  # called on changes only
        result = done.result
        assert result is not None
        self.assertEqual((result.runs, result.steps, len(result.satisfaction_by_step)), (4, 10, 10))
        # satisfaction is the mean over steps of satisfaction_by_step (every step has 4 runs).
        support.relative_close(self, result.satisfaction, sum(result.satisfaction_by_step) / 10, "satisfaction")
        self.assertEqual(self.client.get_experiment(created.id).result, result)
        # The sampled trajectories: all 4 runs (at most 5 are kept), stride 1 for 10 steps.
        trajectories = result.trajectories
        assert trajectories is not None, "the result has no trajectories"
        self.assertEqual((trajectories.runs, trajectories.stride), ([0, 1, 2, 3], 1))
        self.assertEqual([len(run) for run in trajectories.states], [11] * 4)  # x(0..T)
        self.assertEqual([len(run) for run in trajectories.inputs], [10] * 4)  # u(0..T-1)
        self.assertTrue(all(run[0] == body["initial_state"] for run in trajectories.states))
        # Satisfaction and cost recomputed here from the trajectories: the P-exp
        # constraint -5 + exp(0.1 x1) - x2 <= 0 at x(1..T), cost sum_k<T x'x + u'u.
        met = sum(1 for run in trajectories.states for x in run[1:] if -5 + math.exp(0.1 * x[0]) - x[1] <= 0)
        support.relative_close(self, met / 40, result.satisfaction, "satisfaction from the trajectories")
        costs = [math.fsum(x[0] ** 2 + x[1] ** 2 + u[0] ** 2 for x, u in zip(states, inputs))
                 for states, inputs in zip(trajectories.states, trajectories.inputs)]
        assert result.mean_cost is not None
        support.relative_close(self, sum(costs) / 4, result.mean_cost, "mean cost from the trajectories")
        # Cancelling a finished experiment returns it unchanged.
        self.assertEqual(self.client.delete_experiment(created.id).status, "done")

    def test_cancel(self) -> None:
        body = support.example("experiment-small")
        body.update(runs=200, steps=50)
        created = self.client.create_experiment(body)
        cancelled = self.client.cancel_experiment(created.id)
        self.assertEqual(cancelled.status, "cancelled")
        self.assertLess(cancelled.runs_done, 200)
        self.assertEqual(self.client.wait(created.id, poll_interval=0.1, timeout=30).status, "cancelled")

    def test_invalid_experiment_names_the_field(self) -> None:
        body = support.example("experiment-small")
        body["runs"] = 0
        with self.assertRaises(InvalidRequest) as caught:
            self.client.create_experiment(body)
        self.assertEqual(caught.exception.field, "/runs")


class Operations(unittest.TestCase):
    def test_health_ready_metrics_openapi(self) -> None:
        client = support.client()
        health = client.healthz()
        self.assertEqual(health.status, "ok")
        self.assertTrue(health.version)
        ready = client.readyz()
        self.assertEqual((ready.status, ready.workers_alive), ("ready", ready.workers))
        self.assertGreaterEqual(ready.queue_capacity, 1)
        self.assertIn("enabled", ready.dds)
        client.scenario_count(level=0.85, beta=0.15, dimension=2)
        text = client.metrics()
        self.assertIn("# TYPE", text)
        samples = parse_metrics(text)
        ours = [v for k, v in samples.items() if "/v1/scenario-count" in k and k.startswith("drcd_")]
        self.assertTrue(ours and max(ours) >= 1, "no metric counts /v1/scenario-count")
        yaml = client.openapi()
        self.assertTrue(yaml.startswith("openapi: 3.1.0\n"))
        self.assertEqual(yaml, (support.source() / "api" / "openapi.yaml").read_text())


if __name__ == "__main__":
    unittest.main()
