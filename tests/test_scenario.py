"""Scenario files: the shipped ones load, and bad ones are rejected naming file, key and line."""

import subprocess
import sys
from pathlib import Path

import pytest

from vic.scenario import ScenarioError, load

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = sorted((ROOT / "scenarios").glob("*.toml"))

GOOD = """\
name = "t"
duration = 1.0

[controller]
mode = 2
demonstrations = "{demos}"

[[obstacles]]
name = "a"
radius = 0.05
position = [0.5, 0.0, 0.4]
"""


def test_the_shipped_scenarios_load():
    names = {p.stem for p in SHIPPED}
    assert {"give_water", "give_water_latent", "one_obstacle", "two_obstacles",
            "moving_obstacle", "push"} <= names
    for path in SHIPPED:
        scenario = load(path)
        assert scenario.duration > 10 and scenario.step == 0.001


def _write(tmp_path, text):
    path = tmp_path / "bad.toml"
    path.write_text(text.replace("{demos}", str(ROOT / "scenarios" / "demos" / "give_water")))
    return path


def _with(edit):
    return edit(GOOD)


BAD = [
    # (scenario text, what the message must say)
    (_with(lambda s: s.replace('duration = 1.0', 'duration = 1.0 =')), "not valid TOML"),
    (_with(lambda s: "colour = 3\n" + s), "colour, line 1: unknown key"),
    (_with(lambda s: s.replace("mode = 2", "mode = 2\nspeed = 3")),
     "controller.speed, line 6: unknown key"),
    (_with(lambda s: s.replace("duration = 1.0", 'duration = "long"')),
     "duration, line 2: expected a number"),
    (_with(lambda s: s.replace("duration = 1.0", "duration = 1.0\nstep = 0")),
     "step, line 3: must be > 0"),
    (_with(lambda s: s.replace("radius = 0.05", "radius = -0.05")),
     "obstacles[0].radius, line 10: must be > 0"),
    (_with(lambda s: s.replace("[controller]", "[robot]\nstart = [0, 0, 0, 3.5, 0, 0, 0]\n\n"
                               "[controller]")),
     "robot.start, line 5: joint 4 = 3.5 rad is outside its limits [-0.9, 3.1]"),
    (_with(lambda s: s.replace("[controller]", "[robot]\nstart = [0, 0, 0]\n\n[controller]")),
     "robot.start, line 5: expected a list of 7 numbers"),
    (_with(lambda s: s + "".join(f'\n[[obstacles]]\nname = "o{k}"\nradius = 0.05\n'
                                 f'position = [0.5, 0.0, 0.4]\n' for k in range(8))),
     "obstacles, line 8: 9 obstacles, the FMU takes at most 8"),
    (_with(lambda s: s.replace("mode = 2", "mode = 3")),
     "controller.mode, line 5: must be one of 0, 1, 2"),
    (_with(lambda s: s.replace("mode = 2", 'mode = 2\nschedule = "x.vics"')),
     "controller, line 4: give exactly one of 'schedule'"),
    (_with(lambda s: s.replace('demonstrations = "{demos}"', "")),
     "give exactly one of 'schedule'"),
    (_with(lambda s: s.replace('"{demos}"', '"nowhere"')),
     "controller.demonstrations, line 6:"),
    (_with(lambda s: s + '\n[[pushes]]\nlink = "hand"\nforce = [1, 0, 0]\nstart = 0.1\n'
                         'duration = 0.1\n'),
     "pushes[0].link, line 14: unknown link 'hand'"),
    (_with(lambda s: s + '\n[[pushes]]\nforce = [1, 0, 0]\nstart = 0.1\nduration = 0\n'),
     "pushes[0].duration, line 16: must be > 0"),
    (_with(lambda s: s.replace("position = [0.5, 0.0, 0.4]",
                               "waypoints = [[1.0, 0.5, 0, 0.4], [0.5, 0.5, 0, 0.4]]")),
     "obstacles[0].waypoints, line 11: waypoint times must increase"),
    (_with(lambda s: s.replace("radius = 0.05", "radius = 0.05\nappear = 2.0\ndisappear = 1.0")),
     "obstacles[0].disappear, line 12: must be later than appear"),
    (_with(lambda s: s + '\n[[obstacles]]\nname = "a"\nradius = 0.05\nposition = [0, 0, 0]\n'),
     "obstacles[1].name, line 14: duplicate obstacle name 'a'"),
    (_with(lambda s: s.replace("mode = 2", "mode = 2\nonline_stiffness = 1")),
     "controller.online_stiffness, line 6: expected true or false"),
    (_with(lambda s: s.replace("mode = 2", "mode = 2\nk_pos_min = 900\nk_pos_max = 200")),
     "controller.k_pos_min, line 6: must not exceed k_pos_max"),
    (_with(lambda s: s.replace("radius = 0.05", "radius = 0.05\nsize = 3")),
     "obstacles[0].size, line 11: unknown key"),
    (_with(lambda s: s.replace("position = [0.5, 0.0, 0.4]", 'position = [0.5, "0", 0.4]')),
     "obstacles[0].position, line 11: expected a list of 3 numbers"),
]


@pytest.mark.parametrize("text, message", BAD, ids=[m.split(":")[0][:40] for _, m in BAD])
def test_a_bad_scenario_is_rejected(tmp_path, text, message):
    path = _write(tmp_path, text)
    with pytest.raises(ScenarioError) as err:
        load(path)
    assert str(err.value).startswith(f"{path}: ") and message in str(err.value), str(err.value)


def test_vic_run_rejects_a_bad_scenario_with_exit_2_and_no_traceback(tmp_path):
    assert len({m for _, m in BAD}) >= 15
    path = _write(tmp_path, BAD[5][0])
    exe = Path(sys.executable).with_name("vic-run")
    result = subprocess.run([str(exe), "run", str(path)], capture_output=True, text=True)
    assert result.returncode == 2
    assert "obstacles[0].radius, line 10: must be > 0" in result.stderr
    assert "Traceback" not in result.stderr + result.stdout
    assert not (tmp_path / "runs").exists()  # nothing was written
