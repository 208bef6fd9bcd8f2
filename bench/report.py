"""What every bench prints: markdown tables whose cells are medians with their range and
number of runs, and, with --markdown, the bench's section of docs/benchmarks.md (bench/all.py
writes that page from them).

A bench's module docstring is its description: the first paragraph says what it measures,
the indented usage line how to run it, and every later paragraph how to read it (no
numbers there: they go stale; numbers are in the tables).
"""

from __future__ import annotations

import statistics
import sys
from pathlib import Path


def spread(values: list[float], unit: str = "", digits: int = 3) -> str:
    """'median unit (min-max, n runs)' of `values`."""
    def f(x: float) -> str:
        return f"{x:.{digits}f}"
    runs = f"{len(values)} run" + ("s" if len(values) != 1 else "")
    unit = f" {unit}" if unit else ""
    return f"{f(statistics.median(values))}{unit} ({f(min(values))}-{f(max(values))}, {runs})"


def ratios(a: list[float], b: list[float], digits: int = 2) -> str:
    """The per-round ratios a / b, as `spread` gives them (the side-by-side comparison)."""
    return spread([x / y for x, y in zip(a, b)], "", digits)


class Table:
    """A markdown table: `headers`, then rows of cells (strings)."""

    def __init__(self, *headers: str):
        self.headers, self.rows = headers, []

    def add(self, *cells) -> None:
        assert len(cells) == len(self.headers), (cells, self.headers)
        self.rows.append([str(c) for c in cells])

    def __str__(self) -> str:
        lines = ["| " + " | ".join(self.headers) + " |",
                 "|" + "|".join(" --- " for _ in self.headers) + "|"]
        return "\n".join(lines + ["| " + " | ".join(row) + " |" for row in self.rows])


def arguments(argv: list[str], *defaults: str) -> tuple[bool, list[str]]:
    """(--markdown given, the positional arguments with `defaults` for those not given)."""
    given = [a for a in argv if a != "--markdown"]
    return "--markdown" in argv, given + list(defaults[len(given):])


def emit(module_file: str, doc: str, parts: list, markdown: bool) -> None:
    """Print the bench's tables and notes (`parts`: tables or strings); with `markdown`, as
    its section of docs/benchmarks.md: a heading, the description and the command."""
    if markdown:
        name = Path(module_file).stem
        paragraphs = [p.strip() for p in doc.strip().split("\n\n")]
        usage = next((p for p in paragraphs if p.startswith("python bench/")), "")
        text = [p.replace("\n", " ") for p in paragraphs if p and p != usage]
        print(f"## {name}\n\n{text[0]}\n\n`{usage or f'python bench/{name}.py'}`\n")
        parts = [*parts, *text[1:]]
    print("\n\n".join(str(p) for p in parts))
    sys.stdout.flush()


def samples(text: str) -> dict[str, list[float]]:
    """name -> values, from lines of a name and its values separated by tabs (what the C
    benches print: one value per round, in round order)."""
    out = {}
    for line in text.splitlines():
        if "\t" in line:
            name, *values = line.split("\t")
            out[name] = [float(v) for v in values]
    return out
