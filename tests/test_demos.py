"""Demonstration files: the shipped set, the generator, and bad files."""

from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from vic.cli.main import main
from vic.demos import give_water
from vic.demos.trajectory import DemoError, Trajectory, load, load_folder, save

DEMOS = Path(__file__).resolve().parents[1] / "scenarios" / "demos"
SHIPPED = DEMOS / "give_water"


@pytest.mark.parametrize("robot, folder", [("wam", "give_water"), ("panda", "give_water_panda")])
def test_shipped_set_is_the_generators_output(robot, folder):
    demos = load_folder(DEMOS / folder)
    fresh = give_water.demonstrations(20, seed=0, task=give_water.TASKS[robot])
    assert len(demos) == 20
    for d, f in zip(demos, fresh):  # up to the last bit: numpy 2.4.6 made positions
        assert np.array_equal(d.t, f.t)  # 7e-16 m apart from the shipped files
        assert np.allclose(d.position, f.position, rtol=0, atol=1e-14)
        assert np.allclose(d.quat, f.quat, rtol=0, atol=1e-14)


def test_generator_is_seeded_and_durations_differ():
    a, b = give_water.demonstrations(5, seed=3), give_water.demonstrations(5, seed=3)
    assert all(np.array_equal(x.position, y.position) for x, y in zip(a, b))
    assert len({round(d.duration, 3) for d in a}) == 5
    assert not np.array_equal(a[0].position, give_water.demonstrations(1 + 1, seed=4)[0].position)


def test_give_water_structure():
    task = give_water.GiveWater()
    demos = give_water.demonstrations(20, seed=1)
    drinking = [(d.t / d.t[-1] > 0.45) & (d.t / d.t[-1] < 0.65) for d in demos]
    mouth = np.array([d.position[m].mean(axis=0) for d, m in zip(demos, drinking)])
    assert np.abs(mouth - task.mouth).max() < 0.02  # held at the mouth
    tilt = np.array([np.degrees(2 * np.arcsin(np.abs(d.quat[m, 2]).max()))
                     for d, m in zip(demos, drinking)])
    assert tilt.std() > 5  # the tilt varies between demonstrations
    via = np.array([d.position[np.argmin(np.abs(d.t / d.t[-1] - 0.2))] for d in demos])
    assert via[:, [0, 2]].std(axis=0).min() > 0.02  # large spread on the way


def test_save_load_round_trip(tmp_path):
    demo = give_water.demonstrations(2, seed=0)[0]
    back = load(save(demo, tmp_path / "d.csv"))
    assert np.array_equal(back.t, demo.t) and np.array_equal(back.quat, demo.quat)


GOOD = "t,x,y,z,qw,qx,qy,qz\n" + "".join(f"{0.1 * i},0,0,0,1,0,0,0\n" for i in range(12))


@pytest.mark.parametrize("text, reason", [
    ("time,x,y,z,qw,qx,qy,qz\n0,0,0,0,1,0,0,0\n", "line 1: expected the header"),
    (GOOD.replace("0.2,0,0,0,1,0,0,0", "0.2,0,0,1,0,0,0"), "line 4: expected 8 values"),
    (GOOD.replace("0.2,0,0,0,1,0,0,0", "0.2,0,zero,0,1,0,0,0"), "line 4: not a number"),
    (GOOD.replace("0.2,0,0,0,1,0,0,0", "0.2,0,nan,0,1,0,0,0"), "line 4: non-finite"),
    (GOOD.replace("0.2,0,0,0,1,0,0,0", "0.1,0,0,0,1,0,0,0"), "line 4: time must increase"),
    (GOOD.replace("0.30000000000000004,0,0,0,1,0,0,0", "0.3,0,0,0,1,0.1,0,0"),
     "line 5: quaternion norm"),
    (GOOD.replace("0.0,0,0,0,1,0,0,0", "0.05,0,0,0,1,0,0,0"), "time must start at 0"),
    ("t,x,y,z,qw,qx,qy,qz\n0,0,0,0,1,0,0,0\n", "at least 10 needed"),
])
def test_bad_demonstration_files_are_rejected(tmp_path, text, reason):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(DemoError) as err:
        load(path)
    assert str(path) in str(err.value) and reason in str(err.value)


def test_bad_folder_and_cli_errors(tmp_path):
    with pytest.raises(DemoError, match="not a folder"):
        load_folder(tmp_path / "missing")
    (tmp_path / "only.csv").write_text(GOOD)
    with pytest.raises(DemoError, match="at least 2 needed"):
        load_folder(tmp_path)
    (tmp_path / "bad.csv").write_text(GOOD.replace("0.2,0,0,0,1,0,0,0", "0.2,0,0,0,2,0,0,0"))
    result = CliRunner().invoke(main, ["fit", str(tmp_path), "-o", str(tmp_path / "s.txt")])
    assert result.exit_code == 2
    assert "bad.csv: line 4: quaternion norm" in result.output
    assert "Traceback" not in result.output and not (tmp_path / "s.txt").exists()


def test_demos_generate_command(tmp_path):
    result = CliRunner().invoke(main, ["demos", "generate", "-o", str(tmp_path), "-n", "3",
                                       "--seed", "5"])
    assert result.exit_code == 0, result.output
    assert len(load_folder(tmp_path)) == 3
    assert isinstance(load_folder(tmp_path)[0], Trajectory)


def test_demos_generate_lays_the_task_out_for_each_robot(tmp_path):
    from vic.model.robots import SHIPPED as ROBOTS

    assert set(give_water.TASKS) == set(ROBOTS)
    option = next(p for p in main.commands["demos"].commands["generate"].params
                  if p.name == "robot")
    assert list(option.type.choices) == list(ROBOTS)
    result = CliRunner().invoke(main, ["demos", "generate", "-o", str(tmp_path), "-n", "2",
                                       "--robot", "panda"])
    assert result.exit_code == 0, result.output
    first = load(tmp_path / "give_water_00.csv")
    assert first.position[0] == pytest.approx(give_water.PANDA_TASK.start, abs=0.05)
    assert first.quat[0] @ [0, 1, 0, 0] == pytest.approx(1, abs=0.01)  # hand down


def test_the_person_anywhere_each_demonstration_drinks_at_its_own_mouth(tmp_path):
    result = CliRunner().invoke(main, ["demos", "generate", "-o", str(tmp_path), "-n", "6",
                                       "--mouth-region", "0.1"])
    assert result.exit_code == 0, result.output
    demos = load_folder(tmp_path)  # mouths.toml read beside the files
    mouths = np.array([d.mouth for d in demos])
    centre = np.array(give_water.GiveWater().mouth)
    assert np.all(np.abs(mouths - centre) <= 0.1) and np.ptp(mouths, axis=0).min() > 0.03
    for d in demos:
        drinking = (d.t / d.t[-1] > 0.45) & (d.t / d.t[-1] < 0.65)
        assert np.linalg.norm(d.position[drinking] - d.mouth, axis=1).max() < 0.015
    # without a region every mouth is the task's, and the stream of draws is the old one
    same = give_water.demonstrations(3, seed=0)
    assert all(np.array_equal(d.mouth, centre) for d in same)


@pytest.mark.parametrize("line, reason", [
    ('"give_water_00.csv" = [0.5, 0.0]', "expected the mouth as 3 finite numbers"),
    ('"give_water_00.csv" = [0.5, "a", 0.1]', "expected the mouth as 3 finite numbers"),
    ('"other.csv" = [0.5, 0.0, 0.5]', "no such demonstration file beside it"),
    ('"give_water_00.csv" = [0.5, 0.0', "cannot read"),
])
def test_a_bad_mouths_file_names_the_file_and_the_entry(tmp_path, line, reason):
    give_water.write_set(tmp_path, 2, 0)
    (tmp_path / "mouths.toml").write_text(line + "\n")
    with pytest.raises(DemoError, match=reason) as error:
        load_folder(tmp_path)
    assert "mouths.toml" in str(error.value)
    result = CliRunner().invoke(main, ["fit", str(tmp_path), "-o", str(tmp_path / "s.vics")])
    assert result.exit_code == 2 and "Traceback" not in result.output


@pytest.mark.parametrize("mouth", ["0.5,0.1", "0.5,x,0.5", "0.5,inf,0.5", "1,2,3,4"])
def test_fit_refuses_a_mouth_that_is_not_a_point(tmp_path, mouth):
    give_water.write_set(tmp_path, 2, 0)
    result = CliRunner().invoke(main, ["fit", str(tmp_path), "-o", str(tmp_path / "s.vics"),
                                       "--mouth", mouth])
    assert result.exit_code == 2 and "--mouth" in result.output, result.output
    assert not (tmp_path / "s.vics").exists()


def test_fit_conditions_on_the_mouth(tmp_path):
    give_water.write_set(tmp_path / "demos", 6, 0, give_water.GiveWater(mouth_region=(0.1,) * 3))
    out = tmp_path / "s.vics"
    result = CliRunner().invoke(main, ["fit", str(tmp_path / "demos"), "-o", str(out),
                                       "--mouth", "0.6,0.05,0.45"])
    assert result.exit_code == 0, result.output
    assert "conditioned on the mouth at (0.6, 0.05, 0.45)" in result.output
    from vic.learning.schedule import load as load_schedule

    schedule = load_schedule(out)
    i = np.searchsorted(schedule.t, 0.55 * schedule.t[-1])
    assert np.linalg.norm(schedule.ref_pos[i] - [0.6, 0.05, 0.45]) < 0.002


def _unreachable(task) -> list:
    """The box's corners, face centres and centre (27 mouths) at which inverse kinematics finds
    no WAM pose holding the glass upright or tilted 40 or 60 degrees towards the person, within
    0.1 rad of every joint limit."""
    import itertools

    from scipy.spatial.transform import Rotation

    from vic.model import ik
    from vic.model.arm import model_of
    from vic.model.robots import WAM

    model = model_of(WAM)
    rest = Rotation.from_rotvec(task.orientation)
    missed = []
    for corner in itertools.product((-1, 0, 1), repeat=3):
        q = np.array(WAM.ready)
        for tilt in (0.0, 40.0, 60.0):
            quat = (Rotation.from_rotvec([0, np.radians(tilt), 0]) * rest).as_quat(scalar_first=True)
            mouth = np.array(task.mouth) + np.array(corner) * np.array(task.mouth_region)
            q, error = ik.solve(model, mouth, quat, q)
            margin = np.min(np.minimum(q - model.lower, model.upper - q))
            if error > 1e-6 or margin < 0.1:
                missed.append((corner, tilt))
    return missed


def test_the_anywhere_layout_reaches_its_whole_box():
    """The anywhere set's layout (docs/learning.md): the WAM reaches every corner of the +-10 cm
    box with the glass tilted; round the one-mouth task's mouth it does not."""
    from vic.demos.give_water import ANYWHERE, GiveWater

    assert _unreachable(ANYWHERE["wam"]) == []
    assert len(_unreachable(GiveWater(mouth_region=(0.1, 0.1, 0.1)))) >= 6
