"""Typed views of drcd's answers (api/openapi.yaml's response schemas).

Each dataclass is built with ``from_json`` from the decoded answer and keeps
that answer whole in ``raw``, so that a member added to the contract later
is still reachable. Vectors are ``list[float]``, matrices ``list[list[float]]``
(rows); a number a diverged solve made non-finite is ``None``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

from .errors import Problem

Vector = list[float]
Matrix = list[list[float]]
Json = dict[str, Any]


def _vector(value: Any) -> Vector:
    return [float(v) if v is not None else float("nan") for v in (value or [])]


def _matrix(value: Any) -> Matrix:
    return [_vector(row) for row in (value or [])]


def _number(value: Any) -> float | None:
    return None if value is None else float(value)


@dataclass(frozen=True)
class ScenarioCount:
    """POST /v1/scenario-count: the simplified bound (real and rounded up) and the exact count."""

    simplified_bound: float
    simplified: int
    exact: int
    raw: Json = field(repr=False, compare=False, default_factory=dict)

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "ScenarioCount":
        return cls(float(data["simplified_bound"]), int(data["simplified"]), int(data["exact"]), dict(data))


@dataclass(frozen=True)
class MmdResult:
    """POST /v1/mmd: the unbiased MMD^2 estimate, its square root and the kernel bandwidth."""

    mmd2_unbiased: float
    mmd: float
    bandwidth: float
    raw: Json = field(repr=False, compare=False, default_factory=dict)

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "MmdResult":
        return cls(float(data["mmd2_unbiased"]), float(data["mmd"]), float(data["bandwidth"]), dict(data))


@dataclass(frozen=True)
class RadiusResult:
    """POST /v1/radius: the ambiguity radius epsilon and its terms."""

    epsilon: float
    concentration: float
    shift_mmd: float
    method: str  # "lemma1" or "bootstrap"
    resamples: int | None = None  # bootstrap only
    bandwidth: float | None = None  # bootstrap only
    raw: Json = field(repr=False, compare=False, default_factory=dict)

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "RadiusResult":
        return cls(
            epsilon=float(data["epsilon"]),
            concentration=float(data["concentration"]),
            shift_mmd=float(data.get("shift_mmd", 0.0)),
            method=str(data.get("method", "lemma1")),
            resamples=int(data["resamples"]) if "resamples" in data else None,
            bandwidth=_number(data.get("bandwidth")),
            raw=dict(data),
        )


@dataclass(frozen=True)
class TightenPoint:
    """The robust counterpart at one point x of POST /v1/tighten."""

    x: Vector
    robust_value: float | None
    satisfied: bool
    scenario_value: float | None = None
    regularizer: float | None = None
    argmax_scenario: int | None = None
    gradient: Vector | None = None
    certificate: Json | None = None  # kernel method: alpha, bandwidth, support points, ...
    status: str | None = None
    raw: Json = field(repr=False, compare=False, default_factory=dict)

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "TightenPoint":
        return cls(
            x=_vector(data.get("x")),
            robust_value=_number(data.get("robust_value")),
            satisfied=bool(data.get("satisfied", False)),
            scenario_value=_number(data.get("scenario_value")),
            regularizer=_number(data.get("regularizer")),
            argmax_scenario=data.get("argmax_scenario"),
            gradient=_vector(data["gradient"]) if "gradient" in data else None,
            certificate=data.get("certificate"),
            status=data.get("status"),
            raw=dict(data),
        )


@dataclass(frozen=True)
class TightenResult:
    """POST /v1/tighten: the robust values at the points, and ``a.x <= b_tightened`` for a linear constraint."""

    epsilon: float
    scenario_count: int
    method: Json
    points: list[TightenPoint]
    b_tightened: float | None = None  # linear constraints only
    linear: Json | None = None
    raw: Json = field(repr=False, compare=False, default_factory=dict)

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "TightenResult":
        linear = data.get("linear")
        return cls(
            epsilon=float(data["epsilon"]),
            scenario_count=int(data["scenario_count"]),
            method=dict(data.get("method") or {}),
            points=[TightenPoint.from_json(p) for p in data.get("points", [])],
            b_tightened=_number(linear.get("b_tightened")) if isinstance(linear, dict) else None,
            linear=linear,
            raw=dict(data),
        )


@dataclass(frozen=True)
class ConstraintReport:
    """One constraint of a solved program: its robust value and slack."""

    robust_value: float | None
    slack: float | None
    satisfied: bool

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "ConstraintReport":
        return cls(_number(data.get("robust_value")), _number(data.get("slack")), bool(data.get("satisfied")))


@dataclass(frozen=True)
class SolveResult:
    """POST /v1/solve: the solver's verdict and the solution (a failed solve is a status, not an error)."""

    status: str  # "optimal", "infeasible", "iteration_limit", ...
    x: Vector
    objective: float | None
    constraints: list[ConstraintReport]
    iterations: int
    solve_time_ms: float
    solver: str | None = None  # "sqp" or "ipopt"
    kkt_residual: float | None = None
    raw: Json = field(repr=False, compare=False, default_factory=dict)

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "SolveResult":
        return cls(
            status=str(data["status"]),
            x=_vector(data.get("x")),
            objective=_number(data.get("objective")),
            constraints=[ConstraintReport.from_json(c) for c in data.get("constraints", [])],
            iterations=int(data.get("iterations", 0)),
            solve_time_ms=float(data.get("solve_time_ms", 0.0)),
            solver=data.get("solver"),
            kkt_residual=_number(data.get("kkt_residual")),
            raw=dict(data),
        )


@dataclass(frozen=True)
class ControllerInfo:
    """A controller as drcd shows it (GET /v1/controllers/{id})."""

    id: str
    gain_K: Matrix  # m x n, u = K x
    scenario_count: int
    state_dimension: int  # n
    input_dimension: int  # m
    horizon: int  # N
    step: int  # the next step's k
    terminal_P: Matrix | None = None  # n x n
    nominal_state: Vector | None = None  # z(k)
    raw: Json = field(repr=False, compare=False, default_factory=dict)

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "ControllerInfo":
        return cls(
            id=str(data["id"]),
            gain_K=_matrix(data.get("gain_K")),
            scenario_count=int(data["scenario_count"]),
            state_dimension=int(data["state_dimension"]),
            input_dimension=int(data["input_dimension"]),
            horizon=int(data["horizon"]),
            step=int(data["step"]),
            terminal_P=_matrix(data["terminal_P"]) if "terminal_P" in data else None,
            nominal_state=_vector(data["nominal_state"]) if "nominal_state" in data else None,
            raw=dict(data),
        )


@dataclass(frozen=True)
class AdaptationReport:
    """What a step's online adaptation used (absent when adaptation is off)."""

    radius: Vector  # per state constraint
    shift: float
    concentration: float
    scenario_source: str  # "model", "mixed" or "residuals"
    window: int

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "AdaptationReport":
        return cls(
            _vector(data.get("radius")),
            float(data.get("shift", 0.0)),
            float(data.get("concentration", 0.0)),
            str(data.get("scenario_source", "model")),
            int(data.get("window", 0)),
        )


@dataclass(frozen=True)
class StepResult:
    """POST /v1/controllers/{id}/step: the input to apply and the plan.

    ``replayed`` is True when drcd answered with the stored answer of an
    earlier request with the same Idempotency-Key (no step was taken now).
    In a ``step`` event, ``x`` is the measured state of that step.
    """

    step: int  # k of this step
    u: Vector  # K (x - z) + v_0, length m
    v: Vector  # v_0
    nominal_state: Vector  # z(k)
    predicted_nominal: Matrix  # (N + 1) x n: z_0 = z(k) .. z_N
    status: str
    fallback: bool
    solve_time_ms: float
    iterations: int
    objective: float | None
    solver: str | None
    kkt_residual: float | None
    adaptation: AdaptationReport | None = None
    replayed: bool = False
    x: Vector | None = None
    raw: Json = field(repr=False, compare=False, default_factory=dict)

    @classmethod
    def from_json(cls, data: Mapping[str, Any], replayed: bool = False) -> "StepResult":
        adaptation = data.get("adaptation")
        return cls(
            step=int(data["step"]),
            u=_vector(data["u"]),
            v=_vector(data.get("v")),
            nominal_state=_vector(data.get("nominal_state")),
            predicted_nominal=_matrix(data.get("predicted_nominal")),
            status=str(data["status"]),
            fallback=bool(data.get("fallback", False)),
            solve_time_ms=float(data.get("solve_time_ms", 0.0)),
            iterations=int(data.get("iterations", 0)),
            objective=_number(data.get("objective")),
            solver=data.get("solver"),
            kkt_residual=_number(data.get("kkt_residual")),
            adaptation=AdaptationReport.from_json(adaptation) if isinstance(adaptation, dict) else None,
            replayed=replayed,
            x=_vector(data["x"]) if "x" in data else None,
            raw=dict(data),
        )


@dataclass(frozen=True)
class Trajectories:
    """A bounded sample of an experiment's runs: every ``stride``-th row of the first runs."""

    runs: list[int]  # the sampled runs' indices
    stride: int  # rows are x(0), x(s), x(2s), ...
    states: list[Matrix]  # per sampled run: rows of x
    inputs: list[Matrix]  # per sampled run: rows of u
    nominal: list[Matrix]  # per sampled run: rows of z

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "Trajectories":
        def rows_per_run(name: str) -> list[Matrix]:
            runs = data.get(name) or []
            return [[_vector(row) if isinstance(row, list) else [float(row)] for row in run] for run in runs]

        return cls(
            runs=[int(r) for r in data.get("runs", [])],
            stride=int(data.get("stride", 1)),
            states=rows_per_run("states"),
            inputs=rows_per_run("inputs"),
            nominal=rows_per_run("nominal"),
        )


@dataclass(frozen=True)
class ClosedLoopResult:
    """An experiment's aggregate over its finished runs."""

    runs: int
    steps: int
    satisfaction: float  # fraction of (run, step) pairs, k = 1..T, with every constraint met
    standard_error: float
    satisfaction_by_constraint: Vector
    satisfaction_by_step: Vector  # length T
    mean_cost: float | None
    cost_standard_error: float | None
    failed_steps: int
    solve_time_p50_ms: float
    solve_time_p99_ms: float
    radius_by_step: Vector | None = None  # with adaptation
    refreshed_by_step: Vector | None = None  # with adaptation
    trajectories: Trajectories | None = None
    raw: Json = field(repr=False, compare=False, default_factory=dict)

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "ClosedLoopResult":
        trajectories = data.get("trajectories")
        return cls(
            runs=int(data["runs"]),
            steps=int(data["steps"]),
            satisfaction=float(data["satisfaction"]),
            standard_error=float(data.get("standard_error", 0.0)),
            satisfaction_by_constraint=_vector(data.get("satisfaction_by_constraint")),
            satisfaction_by_step=_vector(data.get("satisfaction_by_step")),
            mean_cost=_number(data.get("mean_cost")),
            cost_standard_error=_number(data.get("cost_standard_error")),
            failed_steps=int(data.get("failed_steps", 0)),
            solve_time_p50_ms=float(data.get("solve_time_p50_ms", 0.0)),
            solve_time_p99_ms=float(data.get("solve_time_p99_ms", 0.0)),
            radius_by_step=_vector(data["radius_by_step"]) if "radius_by_step" in data else None,
            refreshed_by_step=_vector(data["refreshed_by_step"]) if "refreshed_by_step" in data else None,
            trajectories=Trajectories.from_json(trajectories) if isinstance(trajectories, dict) else None,
            raw=dict(data),
        )


FINISHED_STATUSES = frozenset({"done", "failed", "cancelled"})


@dataclass(frozen=True)
class Experiment:
    """A closed-loop experiment (GET /v1/experiments/{id})."""

    id: str
    status: str  # queued | running | done | failed | cancelled
    progress: float  # runs_done / runs
    runs: int
    runs_done: int
    steps: int
    result: ClosedLoopResult | None = None  # partial while running
    error: Problem | None = None  # why it failed
    raw: Json = field(repr=False, compare=False, default_factory=dict)

    @property
    def finished(self) -> bool:
        """True once the status is done, failed or cancelled."""
        return self.status in FINISHED_STATUSES

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "Experiment":
        result = data.get("result")
        error = data.get("error")
        return cls(
            id=str(data["id"]),
            status=str(data["status"]),
            progress=float(data.get("progress", 0.0)),
            runs=int(data["runs"]),
            runs_done=int(data.get("runs_done", 0)),
            steps=int(data["steps"]),
            result=ClosedLoopResult.from_json(result) if isinstance(result, dict) else None,
            error=Problem.from_json(error, int(error.get("status", 0))) if isinstance(error, dict) else None,
            raw=dict(data),
        )


@dataclass(frozen=True)
class Health:
    """GET /healthz."""

    status: str
    version: str | None = None

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "Health":
        return cls(str(data["status"]), data.get("version"))


@dataclass(frozen=True)
class Readiness:
    """GET /readyz: the workers, the queue and the DDS endpoint."""

    status: str
    workers: int
    workers_alive: int
    queue_depth: int
    queue_capacity: int
    dds: Json
    raw: Json = field(repr=False, compare=False, default_factory=dict)

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "Readiness":
        return cls(
            str(data["status"]),
            int(data["workers"]),
            int(data["workers_alive"]),
            int(data["queue_depth"]),
            int(data["queue_capacity"]),
            dict(data.get("dds") or {}),
            dict(data),
        )


@dataclass(frozen=True)
class Event:
    """One server-sent event of GET /v1/controllers/{id}/events.

    ``name`` is ``controller``, ``step``, ``reset``, ``deleted`` or
    ``dropped``; ``data`` the decoded JSON of its data lines; ``id`` the
    event's id (the step index of a ``step`` event) or None.
    """

    name: str
    data: Any
    id: str | None = None

    @property
    def step(self) -> StepResult | None:
        """The StepResult of a ``step`` event (its ``x`` set), else None."""
        return StepResult.from_json(self.data) if self.name == "step" and isinstance(self.data, dict) else None

    @property
    def controller(self) -> ControllerInfo | None:
        """The controller of a ``controller`` or ``reset`` event, else None."""
        if self.name in ("controller", "reset") and isinstance(self.data, dict) and "id" in self.data:
            return ControllerInfo.from_json(self.data)
        return None
