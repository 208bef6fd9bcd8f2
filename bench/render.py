"""`vic-run render`: 10 s of a logged one_obstacle run at 30 fps and 960 x 540, to MP4 and to
GIF, timed in one process (one render each).

    python bench/render.py [--markdown]

Most of a frame is PyBullet's software renderer; the GIF's quantisation to a palette costs
the difference.
"""

import dataclasses
import sys
import tempfile
import time
from pathlib import Path

from report import Table, arguments, emit

from vic.logs.reader import read
from vic.render.camera import camera
from vic.render.video import render
from vic.scenario import load
from vic.workflows.run import run


def main(argv: list[str]) -> None:
    markdown, _ = arguments(argv)
    table = Table("output", "frames", "seconds", "ms per frame", "size")
    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / "one_obstacle.mcap"
        run(dataclasses.replace(load("one_obstacle"), output=log))
        logged = read(log)
        for suffix in (".mp4", ".gif"):
            out = Path(tmp) / f"render{suffix}"
            start = time.perf_counter()
            frames = render(logged, out, camera("oblique", 960, 540), fps=30, start=0.0,
                            stop=10.0, progress=False)
            wall = time.perf_counter() - start
            table.add(suffix[1:].upper(), frames, f"{wall:.1f} s", f"{1e3 * wall / frames:.0f}",
                      f"{out.stat().st_size / 1e6:.1f} MB")
    emit(__file__, __doc__, [table], markdown)


if __name__ == "__main__":
    main(sys.argv[1:])
