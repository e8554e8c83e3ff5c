"""A simulated linear plant and the closed loop of a drcd controller on it.

The plant is the paper's (and drcd's experiments'):
``x(k+1) = (A + lambda D) x(k) + B u(k) + w(k)``, D the identity unless
given. The disturbance w(k) is a function of k: Gaussian draws of a
covariance (:func:`gaussian_disturbance`, Python's own generator, so not
drcd's draws for the same seed) or a given sequence
(:func:`replayed_disturbance`), e.g. recovered from another loop's states.
Plain lists, no numpy needed.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass, field
from typing import Callable, Sequence

from .client import Controller
from .models import Matrix, StepResult, Vector

Disturbance = Callable[[int], Sequence[float]]


def mat_vec(a: Sequence[Sequence[float]], x: Sequence[float]) -> Vector:
    """a x for an n x m matrix of rows and a length-m vector."""
    return [math.fsum(a_ij * x_j for a_ij, x_j in zip(row, x)) for row in a]


def quadratic(x: Sequence[float], q: Sequence[Sequence[float]]) -> float:
    """x' q x."""
    return math.fsum(x_i * v for x_i, v in zip(x, mat_vec(q, x)))


def cholesky(covariance: Sequence[Sequence[float]]) -> Matrix:
    """L with L L' = covariance (positive semidefinite; zero pivots give zero columns)."""
    n = len(covariance)
    low = [[0.0] * n for _ in range(n)]
    for i in range(n):
        for j in range(i + 1):
            s = covariance[i][j] - math.fsum(low[i][k] * low[j][k] for k in range(j))
            if i == j:
                low[i][j] = math.sqrt(max(s, 0.0))
            else:
                low[i][j] = s / low[j][j] if low[j][j] > 0 else 0.0
    return low


def gaussian_disturbance(covariance: Sequence[Sequence[float]], seed: int = 1) -> Disturbance:
    """w(k) ~ N(0, covariance), independent over k, from random.Random(seed)."""
    low = cholesky(covariance)
    rng = random.Random(seed)
    cache: dict[int, Vector] = {}

    def draw(k: int) -> Vector:
        while len(cache) <= k:
            cache[len(cache)] = mat_vec(low, [rng.gauss(0.0, 1.0) for _ in low])
        return cache[k]

    return draw


def replayed_disturbance(disturbances: Sequence[Sequence[float]]) -> Disturbance:
    """w(k) = disturbances[k]."""
    rows = [list(map(float, w)) for w in disturbances]
    return lambda k: rows[k]


class LinearPlant:
    """x(k+1) = (A + mismatch_lambda D) x(k) + B u(k) + w(k), from x(0) = x0."""

    def __init__(
        self,
        A: Sequence[Sequence[float]],
        B: Sequence[Sequence[float]],
        x0: Sequence[float],
        mismatch_lambda: float = 0.0,
        mismatch_pattern: Sequence[Sequence[float]] | None = None,
        disturbance: Disturbance | None = None,
    ) -> None:
        n = len(A)
        pattern = mismatch_pattern or [[1.0 if i == j else 0.0 for j in range(n)] for i in range(n)]
        self.a: Matrix = [[A[i][j] + mismatch_lambda * pattern[i][j] for j in range(n)] for i in range(n)]
        self.b: Matrix = [list(map(float, row)) for row in B]
        self.x: Vector = list(map(float, x0))
        self.k = 0
        self.disturbance = disturbance

    def apply(self, u: Sequence[float]) -> Vector:
        """Moves the state to x(k+1) under u(k) and returns it."""
        ax = mat_vec(self.a, self.x)
        bu = mat_vec(self.b, u)
        w = self.disturbance(self.k) if self.disturbance else [0.0] * len(self.x)
        self.x = [ax_i + bu_i + w_i for ax_i, bu_i, w_i in zip(ax, bu, w)]
        self.k += 1
        return self.x


@dataclass
class ClosedLoopTrace:
    """One closed-loop run: x(0..T), u(0..T-1), z(0..T-1) and every step's answer."""

    states: list[Vector] = field(default_factory=list)  # T + 1 rows
    inputs: list[Vector] = field(default_factory=list)  # T rows
    nominal: list[Vector] = field(default_factory=list)  # T rows: z(k) of step k
    predicted: list[Matrix] = field(default_factory=list)  # per step: z_0..z_N of its plan
    answers: list[StepResult] = field(default_factory=list)

    def cost(self, Q: Sequence[Sequence[float]], R: Sequence[Sequence[float]]) -> float:
        """sum over k < T of x(k)'Q x(k) + u(k)'R u(k) (drcd's closed-loop cost)."""
        return math.fsum(quadratic(x, Q) + quadratic(u, R) for x, u in zip(self.states, self.inputs))


def run_closed_loop(
    controller: Controller,
    plant: LinearPlant,
    steps: int,
    progress: Callable[[int, StepResult], None] | None = None,
) -> ClosedLoopTrace:
    """``steps`` steps of the loop: measure x(k), step the controller on drcd, apply u(k)."""
    trace = ClosedLoopTrace(states=[list(plant.x)])
    for k in range(steps):
        answer = controller.step(plant.x)
        trace.inputs.append(answer.u)
        trace.nominal.append(answer.nominal_state)
        trace.predicted.append(answer.predicted_nominal)
        trace.answers.append(answer)
        trace.states.append(list(plant.apply(answer.u)))
        if progress is not None:
            progress(k, answer)
    return trace
