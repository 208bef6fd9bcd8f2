"""A sweep's table: one row per point, as DIR/results.parquet and DIR/results.csv, a text
summary for the terminal and DIR/index.html with the figures (vic.sweeps.figures).

Columns: point, id, a column per axis key (and per linked key), the metrics, passed, error,
wall_time_s, loop_time_s, worker, log. Floats are written exactly (CSV: Python's repr).
"""

from __future__ import annotations

import csv
import html
import json
import math
from pathlib import Path

from vic import outputs
from vic.sweeps.spec import Sweep

FIXED = ("passed", "error", "wall_time_s", "loop_time_s", "worker", "log")


def table(sweep: Sweep, rows: dict[str, dict]) -> list[dict]:
    """The sweep's finished points as table rows, in point order (`rows`: id -> stored row)."""
    out = []
    for point in sweep.points:
        row = rows.get(point.id)
        if row is None:
            continue
        metrics = row.get("metrics", {})
        values = {name: metrics.get(name, math.nan) for name in sweep.metrics.names}
        passed = not row.get("error") and all(
            not math.isnan(values[c.metric]) and c.holds(values[c.metric])
            for c in sweep.criteria)
        out.append({"point": point.index, "id": point.id, **point.values, **values,
                    "passed": passed, "error": row.get("error", ""),
                    "wall_time_s": row.get("wall_time_s", math.nan),
                    "loop_time_s": row.get("loop_time_s", math.nan),
                    "worker": row.get("worker", ""), "log": row.get("log", "")})
    return out


def columns(sweep: Sweep) -> list[str]:
    return ["point", "id", *sweep.columns, *sweep.metrics.names, *FIXED]


def _cell(value):
    """A value the tables hold: a list (a vector axis) as JSON text."""
    return json.dumps(value) if isinstance(value, (list, dict)) else value


def write(sweep: Sweep, rows: list[dict], folder: Path) -> None:
    """results.parquet and results.csv, each written whole and then moved into place."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    names = columns(sweep)
    data = {n: [_cell(r[n]) for r in rows] for n in names}
    arrays = {}
    for n in names:
        values = data[n]
        kinds = {type(v) for v in values}
        if kinds <= {int, float} and float in kinds:  # a numeric column with NaNs
            arrays[n] = pa.array([float(v) for v in values], pa.float64())
        elif len(kinds) > 1:
            arrays[n] = pa.array([json.dumps(v) for v in values], pa.string())
        else:
            arrays[n] = pa.array(values)
    with outputs.writing(folder / "results.parquet", [sweep.path]) as partial:
        pq.write_table(pa.table(arrays) if rows else pa.table({n: pa.array([]) for n in names}),
                       partial)
    with outputs.writing(folder / "results.csv", [sweep.path]) as partial, \
            open(partial, "w", newline="") as out:
        writer = csv.writer(out)
        writer.writerow(names)
        for r in rows:
            writer.writerow([repr(v) if isinstance(v, float) else _cell(v)
                             for v in (r[n] for n in names)])


def _fmt(value) -> str:
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(_cell(value))


def text(sweep: Sweep, rows: list[dict], limit: int = 40) -> str:
    """The table for the terminal: the axes, the metrics and passed, `limit` rows at most."""
    names = ["point", *sweep.columns, *sweep.metrics.names, "passed"]
    cells = [[_fmt(r[n]) if n != "passed" or not r["error"] else "error" for n in names]
             for r in rows[:limit]]
    widths = [max(len(n), *(len(c[k]) for c in cells)) if cells else len(n)
              for k, n in enumerate(names)]
    lines = ["  ".join(n.rjust(w) for n, w in zip(names, widths))]
    lines += ["  ".join(c.rjust(w) for c, w in zip(row, widths)) for row in cells]
    if len(rows) > limit:
        lines.append(f"... {len(rows) - limit} more rows in results.csv")
    passed = sum(r["passed"] for r in rows)
    errors = sum(bool(r["error"]) for r in rows)
    lines.append(f"{len(rows)} of {len(sweep.points)} runs in the table: {passed} passed, "
                 f"{len(rows) - passed - errors} failed, {errors} errors")
    return "\n".join(lines)


def index(sweep: Sweep, rows: list[dict], figures: list[Path], folder: Path, note: str) -> None:
    """DIR/index.html: what was swept, the figures and the table."""
    names = columns(sweep)
    head = "".join(f"<th>{html.escape(n)}</th>" for n in names)
    body = []
    for r in rows:
        style = "" if r["passed"] else ' class="fail"'
        cells = []
        for n in names:
            value = html.escape(_fmt(r[n]))
            if n == "log" and r[n]:
                value = f'<a href="{html.escape(r[n])}">{value}</a>'
            cells.append(f"<td>{value}</td>")
        body.append(f"<tr{style}>{''.join(cells)}</tr>")
    images = "".join(f'<p><img src="{html.escape(p.name)}" alt="{html.escape(p.stem)}"></p>'
                     for p in figures)
    criteria = ", ".join(html.escape(str(c)) for c in sweep.criteria) or "the run completes"
    page = f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>{html.escape(sweep.name)}</title>
<style>body{{font-family:sans-serif}} table{{border-collapse:collapse;font-size:12px}}
td,th{{border:1px solid #ccc;padding:2px 6px;text-align:right}} tr.fail{{background:#fdd}}</style>
</head><body>
<h1>{html.escape(sweep.name)}</h1>
<p>{html.escape(sweep.description)}</p>
<p>Base scenario {html.escape(str(sweep.base))}; {len(sweep.points)} points ({sweep.combine});
a run passes when {criteria}. {html.escape(note)}</p>
<p>Tables: <a href="results.csv">results.csv</a>, <a href="results.parquet">results.parquet</a></p>
{images}
<table><tr>{head}</tr>
{chr(10).join(body)}
</table></body></html>
"""
    with outputs.writing(folder / "index.html", [sweep.path]) as partial:
        partial.write_text(page)
