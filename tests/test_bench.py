"""The benches' reporting (bench/report.py) and the page bench/all.py writes from it: cells,
tables, sections kept when only some benches run (the benches themselves are timed by hand,
not in CI)."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))
import all as page_writer  # noqa: E402
import report  # noqa: E402


def test_a_cell_is_the_median_with_its_range_and_run_count():
    assert report.spread([3.0, 1.0, 2.0], "us", 1) == "2.0 us (1.0-3.0, 3 runs)"
    assert report.spread([0.5], "s") == "0.500 s (0.500-0.500, 1 run)"
    # ratios are per round, then their median: not the ratio of the medians
    assert report.ratios([2.0, 9.0, 4.0], [1.0, 3.0, 4.0]) == "2.00 (1.00-3.00, 3 runs)"


def test_tables_samples_and_arguments():
    table = report.Table("case", "us")
    table.add("a", "1.0")
    assert str(table) == "| case | us |\n| --- | --- |\n| a | 1.0 |"
    with pytest.raises(AssertionError):
        table.add("too", "many", "cells")
    assert report.samples("x\t1.5\t2\nheader line\n4\t3.25\n") == {"x": [1.5, 2.0], "4": [3.25]}
    assert report.arguments(["7", "--markdown"], "5", "obstacle_offset") == (
        True, ["7", "obstacle_offset"])
    assert report.arguments([], "5") == (False, ["5"])


def test_a_section_in_markdown(capsys):
    doc = """What it measures, in
two lines.

    python bench/thing.py [N] [--markdown]

How to read it.
"""
    report.emit("/x/bench/thing.py", doc, [report.Table("a", "b")], True)
    out = capsys.readouterr().out
    assert out.startswith("## thing\n\nWhat it measures, in two lines.\n\n"
                          "`python bench/thing.py [N] [--markdown]`\n\n| a | b |")
    assert out.rstrip().endswith("How to read it.")
    report.emit("/x/bench/thing.py", doc, ["just this"], False)
    assert capsys.readouterr().out == "just this\n"


def test_the_page_keeps_the_sections_not_run_again(tmp_path, monkeypatch):
    history = tmp_path / "history.md"
    history.write_text("## History\n\n- one line.\n")
    monkeypatch.setattr(page_writer, "HISTORY", history)
    first = page_writer.page({"fmu_step": "## fmu_step\n\n*Ran day 1.*\n| a |",
                              "render": "## render\n\n*Ran day 1.*\nframes"})
    kept = page_writer.sections(first)
    assert set(kept) == {"fmu_step", "render"}
    kept["fmu_step"] = "## fmu_step\n\n*Ran day 2.*\n| b |"
    second = page_writer.page(kept)
    assert "*Ran day 2.*" in second and "*Ran day 1.*\nframes" in second
    assert second.index("## fmu_step") < second.index("## render") < second.index("## History")
    assert "Not run yet: bench/plant_step.py" in second
    assert page_writer.machine().split(",")[0].endswith("cores")
