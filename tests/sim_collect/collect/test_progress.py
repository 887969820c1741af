"""The plain progress line ``collect`` prints when stderr is not a terminal."""

from __future__ import annotations

import io

import pytest

from graspprim.sim_collect.collect.progress import ProgressLine, format_duration


class _Clock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def test_a_line_every_interval_with_rate_and_eta():
    clock, out = _Clock(), io.StringIO()
    line = ProgressLine(100, every_s=5.0, stream=out, clock=clock)
    line.start(skipped=20)  # resumed: 20 episodes already on disk, not counted in the rate
    for _ in range(8):
        clock.t += 1.0
        line.advance()  # 1 episode/s: a line only at t = 105 s
    line.finish()
    lines = out.getvalue().splitlines()
    assert lines[0] == "collect: 20/100 episodes (20.0%), 0.00 episodes/s, elapsed 0s, ETA ?"
    assert lines[1] == "collect: 25/100 episodes (25.0%), 1.00 episodes/s, elapsed 5s, ETA 1m 15s"
    assert lines[2] == "collect: 28/100 episodes (28.0%), 1.00 episodes/s, elapsed 8s, ETA 1m 12s"
    assert len(lines) == 3


def test_finished_run_and_durations():
    clock, out = _Clock(), io.StringIO()
    line = ProgressLine(2, every_s=60.0, stream=out, clock=clock)
    line.start(0)
    clock.t += 4.0
    line.advance(2)
    line.finish()
    assert out.getvalue().splitlines()[-1] == "collect: 2/2 episodes (100.0%), 0.50 episodes/s, elapsed 4s, ETA 0s"
    assert format_duration(3725) == "1h 02m 05s" and format_duration(141) == "2m 21s"
    with pytest.raises(ValueError, match="every_s must be > 0"):
        ProgressLine(1, every_s=0)
