"""ProMP, DR-ProMP (EM), orientation covariance, stiffness and the schedule file."""

from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from scipy.linalg import subspace_angles
from scipy.spatial.transform import Rotation

from vic.cli.main import main
from vic.demos.give_water import demonstrations
from vic.learning import drpromp, orientation, promp, stiffness
from vic.learning.fit import FitOptions, fit_schedule, learning_states
from vic.learning.schedule import ScheduleError, load, save

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def demos():
    return demonstrations(20, seed=0)


@pytest.fixture(scope="module")
def schedule(demos):
    return fit_schedule(demos)


def test_promp_mean_reproduces_a_single_demonstration(demos):
    r0 = Rotation.identity()
    (z, *_), (y, *_) = learning_states(demos[:1], r0)
    model = promp.fit([z, z], [y, y], n_basis=25)
    phi = promp.basis(z, 25)
    projection = phi @ np.linalg.lstsq(phi, y, rcond=None)[0]
    assert np.allclose(model.mean(z), projection, atol=1e-6)  # the best the basis can do
    assert np.abs(model.mean(z) - y)[:, :3].max() < 5e-3  # m: within the basis resolution
    assert np.allclose(model.cov(z), 0.0, atol=1e-12)  # identical demonstrations: no spread


def test_promp_covariance_is_eq5_and_velocity_is_the_derivative(demos):
    phases, ys = learning_states(demos, Rotation.identity())
    model = promp.fit(phases, ys, n_basis=12, durations=[d.duration for d in demos])
    z = np.array([0.3])
    psi = np.kron(np.eye(6), promp.basis(z, 12))  # Psi_t^T (6, 6 N)
    assert np.allclose(model.cov(z)[0], psi @ model.cov_w @ psi.T, atol=1e-15)
    h = 1e-6
    numeric = (model.mean(z + h) - model.mean(z - h)) / (2 * h) / model.duration
    assert np.allclose(model.velocity(z), numeric, atol=1e-7)


def _latent_data(omega, rng, noise=0.01, n_basis=10):
    phases, ys = [], []
    for _ in range(15):
        z = np.linspace(0, 1, int(rng.integers(150, 250)))
        x = promp.basis(z, n_basis) @ rng.normal(size=(n_basis, omega.shape[1]))
        ys.append(x @ omega.T + noise * rng.normal(size=(len(z), 6)) * [1, 2, 1, 3, 1, 2])
        phases.append(z)
    return phases, ys


@pytest.mark.parametrize("r", [2, 3])
def test_em_recovers_a_known_latent_space(r):
    rng = np.random.default_rng(r)
    omega = np.linalg.qr(rng.normal(size=(6, r)))[0]
    phases, ys = _latent_data(omega, rng)
    model = drpromp.fit(phases, ys, r, n_basis=10)
    assert np.degrees(subspace_angles(model.omega, omega)).max() < 2.0
    assert np.allclose(model.omega.T @ model.omega, np.eye(r), atol=1e-10)
    p = model.null_projector()
    assert np.allclose(p @ omega, 0.0, atol=0.05) and np.allclose(p @ p, p, atol=1e-12)


def test_em_log_likelihood_never_decreases(demos):
    phases, ys = learning_states(demos, Rotation.identity())
    start = np.mean([y[0] for y in ys], axis=0)
    model = drpromp.fit(phases, [y - start for y in ys], 3, n_basis=15, iterations=40, tol=0)
    ll = np.array(model.log_likelihood)
    assert len(ll) == 40
    assert np.all(np.diff(ll) >= -1e-9 * np.abs(ll[1:]))
    assert ll[-1] > ll[0]


def test_the_95_percent_rule():
    y = np.diag([10.0, 5.0, 4.0, 0.5, 0.3, 0.2])
    # cumulative shares 0.50, 0.75, 0.95, 0.975, ...: r is the first to reach `keep`
    assert drpromp.choose_r(y, 0.95) == 3 and drpromp.choose_r(y, 0.96) == 4
    assert drpromp.choose_r(y, 0.75) == 2


def test_stiffness_equals_eqs_12_13_by_hand():
    rot = Rotation.from_rotvec([0.3, -0.2, 0.5]).as_matrix()
    variances = np.array([[1e-4, 4e-4, 1e-2], [2e-4, 1e-3, 5e-3]])
    covs = np.array([rot @ np.diag(v) @ rot.T for v in variances])
    k_min, k_max = 150.0, 1000.0
    lam = 1 / variances  # eigenvalues of Sigma^-1
    lo, hi = lam.min(), lam.max()
    expected = []
    for lam_t in lam:
        d = k_min + (k_max - k_min) * (np.log(lam_t) - np.log(lo)) / (np.log(hi) - np.log(lo))
        expected.append(rot @ np.diag(d) @ np.linalg.inv(rot))
    assert np.allclose(stiffness.stiffness(covs, (k_min, k_max)), expected, atol=1e-9)


def test_schedule_gains_are_spd_inside_the_ranges(schedule):
    for block, (lo, hi) in ((slice(0, 3), stiffness.POSITION_RANGE),
                            (slice(3, 6), stiffness.ORIENTATION_RANGE)):
        k = schedule.kp[:, block, block]
        assert np.allclose(k, np.swapaxes(k, 1, 2), atol=1e-12)
        eig = np.linalg.eigvalsh(k)
        assert eig.min() >= lo - 1e-9 and eig.max() <= hi + 1e-9
        assert np.isclose(eig.min(), lo) and np.isclose(eig.max(), hi)
    assert np.all(np.linalg.eigvalsh(schedule.kd) > 0)
    assert np.allclose(schedule.kp[:, :3, 3:], 0.0)  # coupling dropped (Eq. 11)


def test_stiffness_follows_the_give_water_phases(schedule):
    phase = schedule.t / schedule.t[-1]
    moving = (phase > 0.1) & (phase < 0.3)
    drinking = (phase > 0.45) & (phase < 0.65)
    pos = np.linalg.norm(schedule.kp[:, :3, :3], axis=1)  # column norms (P, 3)
    assert pos[drinking][:, [0, 2]].min() > pos[moving][:, [0, 2]].max()
    ori = np.linalg.norm(schedule.kp[:, 3:, 3:], axis=1)
    tilt_axis = 1  # the glass tilts about base y
    assert ori[drinking, tilt_axis].mean() < 0.5 * ori[drinking][:, [0, 2]].mean()
    assert schedule.r == 3 and schedule.meta["information_ratio"][2] >= 0.95


def test_orientation_covariance_against_sampling():
    rng = np.random.default_rng(11)
    r0 = Rotation.from_rotvec([0.2, -0.4, 0.1])
    mean_eps = np.array([0.05, 0.2, -0.03])
    a = rng.normal(size=(3, 3)) * 0.01
    cov_eps = a @ a.T
    eps = rng.multivariate_normal(mean_eps, cov_eps, size=200_000)
    mean_rot = Rotation.from_quat(orientation.absolute_quat(mean_eps, r0), scalar_first=True)
    samples = orientation.to_rotation(orientation.absolute_quat(eps, r0))
    rotvec = (samples * mean_rot.inv()).as_rotvec()  # base-frame perturbations
    reference = np.cov(rotvec, rowvar=False)
    for kw in ({"samples": 0}, {"samples": 20_000}):
        geo = orientation.geometric_covariance(mean_eps, cov_eps, r0, **kw)
        assert np.abs(geo - reference).max() < 0.03 * np.abs(reference).max(), kw
    # The paper's 10 samples are far less accurate than the linearisation.
    ten = orientation.geometric_covariance(mean_eps, cov_eps, r0, samples=10,
                                           rng=np.random.default_rng(0))
    lin = orientation.geometric_covariance(mean_eps, cov_eps, r0)
    assert np.abs(ten - reference).max() > np.abs(lin - reference).max()


def test_scalar_part_is_eq_28():
    eps = np.array([0.1, -0.2, 0.3])
    assert orientation.scalar_part(eps) == pytest.approx(np.sqrt(1 - eps @ eps))


def test_schedule_file_round_trip(schedule, tmp_path):
    back = load(save(schedule, tmp_path / "s.vics"))
    for name in ("t", "ref_pos", "ref_quat", "ref_vel", "kp", "kd", "cov_pos", "cov_ori",
                 "omega", "omega_pinv", "online"):
        assert np.array_equal(getattr(back, name), getattr(schedule, name)), name
    assert back.meta == schedule.meta and back.meta["sources"][0] == "give_water_00.csv"
    assert np.allclose(back.omega_pinv @ back.omega, np.eye(back.r), atol=1e-12)


def _corrupt(text, line, new):
    lines = text.splitlines()
    lines[line] = new(lines[line])
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("edit, reason", [
    (lambda t: _corrupt(t, 0, lambda s: "vic-schedule 1"),
     "version 1, this vic reads version 2: fit it again"),
    (lambda t: _corrupt(t, 0, lambda s: "hello"), "not a vic schedule"),
    (lambda t: _corrupt(t, 1, lambda s: "meta {"), "meta is not JSON"),
    (lambda t: _corrupt(t, 2, lambda s: s.rsplit(" ", 1)[0]), "values for 6x3"),
    (lambda t: _corrupt(t, 4, lambda s: "online 1 2 3"), "line 5: expected 'online' and 10 numbers"),
    (lambda t: _corrupt(t, 8, lambda s: s.rsplit(" ", 1)[0]), "line 9: 121 numbers, expected 122"),
    (lambda t: _corrupt(t, 9, lambda s: " ".join(["0"] * 122)), "must increase"),
])
def test_bad_schedule_files_are_rejected(schedule, tmp_path, edit, reason):
    path = save(schedule, tmp_path / "s.vics")
    path.write_text(edit(path.read_text()))
    with pytest.raises(ScheduleError) as err:
        load(path)
    assert str(path) in str(err.value) and reason in str(err.value)


def test_a_non_spd_stiffness_is_rejected(schedule, tmp_path):
    import copy
    bad = copy.deepcopy(schedule)
    bad.kp[5, 0, 0] = -1.0
    with pytest.raises(ScheduleError, match=r"kp at t = 0.5 s is not positive definite"):
        load(save(bad, tmp_path / "s.vics"))


def test_fit_and_plot_commands(tmp_path):
    demos = Path(__file__).resolve().parents[1] / "scenarios" / "demos" / "give_water"
    out = tmp_path / "give_water.vics"
    runner = CliRunner()
    result = runner.invoke(main, ["fit", str(demos), "-o", str(out), "--period", "0.05"])
    assert result.exit_code == 0, result.output
    assert "r = 3" in result.output
    schedule = load(out)
    assert np.allclose(np.diff(schedule.t), 0.05)
    png = tmp_path / "fig5.png"
    result = runner.invoke(main, ["plot-stiffness", str(out), "-o", str(png)])
    assert result.exit_code == 0, result.output
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    result = runner.invoke(main, ["plot-stiffness", str(tmp_path / "none.vics"), "-o", str(png)])
    assert result.exit_code == 2 and "cannot read" in result.output


def test_fit_options_r_overrides_the_rule(demos):
    assert fit_schedule(demos, FitOptions(r=2)).r == 2


def test_split_units_spans_position_and_rotation_apart():
    """A latent direction 0.14 rad from x towards the tilt axis (metres and radians
    mixed) and one along rot z: per unit, x (cos^2 > 1/2) and rot z are kept, the tilt's
    small share is not; the projector has no force-to-moment block."""
    from vic.learning.fit import split_units

    a = 0.14
    omega = np.zeros((6, 2))
    omega[[0, 4], 0] = np.cos(a), np.sin(a)
    omega[5, 1] = 1.0
    split = split_units(omega)
    p = split @ split.T
    assert np.allclose(split.T @ split, np.eye(2))
    assert np.allclose(np.diag(p), [1, 0, 0, 0, 0, 1]) and np.allclose(p[:3, 3:], 0)


def test_split_units_keeps_the_shipped_task_space(demos):
    """On the shipped demonstrations the learnt Omega already lies almost wholly in
    (x, z) and the tilt axis: split, the task space moves by less than 3 degrees."""
    split, learnt = (fit_schedule(demos, FitOptions(split_units=s)).omega for s in (True, False))
    assert split.shape == learnt.shape == (6, 3)
    assert np.degrees(subspace_angles(split, learnt)).max() < 3
    assert np.allclose((split @ split.T)[:3, 3:], 0)
    assert np.abs((learnt @ learnt.T)[:3, 3:]).max() > 0.01  # the learnt one mixes them


def test_fitted_schedule_is_fitted_once_per_input(tmp_path, monkeypatch):
    from vic.learning import fit, fitted

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    folder = tmp_path / "demos"
    folder.mkdir()
    for source in sorted((ROOT / "scenarios" / "demos" / "give_water").glob("*.csv"))[:4]:
        (folder / source.name).write_bytes(source.read_bytes())
    fits = []
    monkeypatch.setattr(fit, "fit_schedule", lambda demos, options: fits.append(1) or
                        fit_schedule(demos, options))
    first = fitted.fitted_schedule(folder)
    assert fitted.fitted_schedule(folder) == first and len(fits) == 1  # the second from the cache
    assert load(first).ref_pos.shape[1] == 3
    assert fitted.fitted_schedule(folder, FitOptions(period=0.05)) != first  # other options
    demo = sorted(folder.glob("*.csv"))[0]
    demo.write_text(demo.read_text().replace("0.4", "0.40", 1))  # the same numbers, other bytes
    assert fitted.fitted_schedule(folder) != first and len(fits) == 3
