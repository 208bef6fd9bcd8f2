"""vic-run reproduce: every claim of the paper checked on vic's full-length runs."""

from pathlib import Path

import pytest

from vic.workflows.reproduce import reproduce

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduction")
    return out, reproduce(out, "reproduction.md")


def test_every_claim_holds(report):
    """All but one: the Panda's orientation misses its 2 deg tracking bound (3.6 deg where
    the glass tilts fastest: the report's discussion says why)."""
    _, rep = report
    failing = [(c.claim, robot) for c in rep.claims
               for robot, (_, holds) in c.measured.items() if not holds]
    assert failing == [("accurate tracking without obstacles (mode 1 and 2)", "panda")]
    assert len(rep.claims) >= 12
    ran = {c.claim: set(c.measured) for c in rep.claims}
    assert ran["one obstacle: the TCP keeps out of the obstacle"] == {"wam", "panda"}
    assert ran["two obstacles: the TCP keeps out of the obstacles"] == {"wam"}


def test_the_claims_the_issue_names(report):
    _, rep = report
    n = rep.numbers
    assert n["r"] == 3 and n["ratio"][2] >= 0.95
    assert n["pos_moving"] < n["pos_drink"]
    for figure in ("fig6_one_obstacle", "fig7_two_obstacles"):
        assert min(n[figure]["clearance"]) > 0  # never closer to a centre than the radius
        assert max(n[figure]["returns"]) < 0.01  # within 1 cm 1 s after each obstacle
    for approach, drinking in n["push"].values():
        assert approach > drinking  # compliant where the demonstrations varied
    assert n["time_scaling"]["paused_advance"] == 0
    assert n["time_scaling"]["held_rate"] < 0.2
    for row in n["whole_arm"]:  # every obstacle scenario of vic's law, both laws (issue 22)
        assert row["arm"]["vic"] >= 0.005 and row["contact"] == 0
        assert row["back"] <= 1.0  # s from each detour's peak back within 1 cm
        assert row["arm"]["paper"] < 0  # the paper's law runs the arm into the ball
    panda = rep.by_robot["panda"]
    assert panda["r"] == 3 and panda["ratio"][2] >= 0.95
    assert min(panda["fig6_one_obstacle"]["clearance"]) > 0
    for approach, drinking in panda["push"].values():
        assert approach > drinking


def test_the_report_is_written_with_its_figures(report):
    out, rep = report
    text = (out / "reproduction.md").read_text()
    assert "| claim | paper | WAM | holds? | Panda | holds? |" in text
    for path in rep.figures:
        assert path.exists() and path.read_bytes()[:4] == b"\x89PNG"
        assert path.relative_to(out).as_posix() in text


def test_the_committed_report_is_up_to_date(report):
    out, _ = report
    committed = (ROOT / "docs" / "reproduction.md").read_text()
    assert committed == (out / "reproduction.md").read_text(), \
        "regenerate: vic-run reproduce -o docs --report-name reproduction.md"
