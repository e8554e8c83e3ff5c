"""Retries, timeouts and headers against small local HTTP servers (no drcd needed)."""

from __future__ import annotations

import http.server
import json
import socket
import threading
import time
import unittest
import unittest.mock
from typing import Any, Callable

import drc_client.transport
from drc_client import Client, ConnectionFailed, Overloaded, Timeout, Unavailable

Answer = tuple[int, dict[str, str], bytes]
OK: Answer = (200, {"Content-Type": "application/json"}, b'{"status": "ok", "version": "test"}')


def overloaded(retry_after: str | None) -> Answer:
    headers = {"Content-Type": "application/problem+json"}
    if retry_after is not None:
        headers["Retry-After"] = retry_after
    body = {"type": "urn:drc:problem:overloaded", "title": "Service overloaded", "status": 503,
            "detail": "the queue of 64 requests is full"}
    return 503, headers, json.dumps(body).encode()


class ScriptedServer:
    """An HTTP server on 127.0.0.1 that answers its requests from a script, recording each."""

    def __init__(self, answers: Callable[[int], Answer], port: int = 0, delay: float = 0.0) -> None:
        self.requests: list[dict[str, Any]] = []
        self.times: list[float] = []
        owner = self

        class Handler(http.server.BaseHTTPRequestHandler):
            def handle_one(self) -> None:
                length = int(self.headers.get("Content-Length") or 0)
                owner.requests.append({"method": self.command, "path": self.path, "headers": dict(self.headers),
                                       "body": self.rfile.read(length) if length else b""})
                owner.times.append(time.monotonic())
                if delay:
                    time.sleep(delay)
                status, headers, body = answers(len(owner.requests) - 1)
                try:
                    self.send_response(status)
                    for name, value in headers.items():
                        self.send_header(name, value)
                    self.send_header("Content-Length", str(len(body)))
                    self.end_headers()
                    self.wfile.write(body)
                except (BrokenPipeError, ConnectionResetError):
                    pass  # the client gave up (the timeout test)

            do_GET = do_POST = do_DELETE = handle_one

            def log_message(self, format: str, *args: Any) -> None:
                pass

        self.server = http.server.ThreadingHTTPServer(("127.0.0.1", port), Handler)
        self.server.daemon_threads = True
        self.port = self.server.server_address[1]
        self.url = f"http://127.0.0.1:{self.port}"
        self.thread = threading.Thread(target=self.server.serve_forever, daemon=True)
        self.thread.start()

    def close(self) -> None:
        self.server.shutdown()
        self.server.server_close()


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


class RetryOn503(unittest.TestCase):
    def serve(self, answers: Callable[[int], Answer], **options: Any) -> ScriptedServer:
        server = ScriptedServer(answers, **options)
        self.addCleanup(server.close)
        return server

    def test_retry_after_is_honored_once_then_200(self) -> None:
        server = self.serve(lambda i: overloaded("1") if i == 0 else OK)
        client = Client(server.url, retries=3, timeout=10)
        start = time.monotonic()
        self.assertEqual(client.healthz().version, "test")
        self.assertEqual(len(server.requests), 2)
        gap = server.times[1] - server.times[0]
        self.assertGreaterEqual(gap, 1.0, "the retry came before Retry-After")
        self.assertLess(gap, 2.5)
        self.assertLess(time.monotonic() - start, 5)

    def test_a_post_is_retried_on_503_with_the_same_body(self) -> None:
        server = self.serve(lambda i: overloaded("0") if i < 2 else
                            (200, {"Content-Type": "application/json"},
                             b'{"exact": 22, "simplified": 35, "simplified_bound": 34.5}'))
        answer = Client(server.url, retries=3).scenario_count(level=0.85, beta=0.15, dimension=2)
        self.assertEqual(answer.exact, 22)
        self.assertEqual(len(server.requests), 3)
        bodies = {r["body"] for r in server.requests}
        self.assertEqual(len(bodies), 1)
        self.assertEqual(json.loads(bodies.pop()), {"level": 0.85, "beta": 0.15, "dimension": 2})

    def test_retries_are_bounded_by_their_number(self) -> None:
        server = self.serve(lambda i: overloaded("0"))
        with self.assertRaises(Overloaded) as caught:
            Client(server.url, retries=2).healthz()
        self.assertEqual(len(server.requests), 3)  # the request and two retries
        error = caught.exception
        self.assertEqual((error.status, error.retry_after, error.type), (503, 0.0, "urn:drc:problem:overloaded"))
        self.assertEqual(error.detail, "the queue of 64 requests is full")
        with self.assertRaises(Overloaded):
            Client(server.url, retries=0).healthz()
        self.assertEqual(len(server.requests), 4)

    def test_retries_are_bounded_by_the_timeout(self) -> None:
        server = self.serve(lambda i: overloaded("30"))
        start = time.monotonic()
        with self.assertRaises(Overloaded) as caught:
            Client(server.url, retries=5, timeout=2).healthz()
        self.assertLess(time.monotonic() - start, 1.5, "waited for a Retry-After beyond the timeout")
        self.assertEqual(len(server.requests), 1)
        self.assertEqual(caught.exception.retry_after, 30.0)

    def test_readyz_503_is_not_retried(self) -> None:
        body = {"type": "urn:drc:problem:unavailable", "title": "Not ready", "status": 503,
                "detail": "no worker is alive"}
        server = self.serve(lambda i: (503, {"Content-Type": "application/problem+json", "Retry-After": "0"},
                                       json.dumps(body).encode()))
        with self.assertRaises(Unavailable):
            Client(server.url, retries=3).readyz()
        self.assertEqual(len(server.requests), 1)


class RetryOnConnectionRefused(unittest.TestCase):
    def test_idempotent_requests_retry_until_the_server_is_up(self) -> None:
        port = free_port()
        servers: list[ScriptedServer] = []
        starter = threading.Timer(0.25, lambda: servers.append(ScriptedServer(lambda i: OK, port=port)))
        starter.start()
        self.addCleanup(lambda: [s.close() for s in servers])
        client = Client(f"http://127.0.0.1:{port}", retries=6, timeout=10)
        self.assertEqual(client.healthz().status, "ok")  # 0.1 + 0.2 + 0.4 s of backoff covers 0.25 s
        starter.join()
        self.assertEqual(len(servers[0].requests), 1)

    def test_non_idempotent_requests_are_not_retried(self) -> None:
        port = free_port()
        client = Client(f"http://127.0.0.1:{port}", retries=6, timeout=10)
        sleeps: list[float] = []
        with unittest.mock.patch.object(drc_client.transport.time, "sleep", sleeps.append):
            for call in (lambda: client.create_controller({"horizon": 1}),
                         lambda: client.step("c-1", [1.0]),
                         lambda: client.create_experiment({"runs": 1})):
                with self.assertRaises(ConnectionFailed) as caught:
                    call()
                self.assertIsInstance(caught.exception, ConnectionError)
                self.assertEqual(caught.exception.status, 0)
            self.assertEqual(sleeps, [], "a non-idempotent request was retried")
            with self.assertRaises(ConnectionFailed):
                client.healthz()  # idempotent: retried 6 times, 0.1 s, 0.2 s, ... apart
            self.assertEqual(sleeps, [0.1, 0.2, 0.4, 0.8, 1.6, 3.2])

    def test_keyed_steps_are_retried(self) -> None:
        port = free_port()
        step = {"step": 0, "u": [1.5], "v": [1.5], "nominal_state": [1.0], "predicted_nominal": [[1.0], [0.5]],
                "status": "optimal", "fallback": False, "solve_time_ms": 1.0, "iterations": 3, "objective": 2.0,
                "solver": "sqp", "kkt_residual": 1e-9}
        servers: list[ScriptedServer] = []
        answer: Answer = (200, {"Content-Type": "application/json", "Idempotent-Replayed": "true"},
                          json.dumps(step).encode())
        starter = threading.Timer(0.25, lambda: servers.append(ScriptedServer(lambda i: answer, port=port)))
        starter.start()
        self.addCleanup(lambda: [s.close() for s in servers])
        result = Client(f"http://127.0.0.1:{port}", retries=6).step("c-1", [1.0], idempotency_key="k-7")
        starter.join()
        self.assertEqual((result.u, result.replayed), ([1.5], True))
        self.assertEqual(servers[0].requests[0]["headers"].get("Idempotency-Key"), "k-7")


class HeadersAndTimeouts(unittest.TestCase):
    def test_token_deadline_and_json_are_sent(self) -> None:
        server = ScriptedServer(lambda i: OK if i else (200, {"Content-Type": "application/json"},
                                                        b'{"mmd2_unbiased": 0.25, "mmd": 0.5, "bandwidth": 1}'))
        self.addCleanup(server.close)
        Client(server.url + "/", token="s3cret").mmd(x=[[0.0], [1.0]], y=[[2.0], [3.0]], deadline_ms=2500)
        request = server.requests[0]
        self.assertEqual((request["method"], request["path"]), ("POST", "/v1/mmd"))
        self.assertEqual(request["headers"]["Authorization"], "Bearer s3cret")
        self.assertEqual(request["headers"]["Drc-Deadline-Ms"], "2500")
        self.assertEqual(request["headers"]["Content-Type"], "application/json")
        self.assertEqual(json.loads(request["body"]), {"x": [[0.0], [1.0]], "y": [[2.0], [3.0]]})
        Client(server.url).healthz()
        self.assertNotIn("Authorization", server.requests[1]["headers"])

    def test_a_base_path_prefix_is_kept(self) -> None:
        server = ScriptedServer(lambda i: OK)
        self.addCleanup(server.close)
        Client(server.url + "/drc/").healthz()
        self.assertEqual(server.requests[0]["path"], "/drc/healthz")

    def test_timeout(self) -> None:
        server = ScriptedServer(lambda i: OK, delay=1.5)
        self.addCleanup(server.close)
        start = time.monotonic()
        with self.assertRaises(Timeout) as caught:
            Client(server.url, timeout=0.3, retries=3).healthz()
        self.assertLess(time.monotonic() - start, 1.2)
        self.assertIsInstance(caught.exception, TimeoutError)
        self.assertEqual(len(server.requests), 1)  # a timeout is not retried

    def test_a_non_problem_error_still_raises(self) -> None:
        server = ScriptedServer(lambda i: (502, {"Content-Type": "text/html"}, b"<html>bad gateway</html>"))
        self.addCleanup(server.close)
        from drc_client import ServerError

        with self.assertRaises(ServerError) as caught:
            Client(server.url).healthz()
        self.assertEqual((caught.exception.status, caught.exception.field, caught.exception.problem), (502, None, None))
        self.assertIn("bad gateway", str(caught.exception))

    def test_bad_arguments(self) -> None:
        for url in ("127.0.0.1:8080", "ftp://host/"):
            with self.assertRaises(ValueError):
                Client(url)
        with self.assertRaises(ValueError):
            Client("http://127.0.0.1:1", retries=-1)


if __name__ == "__main__":
    unittest.main()
