"""/stiffness/ellipsoid: decoded with the schema the file carries (mcap's protobuf decoder,
Foxglove's own foxglove.SceneUpdate), against K_P of /stiffness at the same stamps."""

import dataclasses

import numpy as np
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory
from scipy.spatial.transform import Rotation

from vic.logs import topics as T
from vic.logs.ellipsoid import quaternion_from_matrix
from vic.logs.reader import read
from vic.scenario import load
from vic.workflows.run import run


def test_quaternions_from_matrices_are_scipys():
    rotations = Rotation.random(500, random_state=3)
    ours = quaternion_from_matrix(rotations.as_matrix())
    theirs = rotations.as_quat(scalar_first=True)
    theirs *= np.sign(theirs[:, :1])
    np.testing.assert_allclose(ours, theirs, atol=1e-14)
    half_turns = np.array([np.diag(d) for d in ([1, -1, -1], [-1, 1, -1], [-1, -1, 1])], float)
    np.testing.assert_allclose(np.abs(quaternion_from_matrix(half_turns)), np.eye(4)[1:])


def test_the_ellipsoid_is_k_p_at_the_tcp(tmp_path):
    out = tmp_path / "push.mcap"
    run(dataclasses.replace(load("push"), duration=2.4, output=out))  # K_P changes shape
    with out.open("rb") as f:
        messages = [(message.log_time, decoded, schema.name) for schema, _, message, decoded in
                    make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(
                        topics=[T.STIFFNESS_ELLIPSOID])]
    assert len(messages) == 2400 // T.ELLIPSOID_EVERY  # 20 Hz over the 2400 steps, from t = 0
    assert {name for *_, name in messages} == {"foxglove.SceneUpdate"}
    log = read(out)
    stiffness_at = {round(t, 6): np.array(k).reshape(3, 3)
                    for t, k in zip(log.stiffness["time"], log.stiffness["position"])}
    shapes = []
    for ns, update, _ in messages:
        (entity,) = update.entities
        (sphere,) = entity.spheres
        assert entity.frame_id == T.FRAME and entity.id == "stiffness"
        k = stiffness_at[round(ns * 1e-9, 6)]
        step = round(ns * 1e-9 / 0.001)
        p, o, s = sphere.pose.position, sphere.pose.orientation, sphere.size
        np.testing.assert_allclose([p.x, p.y, p.z], log.ee_pos[step], atol=1e-12)
        axes = Rotation.from_quat([o.w, o.x, o.y, o.z], scalar_first=True).as_matrix()
        sizes = np.array([s.x, s.y, s.z])
        # the rotated, scaled sphere is K_P: R diag(size / scale) R^T, and the sizes are its
        # eigenvalues, smallest first
        rebuilt = axes @ np.diag(sizes / T.ELLIPSOID_SCALE) @ axes.T
        np.testing.assert_allclose(rebuilt, k, rtol=0, atol=1e-9 * np.abs(k).max())
        np.testing.assert_allclose(sizes / T.ELLIPSOID_SCALE, np.linalg.eigvalsh(k),
                                   rtol=1e-12)
        assert np.linalg.det(axes) > 0
        shapes.append(sizes)
    assert np.ptp(np.array(shapes), axis=0).max() > 0.01  # it changes shape along the task
    assert len(log.ellipsoids["time"]) == len(messages)
