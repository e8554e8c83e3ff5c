"""The drcd client: one method per operation of api/openapi.yaml.

Request bodies are the JSON of the contract as Python mappings (the files
of examples/ loaded with json.load work as they are); keyword arguments are
merged into the body, so ``client.scenario_count(level=0.85, beta=0.15,
dimension=2)`` is the same request as ``client.scenario_count({...})``.
Vectors may be any sequence of numbers (lists, tuples, numpy arrays).
"""

from __future__ import annotations

import json
import time
import urllib.parse
from typing import Any, Callable, Generator, Iterator, Mapping, Sequence

from .errors import ConnectionFailed, NotFound, Timeout
from .events import parse_event_stream
from .models import (
    ControllerInfo,
    Event,
    Experiment,
    Health,
    MmdResult,
    RadiusResult,
    Readiness,
    ScenarioCount,
    SolveResult,
    StepResult,
    TightenResult,
)
from .transport import Response, Transport, error_from_response

ProgressCallback = Callable[[Experiment], None]


def _vector(x: Sequence[float]) -> list[float]:
    return [float(v) for v in x]


def _body(body: Mapping[str, Any] | None, fields: Mapping[str, Any]) -> dict[str, Any]:
    merged = dict(body or {})
    merged.update(fields)
    return merged


def _quote(object_id: str) -> str:
    return urllib.parse.quote(str(object_id), safe="")


def _id_of(thing: "str | Controller | ControllerInfo | Experiment") -> str:
    return thing if isinstance(thing, str) else thing.id


class Client:
    """A client of one drcd.

    ``base_url`` is drcd's address (``http://127.0.0.1:8080``), ``token`` a
    bearer token of drcd's ``--tokens`` file (None sends none), ``timeout``
    the seconds to wait for an answer (and the bound of all retry waits of
    one call), ``retries`` how often a 503, or a failed connection of an
    idempotent request, is tried again. A Client holds no connection and
    may be shared by threads.
    """

    def __init__(self, base_url: str, token: str | None = None, timeout: float = 30.0, retries: int = 3) -> None:
        self.base_url = base_url.rstrip("/")
        self._transport = Transport(base_url, token, timeout, retries)

    @property
    def timeout(self) -> float:
        return self._transport.timeout

    @property
    def retries(self) -> int:
        return self._transport.retries

    def __repr__(self) -> str:
        return f"Client({self.base_url!r}, token={'***' if self._transport.token else None})"

    # ---- the low-level request -------------------------------------------------------------

    def request(
        self,
        method: str,
        path: str,
        body: Any = None,
        *,
        data: bytes | None = None,
        headers: Mapping[str, str] | None = None,
        idempotent: bool | None = None,
        timeout: float | None = None,
        raise_for_status: bool = True,
    ) -> Response:
        """Any request: ``body`` is sent as JSON, ``data`` as raw bytes (Content-Type application/json).

        Idempotent by default for GET, HEAD and DELETE. An error status raises
        its DrcError unless ``raise_for_status`` is False.
        """
        if idempotent is None:
            idempotent = method.upper() in ("GET", "HEAD", "DELETE")
        return self._transport.request(method.upper(), path, json_body=body, data=data, headers=headers,
                                       idempotent=idempotent, timeout=timeout, raise_for_status=raise_for_status)

    @staticmethod
    def _deadline(deadline_ms: int | None, headers: dict[str, str] | None = None) -> dict[str, str]:
        headers = dict(headers or {})
        if deadline_ms is not None:
            headers["Drc-Deadline-Ms"] = str(int(deadline_ms))
        return headers

    def _compute(self, path: str, body: dict[str, Any], deadline_ms: int | None) -> Any:
        # The stateless operations change nothing on drcd: safe to repeat.
        return self.request("POST", path, body, headers=self._deadline(deadline_ms), idempotent=True).json

    # ---- robust counterparts and statistics (same JSON as `drc`) ------------------------------

    def tighten(self, body: Mapping[str, Any] | None = None, *, deadline_ms: int | None = None,
                **fields: Any) -> TightenResult:
        """POST /v1/tighten: the robust counterpart of one uncertain constraint at the points."""
        return TightenResult.from_json(self._compute("/v1/tighten", _body(body, fields), deadline_ms))

    def solve(self, body: Mapping[str, Any] | None = None, *, deadline_ms: int | None = None,
              **fields: Any) -> SolveResult:
        """POST /v1/solve: a distributionally robust scenario program (a failed solve is a status)."""
        return SolveResult.from_json(self._compute("/v1/solve", _body(body, fields), deadline_ms))

    def scenario_count(self, body: Mapping[str, Any] | None = None, *, deadline_ms: int | None = None,
                       **fields: Any) -> ScenarioCount:
        """POST /v1/scenario-count: e.g. ``scenario_count(level=0.85, beta=0.15, dimension=2)``."""
        return ScenarioCount.from_json(self._compute("/v1/scenario-count", _body(body, fields), deadline_ms))

    def mmd(self, body: Mapping[str, Any] | None = None, *, deadline_ms: int | None = None,
            **fields: Any) -> MmdResult:
        """POST /v1/mmd: the unbiased MMD between samples ``x`` and ``y`` (rows are points)."""
        return MmdResult.from_json(self._compute("/v1/mmd", _body(body, fields), deadline_ms))

    def radius(self, body: Mapping[str, Any] | None = None, *, deadline_ms: int | None = None,
               **fields: Any) -> RadiusResult:
        """POST /v1/radius: the MMD ambiguity radius (Lemma 1 with ``n``, or ``method="bootstrap"``)."""
        return RadiusResult.from_json(self._compute("/v1/radius", _body(body, fields), deadline_ms))

    # ---- controllers ---------------------------------------------------------------------------

    def create_controller(self, body: Mapping[str, Any] | None = None, *, deadline_ms: int | None = None,
                          **fields: Any) -> "Controller":
        """POST /v1/controllers: a new tube MPC controller (not retried on a failed connection)."""
        answer = self.request("POST", "/v1/controllers", _body(body, fields), headers=self._deadline(deadline_ms),
                              idempotent=False)
        return Controller(self, ControllerInfo.from_json(answer.json))

    def controller(self, controller_id: str) -> "Controller":
        """A handle on an existing controller (no request is sent)."""
        return Controller(self, None, controller_id)

    def list_controllers(self) -> list[ControllerInfo]:
        """GET /v1/controllers: the caller's controllers, oldest first."""
        answer = self.request("GET", "/v1/controllers")
        return [ControllerInfo.from_json(c) for c in answer.json.get("controllers", [])]

    def get_controller(self, controller: "str | Controller | ControllerInfo") -> ControllerInfo:
        """GET /v1/controllers/{id}."""
        return ControllerInfo.from_json(self.request("GET", f"/v1/controllers/{_quote(_id_of(controller))}").json)

    def delete_controller(self, controller: "str | Controller | ControllerInfo") -> None:
        """DELETE /v1/controllers/{id}: removes it and its stored state for good."""
        self.request("DELETE", f"/v1/controllers/{_quote(_id_of(controller))}")

    def step(self, controller: "str | Controller | ControllerInfo", x: Sequence[float], *,
             idempotency_key: str | None = None, deadline_ms: int | None = None) -> StepResult:
        """POST /v1/controllers/{id}/step at the measured state ``x`` (length n).

        With an ``idempotency_key`` the step may be repeated safely (and is
        retried after a failed connection); a repeat answers the stored step
        with ``replayed`` True.
        """
        headers = self._deadline(deadline_ms)
        if idempotency_key is not None:
            headers["Idempotency-Key"] = idempotency_key
        answer = self.request("POST", f"/v1/controllers/{_quote(_id_of(controller))}/step", {"x": _vector(x)},
                              headers=headers, idempotent=idempotency_key is not None)
        return StepResult.from_json(answer.json, replayed=answer.headers.get("idempotent-replayed") == "true")

    def reset(self, controller: "str | Controller | ControllerInfo", initial_state: Sequence[float], *,
              idempotency_key: str | None = None) -> ControllerInfo:
        """POST /v1/controllers/{id}/reset: z(0) = x(0) = ``initial_state``, k = 0."""
        headers = {"Idempotency-Key": idempotency_key} if idempotency_key is not None else {}
        answer = self.request("POST", f"/v1/controllers/{_quote(_id_of(controller))}/reset",
                              {"initial_state": _vector(initial_state)}, headers=headers,
                              idempotent=idempotency_key is not None)
        return ControllerInfo.from_json(answer.json)

    def events(self, controller: "str | Controller | ControllerInfo", *,
               timeout: float | None = None) -> Generator[Event, None, None]:
        """GET /v1/controllers/{id}/events: the controller's server-sent events, as they come.

        First a ``controller`` event (with the create request's ``body``),
        then the buffered ``step`` events, then each new ``step``, ``reset``
        or ``dropped``; the stream ends after ``deleted``. ``timeout`` is the
        longest silence tolerated (default: the client's timeout, at least
        45 s, since drcd sends a keepalive every 15 s); after it the
        generator raises Timeout. Closing the generator closes the stream.
        """
        read_timeout = timeout if timeout is not None else max(self.timeout, 45.0)
        path = f"/v1/controllers/{_quote(_id_of(controller))}/events"
        connection, response, _ = self._transport.open(
            "GET", path, headers={"Accept": "text/event-stream"}, idempotent=True, timeout=read_timeout)
        if response.status >= 400:
            answer = self._read_error(connection, response)
            raise error_from_response(answer)

        def lines() -> Iterator[bytes]:
            while True:
                try:
                    line = response.readline()
                except TimeoutError as error:
                    raise Timeout(f"GET {path}: no event or keepalive for {read_timeout:g} s") from error
                except OSError as error:
                    raise ConnectionFailed(f"GET {path}: stream cut off: {error}") from error
                if not line:
                    return
                yield line

        try:
            for event in parse_event_stream(lines()):
                yield event
                if event.name == "deleted":
                    return
        finally:
            connection.close()

    @staticmethod
    def _read_error(connection: Any, response: Any) -> Response:
        try:
            body = response.read()
        finally:
            connection.close()
        headers = {name.lower(): value for name, value in response.getheaders()}
        answer = Response(response.status, headers, body, content_type=headers.get("content-type", ""))
        try:
            answer.json = json.loads(body) if body else None
        except ValueError:
            answer.json = None
        return answer

    # ---- experiments ---------------------------------------------------------------------------

    def create_experiment(self, body: Mapping[str, Any] | None = None, **fields: Any) -> Experiment:
        """POST /v1/experiments: R closed-loop runs of T steps, queued (not retried on a failed connection)."""
        return Experiment.from_json(self.request("POST", "/v1/experiments", _body(body, fields),
                                                 idempotent=False).json)

    def list_experiments(self) -> list[Experiment]:
        """GET /v1/experiments: the caller's experiments, oldest first."""
        return [Experiment.from_json(e) for e in self.request("GET", "/v1/experiments").json.get("experiments", [])]

    def get_experiment(self, experiment: "str | Experiment") -> Experiment:
        """GET /v1/experiments/{id}: progress and the (partial) result."""
        return Experiment.from_json(self.request("GET", f"/v1/experiments/{_quote(_id_of(experiment))}").json)

    def cancel_experiment(self, experiment: "str | Experiment") -> Experiment:
        """DELETE /v1/experiments/{id}: cancels it (a finished one is returned unchanged)."""
        return Experiment.from_json(self.request("DELETE", f"/v1/experiments/{_quote(_id_of(experiment))}").json)

    delete_experiment = cancel_experiment

    def wait(self, experiment: "str | Experiment", progress: ProgressCallback | None = None,
             poll_interval: float = 0.5, timeout: float | None = None) -> Experiment:
        """Polls the experiment until it is done, failed or cancelled and returns it.

        ``progress(experiment)`` is called with the first poll's answer and
        with every later one whose status or runs_done changed. ``timeout``
        (seconds, None = no bound) raises Timeout when passed.
        """
        start = time.monotonic()
        seen: tuple[str, int] | None = None
        while True:
            current = self.get_experiment(experiment)
            if progress is not None and (current.status, current.runs_done) != seen:
                seen = (current.status, current.runs_done)
                progress(current)
            if current.finished:
                return current
            if timeout is not None and time.monotonic() - start + poll_interval > timeout:
                raise Timeout(f"experiment {current.id} still {current.status} after {timeout:g} s")
            time.sleep(poll_interval)

    # ---- operations ----------------------------------------------------------------------------

    def healthz(self) -> Health:
        """GET /healthz: liveness."""
        return Health.from_json(self.request("GET", "/healthz").json)

    def readyz(self) -> Readiness:
        """GET /readyz: readiness; a drcd that is not ready raises Unavailable (not retried)."""
        return Readiness.from_json(self._transport.request("GET", "/readyz", idempotent=True, retries=0).json)

    def metrics(self) -> str:
        """GET /metrics: the Prometheus text exposition."""
        return self.request("GET", "/metrics").text

    def openapi(self) -> str:
        """GET /v1/openapi.yaml: the contract drcd was built with, as YAML text."""
        return self.request("GET", "/v1/openapi.yaml").text


def parse_metrics(text: str) -> dict[str, float]:
    """The samples of a Prometheus text exposition: ``{'name{labels}': value}``."""
    samples: dict[str, float] = {}
    for line in text.splitlines():
        if not line or line.startswith("#"):
            continue
        name, _, value = line.rpartition(" ")
        try:
            samples[name.strip()] = float(value)
        except ValueError:
            continue
    return samples


class Controller:
    """A controller on drcd: ``step``, ``reset``, ``get``, ``delete``, ``events``.

    Made by :meth:`Client.create_controller` (or :meth:`Client.controller`
    for an existing id). ``info`` is the last ControllerInfo drcd answered.
    As a context manager it deletes the controller on exit.
    """

    def __init__(self, client: Client, info: ControllerInfo | None, controller_id: str | None = None) -> None:
        self.client = client
        self.info = info
        self.id: str = info.id if info is not None else str(controller_id)

    def __repr__(self) -> str:
        return f"Controller({self.id!r})"

    def step(self, x: Sequence[float], *, idempotency_key: str | None = None,
             deadline_ms: int | None = None) -> StepResult:
        """One control step at the measured state x(k): u(k) and the plan."""
        return self.client.step(self.id, x, idempotency_key=idempotency_key, deadline_ms=deadline_ms)

    def reset(self, x0: Sequence[float], *, idempotency_key: str | None = None) -> ControllerInfo:
        """Starts again from z(0) = x(0) = x0, k = 0."""
        self.info = self.client.reset(self.id, x0, idempotency_key=idempotency_key)
        return self.info

    def get(self) -> ControllerInfo:
        """The controller now (its step k and nominal state z(k))."""
        self.info = self.client.get_controller(self.id)
        return self.info

    def delete(self) -> None:
        """Deletes the controller on drcd."""
        self.client.delete_controller(self.id)

    def events(self, *, timeout: float | None = None) -> Generator[Event, None, None]:
        """Its server-sent events (see :meth:`Client.events`)."""
        return self.client.events(self.id, timeout=timeout)

    def __enter__(self) -> "Controller":
        return self

    def __exit__(self, *exc_info: object) -> None:
        try:
            self.delete()
        except NotFound:
            pass  # deleted already
