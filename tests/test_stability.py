"""The Kronander-Billard condition on a schedule (vic.learning.stability), against the scalar
case worked by hand, and the rate limit that makes a schedule meet it."""

import numpy as np
import pytest
from click.testing import CliRunner

from vic.cli.main import main
from vic.learning import stability, stiffness

M, D = 2.0, 40.0  # kg, N s/m: (i) holds for alpha < D / M = 20 1/s


def _exponential(rate: float, n: int = 101, dt: float = 0.01):
    """k(t) = 100 exp(rate t) N/m and a constant damping, as (P, 3, 3) blocks."""
    t = np.arange(n) * dt
    k = 100 * np.exp(rate * t)[:, None, None] * np.eye(3)
    return t, k, np.broadcast_to(D * np.eye(3), k.shape)


def test_condition_is_the_formula_written_out():
    t = np.array([0.0, 0.5])
    k = np.array([np.diag([100.0, 200.0, 300.0]), np.diag([150.0, 180.0, 300.0])])
    d = np.array([np.diag([20.0, 20.0, 20.0]), np.diag([30.0, 20.0, 10.0])])
    alpha = 3.0
    # dK/dt + alpha dD/dt - 2 alpha K_mid, diagonal: its largest entry
    by_hand = max((150 - 100) / 0.5 + alpha * (30 - 20) / 0.5 - 2 * alpha * 125,
                  (180 - 200) / 0.5 + 0 - 2 * alpha * 190,
                  0 + alpha * (10 - 20) / 0.5 - 2 * alpha * 300)
    assert stability.condition(t, k, d, M, alpha)[0] == pytest.approx(by_hand)


@pytest.mark.parametrize("share, holds", [(0.8, True), (1.2, False)])
def test_an_exponential_rise_holds_below_twice_d_over_m(share, holds):
    """Scalar case: k' = c k, d constant: (ii) reads c <= 2 alpha with alpha < d / m."""
    t, k, d = _exponential(share * 2 * D / M)
    check = stability.check(t, k, d, M, "position")
    assert check.alpha_max == pytest.approx(D / M)
    assert check.holds is holds
    assert (len(check.violated) == 0) is holds
    if not holds:
        assert len(check.violated) == len(t) - 1  # every interval rises too fast


def test_the_rate_limit_makes_a_schedule_hold():
    t, k, _ = _exponential(1.5 * 2 * D / M)
    design = (D / 2) ** 2 / 100  # the damping design's mass: 2 sqrt(m k) = D at k = 100
    alpha = 0.5 * D / M
    limited, cut = stability.limit_rate(t, k, M, design, 1.0, alpha)
    assert cut > 0 and np.all(limited[:, 0, 0] <= k[:, 0, 0] + 1e-9)
    d = stiffness.damping(limited, design, 1.0)
    assert np.all(stability.condition(t, limited, d, M, alpha) <= 1e-9)
    assert np.all(np.diff(limited[:, 0, 0]) >= 0)  # still rising, only slower
    # a schedule that holds already is left as it is
    slow = _exponential(0.1)[1]
    same, none = stability.limit_rate(t, slow, M, design, 1.0, alpha)
    assert none == 0 and np.array_equal(same, slow)


def test_fit_reports_the_condition_and_limits_the_rate(tmp_path):
    runner = CliRunner()
    result = runner.invoke(main, ["fit", "give_water", "-o", str(tmp_path / "s.vics"),
                                  "--apparent-inertia", "0.05"])
    assert result.exit_code == 0, result.output
    assert "position: holds with alpha" in result.output
    assert "orientation: fails at" in result.output
    result = runner.invoke(main, ["fit", "give_water", "-o", str(tmp_path / "l.vics"),
                                  "--apparent-inertia", "0.05", "--limit-stiffness-rate"])
    assert result.exit_code == 0, result.output
    assert "orientation: holds with alpha" in result.output and "cut at" in result.output
