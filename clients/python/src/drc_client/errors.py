"""The exceptions drc_client raises.

drcd answers every error as application/problem+json (RFC 9457) with the
extension ``field``: the JSON pointer of the offending request field. Each
answer becomes a :class:`DrcError` subclass chosen by its HTTP status (and,
for 422 and 503, its problem type), carrying every member of the problem.
A failure before any answer (refused connection, timeout) is a
:class:`ConnectionFailed` or :class:`Timeout`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping


@dataclass(frozen=True)
class Problem:
    """An RFC 9457 problem detail as drcd sends it."""

    type: str  # e.g. "urn:drc:problem:invalid-argument"
    title: str  # the same for every occurrence of the type
    status: int  # the HTTP status, 400..599
    detail: str  # what went wrong in this request
    field: str | None = None  # JSON pointer into the request body ("" = whole body)
    instance: str | None = None  # the request id, as in drcd's log line

    @classmethod
    def from_json(cls, data: Mapping[str, Any], status: int) -> "Problem":
        def text(name: str) -> str | None:
            value = data.get(name)
            return value if isinstance(value, str) else None

        raw_status = data.get("status")
        return cls(
            type=text("type") or "about:blank",
            title=text("title") or "",
            status=raw_status if isinstance(raw_status, int) else status,
            detail=text("detail") or "",
            field=text("field"),
            instance=text("instance"),
        )


class DrcError(Exception):
    """An error answer of drcd, or no answer at all (status 0).

    Attributes: ``status`` (HTTP status, 0 without an answer), ``type``,
    ``title``, ``detail``, ``field`` (JSON pointer or None), ``instance``,
    ``retry_after`` (seconds, from Retry-After, or None), ``problem`` (the
    :class:`Problem`, None when the answer was not problem+json) and
    ``headers`` (the answer's headers, lower-case names).
    """

    def __init__(
        self,
        message: str,
        *,
        status: int = 0,
        problem: Problem | None = None,
        retry_after: float | None = None,
        headers: Mapping[str, str] | None = None,
    ) -> None:
        super().__init__(message)
        self.status = status
        self.problem = problem
        self.retry_after = retry_after
        self.headers: dict[str, str] = dict(headers or {})
        self.type = problem.type if problem else None
        self.title = problem.title if problem else None
        self.detail = problem.detail if problem else message
        self.field = problem.field if problem else None
        self.instance = problem.instance if problem else None


class ConnectionFailed(DrcError, ConnectionError):
    """No connection to drcd (refused, reset, closed before an answer)."""


class Timeout(DrcError, TimeoutError):
    """drcd did not answer within the client's timeout."""


class InvalidRequest(DrcError):
    """A 4xx the caller can fix: bad JSON (400), bad content (422), too large (413), wrong type (415)."""


class MalformedJson(InvalidRequest):
    """400: the body is not one strict JSON document, or the HTTP framing was refused."""


class PayloadTooLarge(InvalidRequest):
    """413: the body exceeds drcd's size limit."""


class UnsupportedMediaType(InvalidRequest):
    """415: the body was not sent as application/json."""


class ResourceLimit(InvalidRequest):
    """422 of type resource-limit: the request is larger than drcd serves."""


class Unauthorized(DrcError):
    """401: no bearer token, or one drcd does not know."""


class NotFound(DrcError):
    """404: no such route or object, or it belongs to another token."""


class MethodNotAllowed(DrcError):
    """405: a known path with another method."""


class QuotaExceeded(DrcError):
    """429: the token's quota of controllers or queued experiment runs is used up."""


class ServerError(DrcError):
    """5xx that is not the caller's fault and not one of the kinds below (e.g. 500)."""


class Overloaded(ServerError):
    """503: queue full, shutting down or the store unavailable; retry after ``retry_after`` s."""


class Unavailable(Overloaded):
    """503 of type unavailable: drcd is not ready (starting, no worker alive)."""


class DeadlineExceeded(ServerError):
    """504: the request's deadline passed before an answer; its solve was stopped."""


class InsufficientStorage(ServerError):
    """507: drcd's disk is full; nothing of the request was stored."""


_BY_STATUS: dict[int, type[DrcError]] = {
    400: MalformedJson,
    401: Unauthorized,
    404: NotFound,
    405: MethodNotAllowed,
    413: PayloadTooLarge,
    415: UnsupportedMediaType,
    422: InvalidRequest,
    429: QuotaExceeded,
    503: Overloaded,
    504: DeadlineExceeded,
    507: InsufficientStorage,
}


def error_for(
    status: int,
    problem: Problem | None,
    text: str,
    retry_after: float | None,
    headers: Mapping[str, str],
) -> DrcError:
    """The exception for an error answer of ``status`` (``text`` when not problem+json)."""
    kind: type[DrcError] = _BY_STATUS.get(status, InvalidRequest if 400 <= status < 500 else ServerError)
    if problem is not None and problem.type == "urn:drc:problem:resource-limit":
        kind = ResourceLimit
    if status == 503 and problem is not None and problem.type == "urn:drc:problem:unavailable":
        kind = Unavailable
    if problem is not None:
        message = f"{status} {problem.title}: {problem.detail}"
        if problem.field is not None:
            message += f" (field {problem.field!r})"
    else:
        message = f"HTTP {status}: {text[:200]}"
    return kind(message, status=status, problem=problem, retry_after=retry_after, headers=headers)
