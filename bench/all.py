"""Run the benches and write docs/benchmarks.md from what they print (no table is copied by
hand): each bench's section, headed by the day, the commit and the machine it ran on, then
bench/history.md (hand-written: where a number changed because of a design decision).

    python bench/all.py [NAME ...]

With NAMEs (e.g. fmu_step pybullet_loop) only those benches run; the page keeps the other
sections as they were, each with its own day and commit.
"""

from __future__ import annotations

import os
import platform
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "benchmarks.md"
HISTORY = ROOT / "bench" / "history.md"
# the benches in the page's order, with the arguments they run with here
BENCHES = {
    "fmu_step": [],
    "plant_step": [],
    "pybullet_loop": [],
    "writer_keeps_up": [],
    "sweep": ["3", "obstacle_offset"],
    "startup": [],
    "robots": [],
    "compare_logs": [],
    "render": [],
    "run_memory": [],
}
INTRO = """# Benchmarks

Written by `python bench/all.py` from what the benches in `bench/` print; do not edit by
hand (bench/history.md holds the history at the end). Each section says the day, the commit
and the machine it ran on. These machines are shared and noisy, so a comparison is made side
by side in one run: alternated rounds, and ratios as the median of the per-round ratios.
A cell reads median (min-max, number of runs).
"""


def machine() -> str:
    """'N cores, CPU model, Python X' of this machine."""
    model = platform.processor() or "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{os.cpu_count()} cores, {model}, Python {platform.python_version()}"


def commit() -> str:
    """The checkout's commit, marked when files differ from it."""
    def git(*args):
        return subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True).stdout
    head = git("rev-parse", "--short", "HEAD").strip() or "no commit"
    changed = git("status", "--porcelain", "--untracked-files=no", "--", ".",
                  f":!{PAGE.relative_to(ROOT)}").strip()  # the page itself is being written
    return head + (" with changes" if changed else "")


def run(name: str) -> str:
    """The bench's section, with the line saying where and when it ran."""
    started = time.perf_counter()
    done = subprocess.run([sys.executable, str(ROOT / "bench" / f"{name}.py"),
                           *BENCHES[name], "--markdown"], cwd=ROOT / "bench",
                          capture_output=True, text=True)
    if done.returncode:
        sys.exit(f"bench/{name}.py failed:\n{done.stderr}")
    section = re.search(r"^## .*", done.stdout, re.M | re.S)  # past what libraries print
    if section is None:
        sys.exit(f"bench/{name}.py printed no section:\n{done.stdout}")
    heading, _, body = section.group(0).strip().partition("\n")
    where = (f"*Ran {time.strftime('%Y-%m-%d')} on commit {commit()}, {machine()}; "
             f"{time.perf_counter() - started:.0f} s.*")
    return f"{heading}\n\n{where}\n{body}"


def sections(text: str) -> dict[str, str]:
    """The page's bench sections by name."""
    found = {}
    for part in re.split(r"^(?=## )", text, flags=re.M):
        match = re.match(r"## (\w+)\n", part)
        if match and match.group(1) in BENCHES:
            found[match.group(1)] = part.strip()
    return found


def main(names: list[str]) -> None:
    unknown = [n for n in names if n not in BENCHES]
    if unknown:
        sys.exit(f"no bench {unknown[0]!r}: one of {', '.join(BENCHES)}")
    kept = sections(PAGE.read_text()) if PAGE.exists() else {}
    for name in names or BENCHES:
        print(f"bench/{name}.py ...", file=sys.stderr, flush=True)
        kept[name] = run(name)
        PAGE.write_text(page(kept))  # a bench at a time: an interrupted run keeps what ran
    print(f"wrote {PAGE}", file=sys.stderr)


def page(found: dict[str, str]) -> str:
    body = [found[name] for name in BENCHES if name in found]
    missing = [name for name in BENCHES if name not in found]
    if missing:
        body.append("Not run yet: " + ", ".join(f"bench/{n}.py" for n in missing) + ".")
    return "\n\n".join([INTRO.strip(), *body, HISTORY.read_text().strip()]) + "\n"


if __name__ == "__main__":
    main(sys.argv[1:])
