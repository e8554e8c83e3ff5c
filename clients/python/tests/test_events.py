"""Server-sent events: the parser on a canned stream, and GET /v1/controllers/{id}/events live."""

from __future__ import annotations

import time
import unittest

from drc_client import Event, NotFound, Unauthorized, parse_event_stream

import support

CANNED = (
    b": keepalive\n\n"
    b'event: controller\ndata: {"id": "c-1", "step": 0, "body": {"horizon": 10}}\n\n'
    b'event: step\nid: 0\ndata: {"step": 0, "u": [-1.5], "v": [-1.5], "status": "optimal", "x": [10, 0]}\r\n\r\n'
    b"event: dropped\ndata: {\"missed\": 3}\n\n"
    b"event: note\ndata: two\ndata: lines\n\n"
    b"data: no event name\n\n"
    b"event: empty\n\n"
    b'event: deleted\ndata: {"id": "c-1"}\n\n'
)


class Parser(unittest.TestCase):
    def test_canned_stream(self) -> None:
        events = list(parse_event_stream(CANNED.splitlines(keepends=True)))
        self.assertEqual([e.name for e in events], ["controller", "step", "dropped", "note", "message", "deleted"])
        self.assertEqual(events[0].data["body"], {"horizon": 10})
        step = events[1].step
        assert step is not None
        self.assertEqual((events[1].id, step.step, step.u, step.x), ("0", 0, [-1.5], [10.0, 0.0]))
        self.assertIsNone(events[0].step)
        self.assertEqual(events[2].data, {"missed": 3})
        self.assertEqual(events[3].data, "two\nlines")  # not JSON: the text
        self.assertEqual(events[4].data, "no event name")
        self.assertEqual(events[5], Event("deleted", {"id": "c-1"}, "0"))  # the last event id carries over


def events_endpoint_exists() -> bool:
    """True when drcd streams a controller's events (a 404 for an existing controller: not yet)."""
    with support.client().create_controller(support.example("controller-pbox")) as controller:
        try:
            stream = controller.events(timeout=10)
            first = next(stream)
        except NotFound:
            return False
        stream.close()
        return first.name == "controller"


class LiveEvents(unittest.TestCase):
    @classmethod
    def setUpClass(cls) -> None:
        if not events_endpoint_exists():
            raise unittest.SkipTest("drcd answers 404 to GET /v1/controllers/{id}/events for an existing "
                                    "controller: the events endpoint is not in this drcd yet")

    def test_controller_steps_reset_deleted(self) -> None:
        client = support.client()
        body = support.example("controller-pexp")
        controller = client.create_controller(body)
        first = controller.step([10, 0])
        second = controller.step([9.9, -2.9])
        stream = controller.events(timeout=20)
        opened = next(stream)
        self.assertEqual(opened.name, "controller")
        self.assertEqual(opened.data["id"], controller.id)
        self.assertEqual(opened.data["step"], 2)
        self.assertEqual(opened.data["body"]["system"], body["system"])
        self.assertEqual(opened.data["body"]["horizon"], body["horizon"])
        info = opened.controller
        assert info is not None
        self.assertEqual(info.id, controller.id)
        replayed = [next(stream), next(stream)]  # the steps taken before the stream opened, oldest first
        for event, answer, x in zip(replayed, (first, second), ([10.0, 0.0], [9.9, -2.9])):
            self.assertEqual(event.name, "step")
            self.assertEqual(event.id, str(answer.step))
            step = event.step
            assert step is not None
            self.assertEqual((step.step, step.u, step.v, step.x), (answer.step, answer.u, answer.v, x))
            self.assertEqual(step.predicted_nominal, answer.predicted_nominal)
        third = controller.step([9.5, -2.0])
        live = next(stream)
        self.assertEqual((live.name, live.id), ("step", "2"))
        self.assertEqual((live.data["u"], live.data["x"]), (third.u, [9.5, -2.0]))
        controller.reset([10, 0])
        reset = next(stream)
        self.assertEqual((reset.name, reset.data["step"], reset.data["nominal_state"]), ("reset", 0, [10, 0]))
        controller.delete()
        deleted = next(stream)
        self.assertEqual((deleted.name, deleted.data), ("deleted", {"id": controller.id}))
        with self.assertRaises(StopIteration):
            next(stream)

    def test_a_reader_that_does_not_read_never_holds_up_steps(self) -> None:
        client = support.client()
        with client.create_controller(support.example("controller-pbox")) as controller:
            stream = controller.events(timeout=20)
            self.assertEqual(next(stream).name, "controller")
            # The stream is open and unread while 20 steps are taken.
            start = time.monotonic()
            answers = [controller.step([10.0 - k * 0.1, 0.0]) for k in range(20)]
            self.assertLess(time.monotonic() - start, 30)
            seen = []
            for event in stream:
                seen.append(event)
                if event.name == "step" and event.data["step"] == 19:
                    break
            stream.close()
            steps = [e for e in seen if e.name == "step"]
            missed = sum(e.data["missed"] for e in seen if e.name == "dropped")
            self.assertEqual(len(steps) + missed, 20)
            for event in steps:
                self.assertEqual(event.data["u"], answers[event.data["step"]].u)

    def test_unknown_controller_and_no_token(self) -> None:
        with self.assertRaises(NotFound):
            next(support.client().events("c-unknown"))
        with self.assertRaises(Unauthorized):
            next(support.client(token=None).events("c-unknown"))


if __name__ == "__main__":
    unittest.main()
