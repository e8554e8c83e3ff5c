"""clients/python/examples/closed_loop.py runs against the live drcd and draws a PNG."""

from __future__ import annotations

import json
import pathlib
import subprocess
import sys
import unittest

import support

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


class ClosedLoopExample(unittest.TestCase):
    def test_the_example_draws_a_png(self) -> None:
        script = pathlib.Path(__file__).resolve().parents[1] / "examples" / "closed_loop.py"
        output = support.work() / "closed_loop.png"
        completed = subprocess.run(
            [sys.executable, str(script), "--server", support.setting("DRC_TEST_URL"),
             "--token", support.setting("DRC_TEST_TOKEN"), "--steps", "12", "--seed", "2", "--runs", "2", "--output", str(output)],
            capture_output=True, text=True, timeout=120, env={"PATH": "/usr/bin:/bin", "MPLBACKEND": "Agg",
                                                              "HOME": str(support.work())})
        self.assertEqual(completed.returncode, 0, completed.stderr)
        summary = json.loads(completed.stdout.strip().splitlines()[-1])
        self.assertEqual((summary["steps"], summary["failed_steps"], summary["output"]), (12, 0, str(output)))
        self.assertGreaterEqual(summary["satisfaction"], 0.0)
        self.assertLessEqual(summary["satisfaction"], 1.0)
        self.assertGreater(summary["cost"], 100.0)  # x(0)'Q x(0) = 100 alone
        self.assertEqual((summary["experiment"]["status"], summary["experiment"]["runs"]), ("done", 2))
        data = output.read_bytes()
        self.assertEqual(data[:8], PNG_SIGNATURE)
        self.assertGreater(len(data), 20_000, "the figure is suspiciously small")
        # The PNG's IHDR: 1500 x 450 pixels (15 x 4.5 inches at 100 dpi).
        width, height = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
        self.assertEqual((width, height), (1500, 450))
        # The example deleted its controller.
        self.assertEqual([c for c in support.client().list_controllers() if c.step == 12], [])


if __name__ == "__main__":
    unittest.main()
