"""A parser of server-sent events (the text/event-stream format of the HTML standard).

drcd's ``GET /v1/controllers/{id}/events`` sends ``event: NAME``, ``id: K``
and one ``data:`` line of JSON per event, a blank line after each, and
``: keepalive`` comments. The parser takes the stream's lines and yields
an :class:`Event` per blank-line-terminated block that has data.
"""

from __future__ import annotations

import json
from typing import Iterable, Iterator

from .models import Event


def parse_event_stream(lines: Iterable[bytes | str]) -> Iterator[Event]:
    """The events of ``lines`` (each one line of the stream, with or without its end of line)."""
    name = ""
    data: list[str] = []
    last_id: str | None = None
    for raw in lines:
        line = raw.decode("utf-8", errors="replace") if isinstance(raw, bytes) else raw
        line = line.rstrip("\r\n")
        if line == "":
            if data:
                text = "\n".join(data)
                try:
                    value = json.loads(text)
                except ValueError:
                    value = text
                yield Event(name or "message", value, last_id)
            name, data = "", []
            continue
        if line.startswith(":"):
            continue  # a comment, e.g. drcd's ": keepalive"
        key, _, value = line.partition(":")
        if value.startswith(" "):
            value = value[1:]
        if key == "event":
            name = value
        elif key == "data":
            data.append(value)
        elif key == "id":
            if "\0" not in value:
                last_id = value
        # "retry" and unknown fields are ignored, as the standard says.
