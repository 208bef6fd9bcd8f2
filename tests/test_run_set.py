"""`vic-run run SCENARIO --set KEY=VALUE`: keys by the sweeps' key paths, values as TOML; the
log records the overrides and the scenario they made; a bad key or value is exit 2 naming it,
and nothing is written."""

import json

import numpy as np
import pytest
from click.testing import CliRunner

from vic.cli.main import main
from vic.logs.reader import read


def test_overrides_change_the_run_and_are_recorded(tmp_path):
    out = tmp_path / "set.mcap"
    result = CliRunner().invoke(main, ["run", "one_obstacle", "-o", str(out), "--set",
                                       "duration=0.3", "--set", "obstacles[0].position[1]=0.03",
                                       "--set", "controller.k_avoid=300"])
    assert result.exit_code == 0, result.output
    log = read(out)
    assert log.t[-1] == pytest.approx(0.299)
    assert json.loads(log.metadata["overrides"]) == [
        "duration=0.3", "obstacles[0].position[1]=0.03", "controller.k_avoid=300"]
    text = log.metadata["scenario"]
    assert "k_avoid = 300" in text and "# --set duration=0.3" in text
    centre = log.obstacles[0][1]["ball"][0]
    assert np.allclose(centre, [0.5256, 0.03, 0.3672])
    info = CliRunner().invoke(main, ["info", str(out)])
    assert "--set      duration=0.3 obstacles[0].position[1]=0.03 controller.k_avoid=300" \
        in info.output


def test_a_run_without_overrides_records_none(tmp_path):
    out = tmp_path / "plain.mcap"
    result = CliRunner().invoke(main, ["run", str(_short(tmp_path)), "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert "overrides" not in read(out).metadata


def _short(tmp_path):
    """give_water for 0.1 s, as a file of its own."""
    from vic import resources

    text = resources.shipped_scenarios()["give_water"].read_text()
    path = tmp_path / "short.toml"
    path.write_text(text.replace("duration = 11.0", "duration = 0.1").replace(
        '"demos/give_water"', f'"{resources.scenarios() / "demos" / "give_water"}"'))
    return path


@pytest.mark.parametrize("override, says", [
    ("controller.k_avoidd=3", "controller.k_avoidd: unknown key"),
    ("obstacles[3].radius=0.1", "obstacles[3].radius: index 3 is out of range"),
    ("controller.k_avoid=abc", "controller.k_avoid: the value is not TOML"),
    ("controller.k_avoid=-5", "controller.k_avoid: must be > 0, got -5"),
    ("scene.mouth=[0.5, 0.1]", "scene.mouth"),
    ("k_avoid", "expected KEY=VALUE"),
    ("obstacles..radius=1", "not a key path"),
])
def test_a_bad_override_is_refused_naming_it(tmp_path, override, says):
    out = tmp_path / "bad.mcap"
    result = CliRunner().invoke(main, ["run", "one_obstacle", "-o", str(out), "--set", override])
    assert result.exit_code == 2
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"Error: --set {override}") and says in lines[0]
    assert ", line " not in lines[0]  # no line of a file the user did not write
    assert not out.exists()
