"""ProMP conditioning on via-points (vic.learning.conditioning): against the Gaussian formulas
written out for a small case (in precision form), against DFKI movement_primitives'
`ProMP.condition_position` on the same weights, and the conditioned schedule of demonstrations
whose person was somewhere else each time."""

import dataclasses

import numpy as np
import pytest
from movement_primitives.promp import ProMP as ReferenceProMP

from vic.demos.give_water import GiveWater, demonstrations
from vic.learning import conditioning, drpromp, promp
from vic.learning.fit import fit_schedule, learning_states
from vic.learning.options import FitOptions
from vic.learning.orientation import to_rotation


def test_conditioning_is_the_gaussian_formulas_written_out():
    """Two DoF, three basis functions, one via-point on DoF 0 at phase 0.3: the weights'
    conditional from the inverse of the joint covariance of (w, y)."""
    rng = np.random.default_rng(0)
    a = rng.normal(size=(6, 6))
    cov_w, mean_w = a @ a.T + 0.1 * np.eye(6), rng.normal(size=6)
    # the basis at phase 0.3, by hand: centres 0, 0.5, 1, width 0.5, normalised
    g = np.exp(-0.5 * ((0.3 - np.array([0.0, 0.5, 1.0])) / 0.5) ** 2)
    h = np.zeros((6, 1))
    h[:3, 0] = g / g.sum()
    assert np.allclose(conditioning.via_basis([0.3], (0,), 2, 3), h)
    y, cov_y = np.array([0.7]), np.array([[1e-3]])
    joint = np.block([[cov_w, cov_w @ h], [h.T @ cov_w, h.T @ cov_w @ h + cov_y]])
    precision = np.linalg.inv(joint)
    p_ww, p_wy = precision[:6, :6], precision[:6, 6:]
    expected_cov = np.linalg.inv(p_ww)
    expected_mean = mean_w - expected_cov @ p_wy @ (y - h.T @ mean_w)
    mean, cov = conditioning.condition(mean_w, cov_w, h, y, cov_y)
    assert np.allclose(mean, expected_mean, atol=1e-10)
    assert np.allclose(cov, expected_cov, atol=1e-10)
    # its value at the via-point is y, to within the via-point's deviation
    assert abs((h.T @ mean)[0] - y[0]) < 3 * np.sqrt(cov_y[0, 0])


def test_conditioning_is_movement_primitives_condition_position():
    """The same weights and basis (movement_primitives' own, fitted to the same positions):
    conditioned by vic's formula and by theirs."""
    demos = demonstrations(8, seed=3, task=GiveWater(mouth_region=(0.1, 0.1, 0.1)))
    times = [np.linspace(0, 1, 60) for _ in demos]
    positions = [np.array([np.interp(t, d.t / d.t[-1], d.position[:, k]) for k in range(3)]).T
                 for t, d in zip(times, demos)]
    reference = ReferenceProMP(n_dims=3, n_weights_per_dim=12)
    reference.imitate(times, positions)
    y, cov_y, t = np.array([0.6, 0.05, 0.45]), 1e-5 * np.eye(3), 0.55
    conditioned = reference.condition_position(y, y_cov=cov_y, t=t, t_max=1.0)
    phi = reference._rbfs_1d_point(t, 1.0)
    h = np.kron(np.eye(3), phi[:, None])  # their per-DoF stacked weights, as vic's
    mean, cov = conditioning.condition(reference.weight_mean, reference.weight_cov, h, y, cov_y)
    assert np.allclose(mean, conditioned.weight_mean, rtol=1e-8, atol=1e-10)
    assert np.allclose(cov, conditioned.weight_cov, rtol=1e-6, atol=1e-12)


@pytest.fixture(scope="module")
def anywhere():
    """Demonstrations with the person anywhere in a +-10 cm box round the task's mouth."""
    task = GiveWater(mouth_region=(0.1, 0.1, 0.1))
    return task, demonstrations(20, seed=0, task=task)


def test_the_conditioned_promp_passes_through_the_mouth_and_narrows_there(anywhere):
    task, demos = anywhere
    r0 = to_rotation([d.quat[0] for d in demos]).mean()
    phases, ys = learning_states(demos, r0)
    prior = promp.fit(phases, ys, 25)
    mouth = np.array(task.mouth) + [0.06, -0.07, 0.05]
    via = conditioning.ViaPoints(np.linspace(0.4, 0.7, 7), (0, 1, 2), np.tile(mouth, (7, 1)),
                                 (0.002 ** 2) * np.eye(3))
    model = conditioning.condition_promp(prior, via)
    assert np.abs(model.mean(via.phases)[:, :3] - mouth).max() < 0.001
    narrow = np.linalg.eigvalsh(model.cov(np.array([0.55]))[0, :3, :3]).max()
    wide = np.linalg.eigvalsh(prior.cov(np.array([0.55]))[0, :3, :3]).max()
    assert narrow < 0.01 * wide  # the demonstrations' mouths spread it; the via-point does not
    after, before = (c[:3, :3] for c in (model.cov(np.array([0.0]))[0],
                                         prior.cov(np.array([0.0]))[0]))
    # at the start, far from the via-points: never wider (conditioning only takes variance
    # away), and still most of the demonstrations'
    assert np.linalg.eigvalsh(before - after).min() > -1e-12
    assert np.trace(after) > 0.5 * np.trace(before)


def test_the_latent_model_conditions_in_its_own_weights(anywhere):
    task, demos = anywhere
    r0 = to_rotation([d.quat[0] for d in demos]).mean()
    phases, ys = learning_states(demos, r0)
    start = np.mean([y[0] for y in ys], axis=0)
    model = drpromp.fit(phases, [y - start for y in ys], r=4, n_basis=25, iterations=30)
    z = np.array([0.5])
    h = conditioning.latent_basis(model, z, (0, 1, 2))
    latent = promp.basis(z, 25) @ model.mean_w.reshape(model.r, 25).T  # x_t (1, r)
    assert np.allclose(h.T @ model.mean_w, (model.omega @ latent[0])[:3])
    target = start[:3] + (model.omega @ (latent[0] + [0.05, -0.03, 0.02, 0.0]))[:3]
    via = conditioning.ViaPoints(z, (0, 1, 2), target[None], 1e-8 * np.eye(3))
    conditioned = conditioning.condition_latent(model, via, offset=start)
    assert np.allclose(h.T @ conditioned.mean_w + start[:3], target, atol=1e-4)
    assert np.trace(h.T @ conditioned.cov_w @ h) < 1e-3 * np.trace(h.T @ model.cov_w @ h)


@pytest.mark.parametrize("offset", [(0.0, 0.0, 0.0), (0.08, 0.0, 0.0), (-0.05, 0.09, 0.06),
                                    (0.09, -0.09, -0.09)])
def test_the_conditioned_schedule_drinks_at_the_mouth_as_stiff_as_at_the_demonstrated_one(
        anywhere, offset):
    task, demos = anywhere
    options = FitOptions(mouth=tuple(np.array(task.mouth) + offset))
    schedule = fit_schedule(demos, options)
    centre = fit_schedule(demos, dataclasses.replace(options, mouth=task.mouth))
    drinking = (schedule.t >= 0.45 * schedule.t[-1]) & (schedule.t <= 0.65 * schedule.t[-1])
    assert np.abs(schedule.ref_pos[drinking] - options.mouth).max() < 0.002
    k = [np.linalg.eigvalsh(s.kp[drinking][:, :3, :3]).min() for s in (schedule, centre)]
    assert k[0] >= 0.8 * k[1]
    assert schedule.meta["conditioned"]["mouth"] == list(options.mouth)
    # the latent space without the person's place: r = 3 at 95 % again, lateral y redundant
    assert schedule.r == 3 and schedule.meta["information_ratio"][2] >= 0.95
    assert np.abs(schedule.omega[1]).max() < 0.1
    # unconditioned, the person's spread leaves the drinking compliant
    free = fit_schedule(demos, FitOptions())
    assert np.linalg.eigvalsh(free.kp[drinking][:, :3, :3]).min() < 0.5 * k[1]


def test_a_scenario_conditions_on_its_mouth_and_warns_outside_the_demonstrated(tmp_path):
    """`[controller] condition`: the fit conditioned on [scene] mouth. The shipped set has one
    mouth; 8 cm away is outside its spread, which the summary says, and the run still works."""
    from vic.scenario import load
    from vic.workflows.run import run

    base = load("give_water")
    summaries = {}
    for label, mouth in (("there", base.mouth), ("elsewhere", base.mouth + [0.0, 0.08, 0.0])):
        scenario = dataclasses.replace(base, condition=True, mouth=mouth, duration=1.0,
                                       output=tmp_path / f"{label}.mcap")
        summaries[label] = run(scenario)
    assert summaries["there"].mouth_outside == 0.0
    assert summaries["elsewhere"].stop_reason == "completed"
    assert 0.05 < summaries["elsewhere"].mouth_outside < 0.08
    assert "outside the mouths the demonstrations were made for" in summaries["elsewhere"].text()
    assert "outside" not in summaries["there"].text()


@pytest.fixture(scope="module")
def conditioned_fmu(anywhere, tmp_path_factory):
    """A schedule conditioned on the demonstrated mouth, its FMUs (3 and 2), and the schedule
    fitted directly for another mouth (what the FMU's re-conditioning must give)."""
    from vic.controller.export import export
    from vic.learning.schedule import save

    task, demos = anywhere
    folder = tmp_path_factory.mktemp("online")
    there = np.array(task.mouth)
    elsewhere = there + [0.06, -0.05, 0.04]
    path = save(fit_schedule(demos, FitOptions(mouth=tuple(there))), folder / "there.vics")
    direct = fit_schedule(demos, FitOptions(mouth=tuple(elsewhere)))
    own = fit_schedule(demos, FitOptions(mouth=tuple(there)))
    fmus = {fmi: export(path, folder / f"c{fmi}.fmu", fmi) for fmi in (3, 2)}
    return fmus, there, elsewhere, direct, own


def _reference_at(schedule, phase):
    return np.array([np.interp(phase, schedule.t, schedule.ref_pos[:, k]) for k in range(3)])


def _driven(fmu, fmi, mouth, active=True, blend=0.5):
    from fmu_driver import Driver
    from vic.model.robots import WAM

    driver = Driver(fmu, fmi).initialize(mode=1, time_scaling=False, mouth_blend=blend,
                                         **{"mouth.x": mouth[0], "mouth.y": mouth[1],
                                            "mouth.z": mouth[2], "mouth.active": active})
    driver.set("q", WAM.ready)
    return driver


@pytest.mark.parametrize("fmi", [3, 2])
def test_the_fmu_re_conditions_on_the_mouth_input_as_the_fit_does(conditioned_fmu, fmi):
    """The mouth input elsewhere from the start: the FMU's reference is the schedule fitted
    for that mouth (the conditioned mean is affine in the mouth); inactive, its own."""
    fmus, there, elsewhere, direct, own = conditioned_fmu
    for mouth, active, expected in ((elsewhere, True, direct), (elsewhere, False, own),
                                    (there, True, own)):
        driver = _driven(fmus[fmi], fmi, mouth, active)
        worst = 0.0
        for k in range(1050):
            if k % 50 == 0:
                phase = float(driver.get("phase")[0])
                off = driver.get("ref_pos") - _reference_at(expected, phase)
                worst = max(worst, np.abs(off).max())
            driver.step(0.01)
        driver.free()
        assert worst < 1e-9, (active, worst)


@pytest.mark.parametrize("fmi", [3, 2])
def test_a_moved_mouth_is_followed_without_a_jump(conditioned_fmu, fmi):
    """The mouth input jumps 9 cm at 5 s (drinking): the reference follows through the
    critically damped filter, within 1 % of the jump after mouth_blend, and then is the fit's
    for the new mouth; its velocity is continuous, so no step of it jumps."""
    fmus, there, elsewhere, direct, own = conditioned_fmu
    driver = _driven(fmus[fmi], fmi, there, blend=0.5)
    h, previous, steps, settled = 0.001, None, [], None
    jump = np.linalg.norm(elsewhere - there)
    for k in range(7000):
        if k == 5500:
            phase = float(driver.get("phase")[0])
            moved = driver.get("ref_pos") - _reference_at(own, phase)
            settled = np.linalg.norm(moved - (_reference_at(direct, phase) -
                                              _reference_at(own, phase)))
        if k == 5000:
            for axis, value in zip("xyz", elsewhere):
                driver.set(f"mouth.{axis}", value)
        ref = driver.get("ref_pos")
        if previous is not None:
            steps.append(np.linalg.norm(ref - previous))
        previous = ref
        driver.step(h)
    phase = float(driver.get("phase")[0])
    assert np.abs(driver.get("ref_pos") - _reference_at(direct, phase)).max() < 1e-9
    driver.free()
    assert settled < 0.01 * jump * 1.05  # (G is not 1 everywhere: the fit's own share)
    # the filter's fastest: omega jump / e = 0.44 mm a millisecond, from rest
    assert max(steps[5000:]) < 0.0005 and steps[5000] < 2e-5


def test_the_head_moves_while_drinking_and_the_glass_follows(tmp_path):
    """[scene] mouth_waypoints: the head moves 4 cm sideways while drinking; the FMU follows
    the mouth input (mode 1, demonstrations with the person anywhere in +-10 cm): the TCP
    within 8 mm of the mouth 1 s after the head stops, within 5 mm on average while drinking,
    no torque limited."""
    from vic.cosim.script import Script
    from vic.logs.reader import read
    from vic.scenario import load
    from vic.workflows.run import run

    from vic.demos.give_water import write_set

    write_set(tmp_path / "demos", 20, 0, GiveWater(mouth_region=(0.1, 0.1, 0.1)))
    (tmp_path / "head.toml").write_text(f'''
name = "head"
duration = 11.0
[robot]
start = "reference"
[controller]
mode = 1
demonstrations = "{tmp_path / 'demos'}"
condition = true
[scene]
mouth = [0.55, 0.0, 0.50]
mouth_waypoints = [[4.6, 0.55, 0.0, 0.50], [5.4, 0.55, -0.04, 0.50]]
glass = true
''')
    scenario = dataclasses.replace(load(tmp_path / "head.toml"), output=tmp_path / "head.mcap")
    summary = run(scenario)
    log = read(tmp_path / "head.mcap")
    mouth = Script(scenario).mouth(0, len(log.t))
    assert np.allclose(mouth[np.searchsorted(log.t, 6.0)], [0.55, -0.04, 0.50])
    off = np.linalg.norm(log.ee_pos - mouth, axis=1)
    drinking = (log.t >= 4.5) & (log.t < 7.0)
    assert off[np.searchsorted(log.t, 6.4)] < 0.008
    assert off[drinking].mean() < 0.005 and off[drinking].max() < 0.010
    assert summary.saturated_steps == 0 and summary.mouth_outside == 0.0


@pytest.mark.parametrize("scene, reason", [
    ('mouth_waypoints = [[5.0, 0.5, 0.0, 0.5]]', "needs [scene] mouth"),
    ('mouth = [0.55, 0.0, 0.5]\nmouth_waypoints = [[5.0, 0.5, 0.0]]',
     "expected a list of [t, x, y, z] lists"),
    ('mouth = [0.55, 0.0, 0.5]\nmouth_waypoints = [[5.0, 0.5, 0.0, 0.5], [4.0, 0.5, 0.0, 0.5]]',
     "waypoint times must increase"),
])
def test_bad_mouth_waypoints_name_the_key(tmp_path, scene, reason):
    from vic.scenario import ScenarioError, load

    path = tmp_path / "s.toml"
    path.write_text(f"duration = 1.0\n[controller]\nmode = 0\n[scene]\n{scene}\n")
    with pytest.raises(ScenarioError) as error:
        load(path)
    assert "mouth_waypoints" in str(error.value) and reason in str(error.value)
    assert str(path) in str(error.value)
