"""A plain progress line for long runs whose stderr is a log file, CI or a pipe (no terminal for a live bar).

``graspprim collect`` draws a live bar when stderr is a terminal; otherwise it prints, every ``every_s``
seconds and once at the end, one self-contained line such as::

    collect: 120/1000 episodes (12.0%), 0.85 episodes/s, elapsed 2m 21s, ETA 17m 15s

The rate counts only episodes run by this process (episodes already on disk after ``--resume`` are in the
count but not in the rate), over the whole cluster when the work runs on Ray.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import TextIO

__all__ = ["ProgressLine", "format_duration"]


def format_duration(seconds: float) -> str:
    """``3725.0`` -> ``"1h 02m 05s"``; ``141`` -> ``"2m 21s"``; ``7.4`` -> ``"7s"``."""
    s = int(round(max(seconds, 0.0)))
    hours, rest = divmod(s, 3600)
    minutes, secs = divmod(rest, 60)
    if hours:
        return f"{hours}h {minutes:02d}m {secs:02d}s"
    if minutes:
        return f"{minutes}m {secs:02d}s"
    return f"{secs}s"


class ProgressLine:
    """Prints a progress line at most every ``every_s`` seconds (and always on :meth:`finish`).

    Args:
        total: Units of work in the whole run (episodes).
        label: First word of the line.
        unit: Name of a unit, plural (``"episodes"``).
        every_s: Seconds between two lines (> 0).
        stream: Where lines go (default ``sys.stderr``, flushed after each line).
        clock: Monotonic clock in seconds (injectable for tests).
    """

    def __init__(self, total: int, label: str = "collect", unit: str = "episodes", every_s: float = 5.0,
                 stream: TextIO | None = None, clock: Callable[[], float] = time.monotonic) -> None:
        if not every_s > 0:
            raise ValueError(f"every_s must be > 0 seconds, got {every_s}")
        self.total, self.label, self.unit, self.every_s = int(total), label, unit, float(every_s)
        self.stream = stream if stream is not None else sys.stderr
        self.clock = clock
        self.done = self.new = 0
        self.started = self.last = clock()

    def start(self, skipped: int) -> None:
        """Count the units that were already done before this run (``--resume``) and print the first line."""
        self.done += int(skipped)
        self._print()

    def advance(self, n: int = 1) -> None:
        """``n`` more units done by this run; prints a line if ``every_s`` has passed since the last one."""
        self.done += n
        self.new += n
        if self.clock() - self.last >= self.every_s:
            self._print()

    def finish(self) -> None:
        """Print the final line."""
        self._print()

    def line(self) -> str:
        """The current progress line (without newline)."""
        elapsed = self.clock() - self.started
        rate = self.new / elapsed if elapsed > 0 else 0.0
        share = 100.0 * self.done / self.total if self.total else 100.0
        remaining = max(self.total - self.done, 0)
        eta = format_duration(remaining / rate) if rate > 0 else ("0s" if remaining == 0 else "?")
        return (f"{self.label}: {self.done}/{self.total} {self.unit} ({share:.1f}%), {rate:.2f} {self.unit}/s, "
                f"elapsed {format_duration(elapsed)}, ETA {eta}")

    def _print(self) -> None:
        self.last = self.clock()
        print(self.line(), file=self.stream, flush=True)
