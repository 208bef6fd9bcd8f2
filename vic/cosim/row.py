"""One control step as a row of floats: what the runner writes, the summary tallies, the
recorder hands over and the log writer encodes (docs/log.md).

    q, dq      (N each, the robot's joints) the plant's joint state the FMU was given, rad
               and rad/s
    applied    (N) the motor torque the plant applied after its own saturation, N m
    <outputs>  every Float64 output of the FMU, in the variable table's order
    saturated  1 if the FMU or the plant limited a torque
    paused     1 if the reference was paused
    contact    (N_OBSTACLES) the normal force between the arm and each solid obstacle, N
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

from vic.controller import contract


@dataclass(frozen=True)
class RowLayout:
    slices: dict  # name -> slice of the row
    width: int
    n_joints: int

    def __getitem__(self, name: str) -> slice:
        return self.slices[name]

    def span(self, first: str, last: str) -> slice:
        """The contiguous part from field `first` to field `last`, both included."""
        return slice(self.slices[first].start, self.slices[last].stop)

    @property
    def outputs(self) -> slice:
        """Where the FMU's Float64 outputs sit, in the order one get call returns them."""
        names = [v.name for v in contract.outputs("Float64", self.n_joints)]
        return self.span(names[0], names[-1])


@functools.cache
def layout(n: int = contract.N_JOINTS) -> RowLayout:
    """The row of a robot of n joints."""
    fields = [("q", n), ("dq", n), ("applied", n),
              *((v.name, v.count) for v in contract.outputs("Float64", n)),
              ("saturated", 1), ("paused", 1), ("contact", contract.N_OBSTACLES)]
    slices, start = {}, 0
    for name, count in fields:
        slices[name] = slice(start, start + count)
        start += count
    return RowLayout(slices, start, n)
