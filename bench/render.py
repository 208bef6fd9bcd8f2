"""Benchmark vic-run render: 10 s of a logged one_obstacle run at 30 fps, 960 x 540, to MP4
and to GIF, timed in one process.

    python bench/render.py
"""

import dataclasses
import tempfile
import time
from pathlib import Path

from vic.logs.reader import read
from vic.render.camera import camera
from vic.render.video import render
from vic.scenario import load
from vic.workflows.run import run


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / "one_obstacle.mcap"
        run(dataclasses.replace(load("one_obstacle"), output=log))
        logged = read(log)
        print("| output | frames | seconds | ms per frame | size |\n|---|---|---|---|---|")
        for suffix in (".mp4", ".gif"):
            out = Path(tmp) / f"render{suffix}"
            start = time.perf_counter()
            frames = render(logged, out, camera("oblique", 960, 540), fps=30, start=0.0,
                            stop=10.0, progress=False)
            wall = time.perf_counter() - start
            print(f"| {suffix[1:].upper()} | {frames} | {wall:.1f} | {1e3 * wall / frames:.0f} | "
                  f"{out.stat().st_size / 1e6:.1f} MB |")


if __name__ == "__main__":
    main()
