"""vic-run render: a logged run drawn from the log alone, to GIF (Pillow) and MP4 (H.264,
imageio-ffmpeg), checked frame by frame."""

import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import imageio_ffmpeg
import numpy as np
import pytest
from click.testing import CliRunner
from PIL import Image
from processes import wait_until_gone

from vic.cli.main import main
from vic.logs.reader import read
from vic.render.camera import camera
from vic.render.frames import Renderer

BASELINE = Path(__file__).resolve().parent / "baselines" / "one_obstacle.mcap"  # 1.5 s
WIDTH, HEIGHT = 320, 180


def _gif_frames(path):
    with Image.open(path) as image:
        frames = []
        for k in range(image.n_frames):
            image.seek(k)
            frames.append(np.asarray(image.convert("RGB"), float))
    return frames


def _mp4_frames(path):
    """ffmpeg's own decoding: its stream description, and the frames as RGB."""
    ffmpeg = imageio_ffmpeg.get_ffmpeg_exe()
    probe = subprocess.run([ffmpeg, "-hide_banner", "-i", str(path)], capture_output=True,
                           text=True).stderr
    raw = subprocess.run([ffmpeg, "-v", "error", "-i", str(path), "-f", "rawvideo", "-pix_fmt",
                          "rgb24", "-"], capture_output=True, check=True).stdout
    frames = np.frombuffer(raw, np.uint8).reshape(-1, HEIGHT, WIDTH, 3).astype(float)
    return probe, list(frames)


@pytest.mark.parametrize("suffix", [".gif", ".mp4"])
def test_render_writes_the_frames_asked_for(tmp_path, suffix):
    out = tmp_path / f"run{suffix}"
    result = CliRunner().invoke(main, ["render", str(BASELINE), "-o", str(out), "--size",
                                       f"{WIDTH}x{HEIGHT}", "--fps", "10", "--from", "0.2",
                                       "--to", "1.4", "--speed", "0.5"])
    assert result.exit_code == 0, result.output
    count = 25  # 1.2 s of the run at half speed: 2.4 s of video at 10 frames per second
    assert f"{count} frames" in result.output
    if suffix == ".gif":
        frames = _gif_frames(out)
    else:
        probe, frames = _mp4_frames(out)
        assert "Video: h264" in probe and " 10 fps" in probe and f"{WIDTH}x{HEIGHT}" in probe
    assert len(frames) == count
    assert all(f.shape == (HEIGHT, WIDTH, 3) for f in frames)
    changes = [np.abs(a - b).mean() for a, b in zip(frames, frames[1:])]
    assert min(changes) > 0  # the arm moves (and the caption's time changes) every frame
    assert np.abs(frames[-1] - frames[0]).mean() > 1.0
    assert not list(tmp_path.glob("*.part*"))


def test_the_arm_is_where_the_log_says():
    """The rendered arm is posed by the logged joints: PyBullet's own forward kinematics of
    them puts the tool at the logged TCP; a marker sphere at the logged TCP is drawn where the
    camera's projection (used for the overlays: path, trail, ellipsoid) puts it."""
    run = read(BASELINE)
    cam = camera("oblique", WIDTH * 2, HEIGHT * 2)
    with Renderer(run, cam) as renderer:
        marker = renderer.plant.add_obstacle("marker", (0.0, 0.0, -50.0), 0.02,
                                             rgba=(1.0, 0.0, 1.0, 1.0))
        for t in (0.1, 0.7, 1.3):
            k = renderer.step_at(t)
            renderer.frame(t)
            tool, _ = renderer.plant.tcp_pose()
            np.testing.assert_allclose(tool, run.ee_pos[k], atol=1e-6)
            # the marker alone (the arm turned away, so that it hides nothing)
            renderer.plant.set_state(run.q[k] + np.array([np.pi, 0, 0, 0, 0, 0, 0]))
            renderer.plant.move_obstacle("marker", run.ee_pos[k])
            image = renderer.plant.camera_image(cam.width, cam.height, cam.view,
                                                cam.projection).astype(int)
            magenta = (image[:, :, 0] > 120) & (image[:, :, 1] < 60) & (image[:, :, 2] > 120)
            rows, cols = np.nonzero(magenta)
            assert len(rows) > 10
            centroid = np.array([cols.mean() + 0.5, rows.mean() + 0.5])
            np.testing.assert_allclose(centroid, cam.project(run.ee_pos[k])[0], atol=2.0)
            renderer.plant.move_obstacle("marker", (0.0, 0.0, -50.0))
        assert marker.radius == 0.02


def test_cameras_by_name_or_angles():
    assert camera("top", 64, 36).elevation == -89.0
    custom = camera("30,-20,1.5", 64, 36)
    assert (custom.azimuth, custom.elevation, custom.distance) == (30.0, -20.0, 1.5)
    # the target projects to the image's centre
    assert np.allclose(custom.project(np.array(custom.target)), [32, 18], atol=1e-9)


def test_a_regression_report_shows_both_runs_side_by_side(tmp_path):
    baselines = BASELINE.parent
    result = CliRunner().invoke(main, ["compare", str(baselines / "give_water.mcap"),
                                       str(baselines / "give_water_latent.mcap"), "--report",
                                       str(tmp_path / "report")])
    assert result.exit_code == 1, result.output  # a regression
    assert "data:image/gif;base64," in (tmp_path / "report" / "report.html").read_text()
    frames = _gif_frames(tmp_path / "report" / "clip.gif")
    assert len(frames) > 5 and frames[0].shape == (180, 640, 3)
    # each half is its own run, drawn through the same camera at the same time (the clip's
    # first frame: the start of the span the page names)
    page = (tmp_path / "report" / "report.html").read_text()
    start = float(re.search(r"side by side, ([0-9.]+) to", page).group(1))
    cam = camera("oblique", 320, 180)
    alone = {}
    for name in ("give_water", "give_water_latent"):
        with Renderer(read(baselines / f"{name}.mcap"), cam) as renderer:
            alone[name] = np.asarray(renderer.frame(start, start), float)
    left, right = frames[0][:, :320], frames[0][:, 320:]
    assert (np.abs(left - alone["give_water"]).mean()
            < np.abs(left - alone["give_water_latent"]).mean())
    assert (np.abs(right - alone["give_water_latent"]).mean()
            < np.abs(right - alone["give_water"]).mean())


@pytest.mark.parametrize("suffix", [".mp4", ".gif"])
def test_a_render_stopped_by_sigterm_leaves_no_file_and_no_process(tmp_path, suffix):
    out = tmp_path / f"stopped{suffix}"
    process = subprocess.Popen([sys.executable, "-m", "vic", "render", str(BASELINE), "-o",
                                str(out), "--size", "640x360", "--fps", "60", "--speed", "0.1"],
                               stderr=subprocess.PIPE, text=True, start_new_session=True)
    time.sleep(4.0)  # under way: 900 frames take far longer
    assert process.poll() is None
    process.send_signal(signal.SIGTERM)
    _, stderr = process.communicate(timeout=30)
    assert process.returncode == 143
    assert "the render was stopped by SIGTERM; nothing was written" in stderr
    assert wait_until_gone(process.pid) == []  # ffmpeg, if it ran, went with it
    assert list(tmp_path.iterdir()) == []


def test_a_preset_camera_is_framed_on_the_robots_reach():
    from vic.logs.reader import read
    from vic.model.robots import PANDA, WAM
    from vic.render.camera import camera
    from vic.render.frames import Renderer

    oblique, own = camera("oblique", 64, 36), camera("40,-20,1.15", 64, 36)
    assert oblique.framed(1.0) == oblique
    assert oblique.framed(2.0).distance == 2 * oblique.distance
    assert oblique.framed(2.0).target == tuple(2 * x for x in oblique.target)
    assert own.framed(2.0) == own  # a camera the user placed stays where it is
    baselines = Path(__file__).resolve().parent / "baselines"
    with Renderer(read(baselines / "one_obstacle.mcap"), oblique) as renderer:
        assert renderer.camera == oblique
    with Renderer(read(baselines / "one_obstacle_panda.mcap"), oblique) as renderer:
        assert renderer.camera.distance == pytest.approx(oblique.distance * PANDA.reach / WAM.reach)
