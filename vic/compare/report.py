"""Reports of a comparison: a verdict table (text), a JSON summary, and an HTML page."""

from __future__ import annotations

import base64
import html
import io
import json
from dataclasses import asdict
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from vic import outputs
from vic.compare.signals import groups
from vic.compare.tube import Result


def table(result: Result, everything: bool = False) -> str:
    """The verdict table: failing signals (or all), then a count."""
    rows = result.verdicts if everything else result.failures
    lines = [f"{'signal':<44} {'largest error':>14} {'at t (s)':>9}  verdict"]
    for v in rows:
        verdict = "pass" if v.passed else f"FAIL ({v.violation:.3g} outside at {v.violation_time:g} s)"
        lines.append(f"{v.signal:<44} {v.max_error:>14.6g} {v.max_error_time:>9.3f}  {verdict}")
    lines += result.notes
    passed = sum(v.passed for v in result.verdicts)
    lines.append(f"{passed} of {len(result.verdicts)} signals pass"
                 + ("" if result.passed else "; REGRESSION"))
    return "\n".join(lines)


def summary(result: Result) -> dict:
    return {"passed": result.passed, "signals": len(result.verdicts),
            "failures": len(result.failures), "notes": result.notes,
            "baseline_span": result.baseline_span, "candidate_span": result.candidate_span,
            "verdicts": [asdict(v) for v in result.verdicts]}


def _figure(name, baseline, candidate, tolerance) -> str:
    """PNG (base64) of one signal: the baseline's tube and the candidate."""
    def find(run):
        for g in groups(run):
            if name in g.names:
                return g.t, g.values[:, g.names.index(name)]
        return np.zeros(0), np.zeros(0)
    tb, b = find(baseline)
    tc, c = find(candidate)
    width = np.maximum(tolerance.abs, tolerance.rel * np.abs(b))
    fig = Figure(figsize=(8, 4.2), constrained_layout=True)
    (ax, ax_err) = fig.subplots(2, 1, sharex=True, height_ratios=(2, 1))
    ax.fill_between(tb, b - width, b + width, color="0.8", label="baseline tube")
    ax.plot(tb, b, "k-", lw=0.8, label="baseline")
    ax.plot(tc, c, "r-", lw=0.8, label="candidate")
    ax.set(title=name)
    ax.legend(fontsize=8)
    # the difference, where it can be seen, against the tube's half-width
    common = (tb >= tc[0]) & (tb <= tc[-1]) if len(tc) else np.zeros(len(tb), bool)
    ax_err.fill_between(tb, -width, width, color="0.8")
    ax_err.plot(tb[common], np.interp(tb[common], tc, c) - b[common], "r-", lw=0.8)
    ax_err.set(xlabel="t (s)", ylabel="candidate - baseline")
    for a in (ax, ax_err):
        a.grid(alpha=0.3)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=100)
    return base64.b64encode(buffer.getvalue()).decode()


CLIP_SIZE = (320, 180)  # px, each side of the clip
CLIP_FPS = 10.0
CLIP_SPAN = 1.0  # s of the runs before and after the first signal left its tube


def _clip(result: Result, baseline, candidate, out: Path) -> str:
    """For a regression: a GIF of baseline and candidate side by side, the same frames,
    around the first time a signal left its tube (within the span both logs cover); its
    <img> (inline) or '' when the logs cannot be drawn."""
    times = [v.violation_time for v in result.failures if v.violation_time is not None]
    if not times or not (baseline.urdf and candidate.urdf):
        return ""
    from vic.render.camera import camera
    from vic.render.video import frame_times, side_by_side

    first = max(baseline.t[0], candidate.t[0])
    last = min(baseline.t[-1], candidate.t[-1])
    start = max(first, min(times) - CLIP_SPAN)
    stop = min(last, min(times) + CLIP_SPAN)
    side_by_side(baseline, candidate, out, camera("oblique", *CLIP_SIZE),
                 frame_times(start, stop, CLIP_FPS), CLIP_FPS)
    data = base64.b64encode(out.read_bytes()).decode()
    return (f"<h2>The runs side by side, {start:.2f} to {stop:.2f} s</h2>"
            f"<img alt='baseline and candidate' src='data:image/gif;base64,{data}'>")


def write(result: Result, baseline, candidate, folder: str | Path, names=("", "")) -> list[Path]:
    """report.json and report.html (self-contained: figures inline) in `folder`; for a
    regression also clip.gif, the runs side by side (inline in the page too)."""
    folder = outputs.folder(folder, what="report folder")
    json_path, html_path = folder / "report.json", folder / "report.html"
    clip_path = folder / "clip.gif"
    clip = "" if result.passed else _clip(result, baseline, candidate, clip_path)
    inputs = (baseline.path, candidate.path)
    with outputs.writing(json_path, inputs) as partial:
        partial.write_text(json.dumps(summary(result), indent=1))
    rows = "".join(
        f"<tr class={'pass' if v.passed else 'fail'}><td>{html.escape(v.signal)}</td>"
        f"<td>{v.max_error:.6g}</td><td>{v.max_error_time:.3f}</td>"
        f"<td>{'pass' if v.passed else f'FAIL: {v.violation:.3g} outside at {v.violation_time:g} s'}"
        f"</td></tr>" for v in sorted(result.verdicts, key=lambda v: v.passed))
    figures = "".join(
        f"<h3>{html.escape(v.signal)}</h3><img alt='{html.escape(v.signal)}' "
        f"src='data:image/png;base64,{_figure(v.signal, baseline, candidate, v.tolerance)}'>"
        for v in result.failures)
    verdict = "all signals pass" if result.passed else f"{len(result.failures)} signals fail"
    notes = "".join(f"<p class=fail>{html.escape(n)}</p>" for n in result.notes)
    page = (f"""<!doctype html><html><head><meta charset="utf-8">
<title>vic compare: {html.escape(verdict)}</title><style>
body {{ font-family: sans-serif; margin: 2em; }} td, th {{ padding: 2px 8px; text-align: left; }}
tr.fail td, p.fail {{ color: #b00; }} img {{ max-width: 100%; }}</style></head><body>
<h1>vic compare: {html.escape(verdict)}</h1>
<p>baseline {html.escape(str(names[0]))}<br>candidate {html.escape(str(names[1]))}</p>{notes}
<table><tr><th>signal</th><th>largest error</th><th>at t (s)</th><th>verdict</th></tr>{rows}
</table>{clip}{figures}</body></html>
""")
    with outputs.writing(html_path, inputs) as partial:
        partial.write_text(page)
    return [json_path, html_path, *([clip_path] if clip else [])]
