"""The ranges of the numbers vic reads: one check for options, scenario, sweep and tolerance
files alike (docs/errors.md).

NaN and infinity are never numbers here ("never", as an obstacle's disappear or a signal
metric's end, is written by leaving the key out). Numbers that size work (counts, durations
over steps, frame rates) have an upper bound, checked before the work starts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

MAX_STEPS = 10_000_000  # co-simulation steps of one run (2.8 h at 1 kHz)
MAX_POINTS = 100_000  # points of one sweep
MAX_FRAMES = 100_000  # frames of one render (55 min at 30 fps)
MAX_SCALAR_SAMPLES = 10_000  # samples per schedule time of the quaternion scalar part
MAX_SCALAR_WORK = 10_000_000  # scalar samples over a whole schedule (about 20 s of fitting)
MAX_SEED = 2**63 - 1  # seeds are numpy's: integers >= 0


def _show(x: float) -> str:
    """A bound as written: integers in full (2**63 - 1, 100000), others as %g."""
    return str(int(x)) if float(x).is_integer() and abs(x) < 1e19 else f"{x:g}"


@dataclass(frozen=True)
class Range:
    """Where a finite number may lie: [low, high], either end open or absent; `integer` for
    counts and seeds."""

    low: float | None = None
    high: float | None = None
    open_low: bool = False
    open_high: bool = False
    integer: bool = False

    def bounds(self) -> str:
        """'> 0 and <= 0.1', '>= 0', ''."""
        bounds = []
        if self.low is not None:
            bounds.append(f"{'>' if self.open_low else '>='} {_show(self.low)}")
        if self.high is not None:
            bounds.append(f"{'<' if self.open_high else '<='} {_show(self.high)}")
        return " and ".join(bounds)

    def text(self) -> str:
        """'a finite number > 0 and <= 0.1', 'an integer >= 0', 'a finite number'."""
        return f"{'an integer' if self.integer else 'a finite number'} {self.bounds()}".rstrip()

    def why(self, value) -> str:
        """'' if `value` (an int or a float, not a bool) is in range, else what was expected."""
        expected = f"expected {self.text()}"
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return f"{expected}, got {type(value).__name__} {value!r}"
        if isinstance(value, float) and math.isnan(value):
            return f"{expected}, got nan"
        if isinstance(value, float) and math.isinf(value):
            return f"{expected}, got {value}"
        if self.integer and not (isinstance(value, int) or float(value).is_integer()):
            return f"{expected}, got {value!r}"
        if self.low is not None and (value <= self.low if self.open_low else value < self.low):
            return f"{expected}, got {value:g}"
        if self.high is not None and (value >= self.high if self.open_high
                                      else value > self.high):
            return f"{expected}, got {value:g}"
        return ""


def read(text, allowed: Range):
    """A number written as text (an option, a pass rule's value), or given as one, checked
    against `allowed`; ValueError saying what was expected otherwise."""
    if isinstance(text, str):
        try:
            text = int(text) if allowed.integer else float(text)
        except ValueError:
            raise ValueError(f"expected {allowed.text()}, got {text!r}") from None
    why = allowed.why(text)
    if why:
        raise ValueError(why)
    return text


def steps(duration: float, step: float) -> int:
    """Co-simulation steps of a run of `duration` s at `step` s."""
    return int(round(duration / step))


FINITE = Range()
SEED = Range(0, MAX_SEED, integer=True)
PERIOD = Range(0.001, 1.0)  # s, a schedule's sample time
