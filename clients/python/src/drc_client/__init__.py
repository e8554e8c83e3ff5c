"""drc_client: a Python client of drcd (api/openapi.yaml), standard library only.

    from drc_client import Client
    client = Client("http://127.0.0.1:8080", token=None)
    with client.create_controller(json.load(open("examples/controller-pexp.json"))) as controller:
        answer = controller.step([10, 0])   # StepResult: answer.u, answer.predicted_nominal, ...
"""

from .client import Client, Controller, parse_metrics
from .errors import (
    ConnectionFailed,
    DeadlineExceeded,
    DrcError,
    InsufficientStorage,
    InvalidRequest,
    MalformedJson,
    MethodNotAllowed,
    NotFound,
    Overloaded,
    PayloadTooLarge,
    Problem,
    QuotaExceeded,
    ResourceLimit,
    ServerError,
    Timeout,
    Unauthorized,
    Unavailable,
    UnsupportedMediaType,
)
from .events import parse_event_stream
from .models import (
    AdaptationReport,
    ClosedLoopResult,
    ConstraintReport,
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
    TightenPoint,
    TightenResult,
    Trajectories,
)
from .plant import ClosedLoopTrace, LinearPlant, gaussian_disturbance, replayed_disturbance, run_closed_loop

__version__ = "0.1.0"

__all__ = [
    "AdaptationReport", "Client", "ClosedLoopResult", "ClosedLoopTrace", "ConnectionFailed", "ConstraintReport",
    "Controller", "ControllerInfo", "DeadlineExceeded", "DrcError", "Event", "Experiment", "Health",
    "InsufficientStorage", "InvalidRequest", "LinearPlant", "MalformedJson", "MethodNotAllowed", "MmdResult",
    "NotFound", "Overloaded", "PayloadTooLarge", "Problem", "QuotaExceeded", "RadiusResult", "Readiness",
    "ResourceLimit", "ScenarioCount", "ServerError", "SolveResult", "StepResult", "Timeout", "TightenPoint",
    "TightenResult", "Trajectories", "Unauthorized", "Unavailable", "UnsupportedMediaType", "gaussian_disturbance",
    "parse_event_stream", "parse_metrics", "replayed_disturbance", "run_closed_loop",
]
