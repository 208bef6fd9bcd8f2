"""Obstacles on the path (avoid_escape): one_obstacle_on_path and two balls on the path, through
FMPy and PyBullet, against the paper's law (escape off), from the logs. Eq. (21) repels the TCP
alone here (Scenario.papers_law: avoid_arm off); test_arm_avoidance runs the whole arm."""

import dataclasses

import numpy as np
import pytest

from vic.logs.reader import read
from vic.scenario import load
from vic.workflows.run import run


def _run(tmp_path, scenario, name, **parameters):
    out = tmp_path / f"{name}.mcap"
    run(dataclasses.replace(scenario, output=out,
                            parameters={**scenario.parameters, **parameters}))
    return read(out)


def _clearance(log, obstacle):
    """m: the smallest distance of the TCP from the ball's surface while it is there."""
    t = log.times["/ee/pose"]
    there = np.array([obstacle.active(x) for x in t])
    centres = np.array([obstacle.centre(x) for x in t[there]])
    return np.min(np.linalg.norm(log.ee_pos[there] - centres, axis=1)) - obstacle.radius


def _detours(log, big=0.02, near=0.01):
    """(peak index, largest deviation from 1 s after the peak until the next detour starts)
    for each stretch where the TCP is over `big` from the reference."""
    deviation = np.linalg.norm(log.ee_pos - log.ref_pos, axis=1)
    over = np.flatnonzero(np.diff(np.concatenate([[0], (deviation > big).astype(int), [0]])))
    peaks = [start + np.argmax(deviation[start:stop]) for start, stop in zip(over[::2], over[1::2])]
    out = []
    for k, peak in enumerate(peaks):
        stop = len(deviation)
        if k + 1 < len(peaks):  # the next detour starts where it last leaves `near`
            stop = peak + np.flatnonzero(deviation[peak:peaks[k + 1]] <= near)[-1]
        out.append((peak, deviation[peak + 1000:stop].max()))
    return out


@pytest.fixture(scope="module")
def on_path(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("escape")
    scenario = load("one_obstacle_on_path").papers_law()
    return scenario, _run(tmp, scenario, "on"), _run(tmp, scenario, "off", avoid_escape=False)


def test_the_ball_is_on_the_reference_path(on_path):
    scenario, log, _ = on_path
    ball = scenario.obstacles[0]
    assert np.min(np.linalg.norm(log.ref_pos - ball.centre(0.0), axis=1)) < 0.002


def test_the_papers_law_runs_into_a_ball_on_the_path(on_path):
    scenario, _, paper = on_path
    assert _clearance(paper, scenario.obstacles[0]) < -0.02  # -22.7 mm


def test_the_escape_goes_round_it_and_returns_to_the_path(on_path):
    scenario, log, _ = on_path
    assert _clearance(log, scenario.obstacles[0]) >= 0.005  # 11.1 mm
    detours = _detours(log)
    assert len(detours) == 2  # on the way to the mouth and on the way back
    for peak, after in detours:
        assert after < 0.01, f"detour peaking at {peak / 1000} s"


def test_the_escape_direction_does_not_dither(on_path):
    """Through each detour the TCP leaves the path on one side: the sideways deviation
    (across the path, in the plane where it moves) keeps its sign while it is over 1 cm."""
    _, log, _ = on_path
    deviation = log.ee_pos - log.ref_pos
    for peak, _ in _detours(log):
        side = deviation[peak] / np.linalg.norm(deviation[peak])
        stretch = np.linalg.norm(deviation, axis=1) > 0.01
        start, stop = peak, peak
        while start > 0 and stretch[start - 1]:
            start -= 1
        while stop < len(stretch) - 1 and stretch[stop + 1]:
            stop += 1
        assert np.all(deviation[start:stop + 1] @ side > 0)


def test_two_balls_on_the_path_are_avoided(tmp_path):
    base = load("two_obstacles").papers_law()
    obstacles = []
    # two balls on the path (y = 0): the first at two_obstacles' first, the second 8 cm further
    # up, where the TCP alone can still go round it (the arm cannot: it is there at the mouth)
    for ob, centre in zip(base.obstacles, ([0.5256, 0.0, 0.3672], [0.5358, 0.0, 0.4423])):
        waypoints = ob.waypoints.copy()
        waypoints[:, 1:] = centre
        obstacles.append(dataclasses.replace(ob, waypoints=waypoints))
    scenario = dataclasses.replace(base, obstacles=tuple(obstacles))
    log = _run(tmp_path, scenario, "two")
    for ob in scenario.obstacles:
        assert np.min(np.linalg.norm(log.ref_pos - ob.centre(0.0), axis=1)) < 0.002
        assert _clearance(log, ob) >= 0.005  # 14.6 and 9.3 mm
    assert all(after < 0.01 for _, after in _detours(log))
