"""plant/wam7.urdf against Barrett's published numbers, typed here once more from
shared/wam7-parameters.md, and the URDF reader's errors."""

import numpy as np
import pytest

from vic.model import robot as description
from vic.model.urdf import UrdfError, read_chain

PI2 = np.pi / 2
# a, alpha, d, lower, upper, peak torque
DH = [
    (0, -PI2, 0, -2.6, 2.6, 82.1),
    (0, PI2, 0, -2.0, 2.0, 109.5),
    (0.045, -PI2, 0.55, -2.8, 2.8, 65.2),
    (-0.045, PI2, 0, -0.9, 3.1, 31.2),
    (0, -PI2, 0.30, -4.76, 1.24, 12.4),
    (0, PI2, 0, -1.6, 1.6, 12.4),
    (0, 0, 0.0609, -3.0, 3.0, 2.2),
]
# mass, COM in DH frame i, (Ixx, Iyy, Izz, Ixy, Ixz, Iyz)
DYNAMICS = [
    (10.7677, (-0.00443, 0.12189, -0.00066),
     (0.13488033, 0.11328369, 0.09046330, -0.00213041, -0.00012485, 0.00068555)),
    (3.8749, (-0.00237, 0.03106, 0.01542),
     (0.02140958, 0.01377875, 0.01558906, 0.00027172, 0.00002461, -0.00181920)),
    (1.8023, (-0.03826, 0.20751, 0.00003),
     (0.05911077, 0.00324550, 0.05927043, -0.00249612, 0.00000738, -0.00001767)),
    (2.17266212, (0.00553408, 0.00006822, 0.11927695),
     (0.01067491, 0.01058659, 0.00282036, 0.00004503, -0.00135557, -0.00011002)),
    (0.35655692, (0.00005483, 0.02886286, 0.00148493),
     (0.00037112, 0.00019434, 0.00038209, -0.00000008, -0.00000003, -0.00001613)),
    (0.40915886, (-0.00005923, -0.01686123, 0.02419052),
     (0.00054889, 0.00023846, 0.00045133, 0.00000019, -0.00000010, -0.00004430)),
    (0.07548270, (0.00014836, 0.00007252, -0.00335185),
     (0.00003911, 0.00003877, 0.00007614, 0.00000019, 0, 0)),
]


def _rx(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


@pytest.fixture(scope="module")
def chain():
    return read_chain(description.URDF_PATH, description.TOOL_LINK)


def test_chain_is_base_to_tool_with_seven_revolute_joints(chain):
    assert chain.root == description.BASE_LINK
    assert tuple(j.name for j in chain.revolute) == description.JOINT_NAMES
    assert [j.type for j in chain.joints] == ["revolute"] * 7 + ["fixed"]
    assert chain.joints[-1].child == description.TOOL_LINK


def test_joint_origins_follow_the_dh_table(chain):
    # Joint i+1 (and the tool frame after joint 7) sits at (a_i, 0, d_i), rpy (alpha_i, 0, 0).
    assert np.allclose(chain.joints[0].origin.xyz, 0) and np.allclose(chain.joints[0].origin.rpy, 0)
    for (a, alpha, d, *_), joint in zip(DH, chain.joints[1:]):
        assert np.allclose(joint.origin.xyz, [a, 0, d], atol=1e-15)
        assert np.allclose(joint.origin.rpy, [alpha, 0, 0], atol=1e-15)
    for joint in chain.revolute:
        assert np.array_equal(joint.axis, [0, 0, 1])


def test_limits_and_peak_torques(chain):
    for (*_, lower, upper, peak), joint in zip(DH, chain.revolute):
        assert (joint.lower, joint.upper, joint.effort) == (lower, upper, peak)
    lower = np.array([j.lower for j in chain.revolute])
    upper = np.array([j.upper for j in chain.revolute])
    assert np.all((lower <= description.HOME) & (np.array(description.HOME) <= upper))


def test_inertials_are_barretts_moved_into_the_link_frame(chain):
    for i, ((a, alpha, d, *_), (mass, com, inertia)) in enumerate(zip(DH, DYNAMICS)):
        inertial = chain.inertials[f"wam_link{i + 1}"]
        assert inertial.mass == mass
        assert np.allclose(inertial.origin.xyz, np.array([a, 0, d]) + _rx(alpha) @ com, atol=1e-9)
        assert np.allclose(inertial.origin.rpy, [alpha, 0, 0], atol=1e-15)
        ixx, iyy, izz, ixy, ixz, iyz = inertia
        assert np.allclose(inertial.inertia, [[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]],
                           atol=1e-15)
    assert chain.inertials[description.TOOL_LINK].mass <= 1e-6


URDF_HEAD = '<?xml version="1.0"?><robot name="r"><link name="base"/>'
GOOD_LINK = ('<link name="l1"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" '
             'iyy="1" iyz="0" izz="1"/></inertial></link>')
GOOD_JOINT = ('<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>'
              '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>')


@pytest.mark.parametrize("body, message", [
    (GOOD_LINK + GOOD_JOINT.replace("revolute", "prismatic"), "joint type 'prismatic'"),
    (GOOD_LINK.replace('<mass value="1"/>', "") + GOOD_JOINT, "needs <mass>"),
    ('<link name="l1"/>' + GOOD_JOINT, "no <inertial>"),
    (GOOD_LINK + GOOD_JOINT.replace('xyz="0 0 1"', 'xyz="0 0"'), "expected 3 numbers"),
    (GOOD_LINK + GOOD_JOINT.replace('xyz="0 0 1"', 'xyz="0 0 0"'), "zero axis"),
    (GOOD_LINK + GOOD_JOINT.replace('<limit lower="-1" upper="1" effort="1" velocity="1"/>', ""),
     "needs <limit>"),
    (GOOD_LINK.replace('ixx="1"', 'ixx="heavy"') + GOOD_JOINT, "bad number"),
])
def test_bad_urdf_is_rejected_naming_file_and_element(tmp_path, body, message):
    path = tmp_path / "bad.urdf"
    path.write_text(URDF_HEAD + body + "</robot>")
    with pytest.raises(UrdfError) as err:
        read_chain(path, "l1")
    assert str(path) in str(err.value) and message in str(err.value)


def test_unreadable_urdf_and_unknown_tip(tmp_path):
    path = tmp_path / "broken.urdf"
    path.write_text("<robot><link")
    with pytest.raises(UrdfError, match="cannot read URDF"):
        read_chain(path, "l1")
    with pytest.raises(UrdfError, match="no link named 'nowhere'"):
        read_chain(description.URDF_PATH, "nowhere")
