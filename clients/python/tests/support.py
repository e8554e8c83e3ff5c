"""What the client's tests share: the live drcd that tests/python_client_test.sh started.

The wrapper exports DRC_TEST_URL (drcd, started with a tokens file),
DRC_TEST_TOKEN and DRC_TEST_OTHER_TOKEN (two of its tokens),
DRC_TEST_DRC_DDS (the drc-dds binary), DRC_TEST_SOURCE (the repository)
and DRC_TEST_WORK (a scratch directory). A test that needs one of them
fails without it: these tests are meant to run against a live drcd.
"""

from __future__ import annotations

import copy
import json
import os
import pathlib
from typing import Any

from drc_client import Client


def setting(name: str) -> str:
    value = os.environ.get(name)
    if not value:
        raise AssertionError(f"{name} is not set: run the tests through tests/python_client_test.sh")
    return value


def source() -> pathlib.Path:
    return pathlib.Path(setting("DRC_TEST_SOURCE"))


def work() -> pathlib.Path:
    return pathlib.Path(setting("DRC_TEST_WORK"))


def example(name: str) -> dict[str, Any]:
    """examples/NAME.json of the repository, as a fresh dict."""
    return copy.deepcopy(json.loads((source() / "examples" / f"{name}.json").read_text()))


def client(token: str | None = "default", **options: Any) -> Client:
    """A Client of the live drcd with DRC_TEST_TOKEN (or ``token``; None sends none)."""
    if token == "default":
        token = setting("DRC_TEST_TOKEN")
    return Client(setting("DRC_TEST_URL"), token=token, **options)


def relative_close(test: Any, actual: float, expected: float, what: str, tolerance: float = 1e-9) -> None:
    test.assertLessEqual(abs(actual - expected), tolerance * max(1.0, abs(expected)),
                         f"{what}: {actual!r} != {expected!r}")
