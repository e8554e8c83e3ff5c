"""HTTP/1.1 to drcd with the client's rules: bearer token, timeout, retries.

A request is retried, at most ``retries`` times and only while the wait
ends within ``timeout`` seconds of the first attempt:
- on 503 (queue full, shutting down, store unavailable), after the
  answer's Retry-After seconds (drcd did nothing with the request);
- on a connection that failed before an answer (refused, reset), after
  0.1 s, 0.2 s, 0.4 s, ..., only when the request is idempotent (a GET, a
  DELETE, a stateless computation, a step or reset with an Idempotency-Key):
  a controller step that may have reached drcd is never taken twice.
A timeout is never retried: the solve may still be running.
"""

from __future__ import annotations

import email.utils
import http.client
import json
import time
import urllib.parse
from dataclasses import dataclass
from typing import Any, Mapping

from .errors import ConnectionFailed, DrcError, Problem, Timeout, error_for

USER_AGENT = "drc_client/0.1.0"


@dataclass
class Response:
    """A decoded answer: status, headers (lower-case names), body bytes, and the JSON if it was JSON."""

    status: int
    headers: dict[str, str]
    body: bytes
    json: Any = None
    content_type: str = ""
    attempts: int = 1

    @property
    def text(self) -> str:
        return self.body.decode("utf-8", errors="replace")


def parse_retry_after(value: str | None) -> float | None:
    """Retry-After in seconds: delta-seconds or an HTTP date; None when absent or unreadable."""
    if value is None:
        return None
    value = value.strip()
    if value.isdigit():
        return float(value)
    try:
        when = email.utils.parsedate_to_datetime(value)
    except (TypeError, ValueError):
        return None
    return max(0.0, when.timestamp() - time.time())


class Transport:
    """Sends requests to one drcd base URL (http or https, optionally with a path prefix)."""

    def __init__(self, base_url: str, token: str | None, timeout: float, retries: int) -> None:
        parsed = urllib.parse.urlsplit(base_url)
        if parsed.scheme not in ("http", "https") or not parsed.hostname:
            raise ValueError(f"base_url must be http://HOST[:PORT] or https://..., got {base_url!r}")
        if retries < 0:
            raise ValueError("retries must be >= 0")
        if timeout <= 0:
            raise ValueError("timeout must be > 0 seconds")
        self.scheme = parsed.scheme
        self.host = parsed.hostname
        self.port = parsed.port
        self.prefix = parsed.path.rstrip("/")
        self.token = token
        self.timeout = float(timeout)
        self.retries = int(retries)

    def _connection(self, timeout: float) -> http.client.HTTPConnection:
        if self.scheme == "https":
            return http.client.HTTPSConnection(self.host, self.port, timeout=timeout)
        return http.client.HTTPConnection(self.host, self.port, timeout=timeout)

    def _headers(self, extra: Mapping[str, str] | None, has_body: bool) -> dict[str, str]:
        headers = {"User-Agent": USER_AGENT, "Accept": "application/json, application/problem+json, */*"}
        if self.token is not None:
            headers["Authorization"] = f"Bearer {self.token}"
        if has_body:
            headers["Content-Type"] = "application/json"
        headers.update(extra or {})
        return headers

    def open(
        self,
        method: str,
        path: str,
        *,
        json_body: Any = None,
        data: bytes | None = None,
        headers: Mapping[str, str] | None = None,
        idempotent: bool,
        timeout: float | None = None,
        retries: int | None = None,
    ) -> tuple[http.client.HTTPConnection, http.client.HTTPResponse, int]:
        """Sends the request (retrying as the module says) and returns the open connection and answer."""
        if json_body is not None:
            data = json.dumps(json_body, allow_nan=False, separators=(",", ":")).encode()
        timeout = self.timeout if timeout is None else float(timeout)
        retries = self.retries if retries is None else int(retries)
        all_headers = self._headers(headers, data is not None)
        start = time.monotonic()
        backoff = 0.1
        attempt = 0
        while True:
            attempt += 1
            connection = self._connection(timeout)
            try:
                connection.request(method, self.prefix + path, body=data, headers=all_headers)
                response = connection.getresponse()
            except TimeoutError as error:  # socket.timeout is TimeoutError
                connection.close()
                raise Timeout(f"{method} {path}: no answer within {timeout:g} s") from error
            except (OSError, http.client.HTTPException) as error:
                connection.close()
                waited = time.monotonic() - start
                if idempotent and attempt <= retries and waited + backoff <= timeout:
                    time.sleep(backoff)
                    backoff *= 2
                    continue
                raise ConnectionFailed(f"{method} {path}: {error.__class__.__name__}: {error}") from error
            if response.status == 503 and attempt <= retries:
                wait = parse_retry_after(response.getheader("Retry-After"))
                wait = backoff if wait is None else wait
                if time.monotonic() - start + wait <= timeout:
                    response.read()
                    connection.close()
                    time.sleep(wait)
                    backoff *= 2
                    continue
            return connection, response, attempt

    def request(self, method: str, path: str, *, idempotent: bool, raise_for_status: bool = True,
                **options: Any) -> Response:
        """Sends the request and reads the whole answer; an error status raises its DrcError."""
        connection, response, attempts = self.open(method, path, idempotent=idempotent, **options)
        try:
            try:
                body = response.read()
            except TimeoutError as error:
                raise Timeout(f"{method} {path}: the answer did not arrive in time") from error
            except (OSError, http.client.HTTPException) as error:
                raise ConnectionFailed(f"{method} {path}: answer cut off: {error}") from error
        finally:
            connection.close()
        headers = {name.lower(): value for name, value in response.getheaders()}
        answer = Response(response.status, headers, body, content_type=headers.get("content-type", ""),
                          attempts=attempts)
        if "json" in answer.content_type and body:
            try:
                answer.json = json.loads(body)
            except ValueError:
                answer.json = None
        if raise_for_status and answer.status >= 400:
            raise error_from_response(answer)
        return answer


def error_from_response(answer: Response) -> DrcError:
    """The DrcError of an error answer (problem+json or not)."""
    problem = None
    if isinstance(answer.json, dict) and "problem+json" in answer.content_type:
        problem = Problem.from_json(answer.json, answer.status)
    return error_for(answer.status, problem, answer.text, parse_retry_after(answer.headers.get("retry-after")),
                     answer.headers)
