"""CI: the shipped scenarios' short runs against the committed baselines (tests/baselines/)."""

from pathlib import Path

import pytest

from vic.compare.tube import compare, load_tolerances
from vic.logs.reader import read
from vic.workflows import baselines
from vic.workflows.run import run

FOLDER = Path(__file__).resolve().parents[1] / baselines.FOLDER


@pytest.mark.parametrize("name", baselines.names())
def test_short_run_matches_its_baseline(name, tmp_path):
    baseline = FOLDER / f"{name}.mcap"
    assert baseline.exists(), f"no baseline for {name}: run `vic-run baselines`"
    run(baselines.short(name, tmp_path / f"{name}.mcap"))
    result = compare(read(baseline), read(tmp_path / f"{name}.mcap"),
                     load_tolerances(FOLDER / "tolerances.toml"))
    assert result.passed, [(v.signal, v.violation, v.violation_time) for v in result.failures][:5]


@pytest.mark.parametrize("name", baselines.paper_names())
def test_the_papers_law_is_unchanged(name, tmp_path):
    """With avoid_arm off and ghost obstacles, vic's law is the paper's as it was."""
    baseline = FOLDER / "paper" / f"{name}.mcap"
    assert baseline.exists(), f"no paper's-law baseline for {name}: run `vic-run baselines`"
    run(baselines.papers_law(name, tmp_path / f"{name}.mcap"))
    result = compare(read(baseline), read(tmp_path / f"{name}.mcap"),
                     load_tolerances(FOLDER / "tolerances.toml"))
    assert result.passed, [(v.signal, v.violation, v.violation_time) for v in result.failures][:5]
