"""Sweep figures label their axes by what the keys and metrics are, in display units: the
shipped sweeps' labels, a parameter's unit from the contract, a signal's from its row field,
and the values drawn in those units."""

import numpy as np
import pytest

from vic.sweeps import figures
from vic.sweeps.labels import Label, key_label, metric_label
from vic.sweeps.spec import load


@pytest.mark.parametrize("name, axes, metrics", [
    ("obstacle_offset", ["obstacle ball, y (mm)", "obstacle ball, z (mm)"],
     ["TCP clearance, ball (mm)", "whole-arm clearance, ball (mm)",
      "position tracking error, max (mm)"]),
    ("escape", ["obstacle ball, y (mm)", "avoid_escape"],
     ["TCP clearance, ball (mm)", "whole-arm clearance, ball (mm)",
      "position tracking error, max (mm)"]),
    ("push_phase", ["push start (s)", "push force, x (N)"],
     ["displacement: max of |ee_pos - ref_pos| (mm)", "peak_force: max of |force| (N)"]),
    ("mouth_region", ["mouth, y (mm)", "mouth, z (mm)"],
     ["glass to mouth while drinking, mean (mm)", "glass to mouth while drinking, max (mm)",
      "drinking position stiffness, smallest eigenvalue (N/m)"]),
])
def test_the_shipped_sweeps_are_labelled(name, axes, metrics):
    sweep = load(name)
    base = sweep.points[0].scenario
    assert [key_label(k, base).text for k in sweep.plot_axes] == axes
    assert [metric_label(m, sweep.metrics.signals).text for m in sweep.plot_metrics] == metrics


def test_keys_and_metrics_in_display_units():
    from vic.scenario import load as scenario
    base = scenario("one_obstacle")
    assert key_label("controller.k_avoid", base) == Label("k_avoid", "N")
    assert key_label("controller.self_motion_decay", base) == Label("self_motion_decay", "1/s")
    assert key_label("robot.joint_damping", base).text == "joint damping (N m s/rad)"
    assert key_label("obstacles[0].radius", base) == Label("obstacle ball's radius", "mm", 1e3)
    assert key_label("no_such.key", base) == Label("no_such.key")
    tracking = metric_label("tracking_rms_ori")
    assert tracking.unit == "deg" and tracking.scale == pytest.approx(180 / np.pi)
    assert metric_label("contact_force.ball").text == "peak contact force, ball (N)"
    assert metric_label("mystery") == Label("mystery")


def test_values_are_drawn_in_the_labels_units():
    x, ticks, _ = figures._positions([0.01, 0.02], Label("y", "mm", 1e3))
    assert np.allclose(x, [10, 20]) and ticks == []
    assert figures._group(0.03, Label("mouth, y", "mm", 1e3)) == "mouth, y = 30 mm"
    assert figures._group(True, Label("avoid_escape")) == "avoid_escape = True"
