"""vic-run view: a fresh run's log with vic's layout in a real viewer (Lichtblick's web build),
driven by headless Chromium (tests/viewer/drive.mjs), its screenshot checked: the arm in the 3D
panel and drawn curves in every plot. And its refusals, which need no browser.

The browser test needs the viewer folder ($VIC_VIEWER, else ../shared/viewer/lichtblick-web
beside the checkout), Debian's chromium, node and tests/viewer's puppeteer-core (`npm ci
--prefix tests/viewer`); without them it is skipped, saying which is missing, unless
VIC_REQUIRE_VIEWER_TEST=1 (CI sets it where the viewer is) makes that a failure.
"""

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from PIL import Image

from vic.cli.main import main
from vic.logs import viewer as web
from vic.logs.layout import layout_for
from vic.model.robots import WAM

ROOT = Path(__file__).resolve().parents[1]
VIEWER = Path(os.environ.get(web.ENVIRONMENT) or ROOT.parent / "shared" / "viewer" / "lichtblick-web")
DRIVER = ROOT / "tests" / "viewer"
FIGURE = ROOT / "docs" / "figures" / "viewer.png"
SEEK = "&time=1970-01-01T00:00:05Z"  # mid-run: the arm, the ball and the trail in view


def _missing() -> str | None:
    if not (VIEWER / "index.html").is_file():
        return f"no web viewer at {VIEWER} (set {web.ENVIRONMENT})"
    for tool in ("chromium", "node"):
        if shutil.which(tool) is None:
            return f"no {tool} on PATH"
    if not (DRIVER / "node_modules" / "puppeteer-core").is_dir():
        return "no puppeteer-core in tests/viewer (npm ci --prefix tests/viewer)"
    return None


@pytest.fixture(scope="module")
def log(tmp_path_factory):
    out = tmp_path_factory.mktemp("view") / "one_obstacle.mcap"
    result = CliRunner().invoke(main, ["run", "one_obstacle", "-o", str(out)])
    assert result.exit_code == 0, result.output
    return out


def _vic_run() -> list[str]:
    return [sys.executable, "-m", "vic"]


def _serve(log: Path) -> tuple[subprocess.Popen, str]:
    server = subprocess.Popen([*_vic_run(), "view", str(log), "--viewer", str(VIEWER),
                               "--port", "0", "--no-browser"], stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True)
    for line in server.stdout:
        if line.startswith("http://"):
            return server, line.strip()
    server.kill()
    pytest.fail(f"vic-run view printed no URL: {server.stderr.read()}")


def _panels(found: list[dict], titles: list[str]) -> dict[str, dict]:
    """Per panel title, the smallest mosaic tile whose text starts with it."""
    boxes = {}
    for title in titles:
        tiles = [t for t in found if t["text"].startswith(title)]
        assert tiles, f"no panel titled {title!r} in the viewer"
        boxes[title] = min(tiles, key=lambda t: t["width"] * t["height"])
    return boxes


def _region(image: np.ndarray, box: dict, top: int = 32) -> np.ndarray:
    """The tile's pixels below its title bar (CSS pixels are image pixels at 1x)."""
    x, y, w, h = (int(round(box[k])) for k in ("x", "y", "width", "height"))
    return image[y + top:y + h - 4, x + 4:x + w - 4]


def arm_pixels(region: np.ndarray) -> int:
    """Pixels of the arm's shaded colours: the URDF's greys, a little bluer than red and green
    (wam_grey 0.75 0.75 0.78, wam_dark 0.25 0.25 0.28), darker than the light background."""
    r, g, b = (region[..., k].astype(int) for k in range(3))
    return int(np.count_nonzero((r < 175) & (abs(r - g) < 8) & (b - r >= 6) & (b - r <= 28)))


def curve_pixels(region: np.ndarray) -> int:
    """Coloured pixels (the plot's series colours) outside the floating legend (the box of
    pure white pixels with its squares of the same colours)."""
    rgb = region.astype(int)
    coloured = rgb.max(axis=2) - rgb.min(axis=2) > 60
    white = np.all(rgb >= 250, axis=2)
    if white.any():
        ys, xs = np.nonzero(white)
        coloured[max(ys.min() - 4, 0):ys.max() + 5, max(xs.min() - 4, 0):xs.max() + 5] = False
    return int(np.count_nonzero(coloured))


def test_a_run_opens_in_the_viewer_with_the_arm_and_every_plot_drawn(log, tmp_path):
    # The thresholds against what they tell apart: this run gave about 33 000 arm pixels and
    # 413 to 1177 curve pixels a plot; the viewer without a data source (its dialog open over
    # the empty panels) 1259 and at most 180.
    if (reason := _missing()) is not None:
        if os.environ.get("VIC_REQUIRE_VIEWER_TEST") == "1":
            pytest.fail(reason)
        pytest.skip(reason)
    titles = [c["foxglovePanelTitle"] for c in web.log_layout(log)["configById"].values()]
    scene, plots = titles[0], titles[1:]
    server, url = _serve(log)
    driver = subprocess.Popen(["node", str(DRIVER / "drive.mjs"), url + SEEK,
                               shutil.which("chromium"), str(tmp_path / "profile")],
                              stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                              cwd=DRIVER)
    try:
        assert json.loads(driver.stdout.readline()) == {"loaded": True}
        deadline, shot, counts = time.monotonic() + 90, None, {}
        while time.monotonic() < deadline:
            time.sleep(5)
            shot = tmp_path / f"viewer-{len(counts)}.png"
            driver.stdin.write(f"shoot {shot}\n")
            driver.stdin.flush()
            report = json.loads(driver.stdout.readline())
            image = np.asarray(Image.open(shot).convert("RGB"))
            boxes = _panels(report["panels"], titles)
            counts = {"arm": arm_pixels(_region(image, boxes[scene])),
                      **{t: curve_pixels(_region(image, boxes[t])) for t in plots}}
            if counts["arm"] > 3000 and all(counts[t] > 250 for t in plots):
                break
        assert report["refused"] == [], "the viewer asked for something outside 127.0.0.1"
        assert counts["arm"] > 3000, f"no arm in the 3D panel ({counts['arm']} pixels): {shot}"
        for title in plots:
            assert counts[title] > 250, f"{title!r}: no curve drawn ({counts[title]}): {shot}"
        shutil.copyfile(shot, tmp_path / "viewer.png")  # the test's output: the screenshot
        if os.environ.get("VIC_UPDATE_FIGURES") == "1":
            shutil.copyfile(shot, FIGURE)
    finally:
        driver.communicate("quit\n", timeout=30)
        server.send_signal(signal.SIGINT)
        _, err = server.communicate(timeout=30)
    assert server.returncode == 130 and "stopped serving" in err
    port = int(url.split(":")[2].split("/")[0])
    with pytest.raises(OSError):  # nothing is left listening
        socket.create_connection(("127.0.0.1", port), timeout=1).close()


def _view(*args):
    return CliRunner().invoke(main, ["view", *map(str, args)])


def test_refusals_say_what_is_wrong_in_one_line(tmp_path, log):
    viewer = tmp_path / "viewer"
    viewer.mkdir()
    (viewer / "index.html").write_text("<html>/*LICHTBLICK_SUITE_DEFAULT_LAYOUT_PLACEHOLDER*/</html>")
    not_mcap = tmp_path / "notes.mcap"
    not_mcap.write_text("not a log")
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(log.read_bytes()[:100_000])
    busy = socket.socket()
    busy.bind(("127.0.0.1", 0))
    busy.listen()
    cases = [((tmp_path / "missing.mcap", "--viewer", viewer), "cannot read the log"),
             ((not_mcap, "--viewer", viewer), "not an MCAP file"),
             ((cut, "--viewer", viewer), "vic-run recover"),
             ((log, "--viewer", tmp_path), "no index.html"),
             ((log, "--viewer", viewer, "--port", busy.getsockname()[1]), "port")]
    try:
        for args, why in cases:
            result = _view(*args)
            lines = result.output.strip().splitlines()
            assert result.exit_code == 2 and len(lines) == 1 and why in lines[0], result.output
    finally:
        busy.close()


def test_without_a_viewer_it_writes_the_layout_and_says_how_to_open_the_log(log, monkeypatch):
    monkeypatch.delenv(web.ENVIRONMENT, raising=False)
    result = _view(log)
    written = log.with_suffix(".layout.json")
    assert result.exit_code == 0 and "Foxglove" in result.output and str(written) in result.output
    assert json.loads(written.read_text()) == web.log_layout(log)


def test_the_server_answers_ranges_and_serves_the_layout_in_index_html(tmp_path, log):
    viewer = tmp_path / "viewer"
    viewer.mkdir()
    (viewer / "index.html").write_bytes(b"<script>const l = " + web.PLACEHOLDER + b";</script>")
    layout = web.log_layout(log)
    server = web.Server(log, viewer, 0, layout)
    server.serve_in_thread()
    base = f"http://127.0.0.1:{server.port}"
    try:
        page = urllib.request.urlopen(f"{base}/").read()
        assert json.dumps(layout).encode() in page
        ask = urllib.request.Request(f"{base}/log/{log.name}", headers={"Range": "bytes=2-9"})
        with urllib.request.urlopen(ask) as answer:
            assert answer.status == 206 and answer.read() == log.read_bytes()[2:10]
            assert answer.headers["Content-Range"] == f"bytes 2-9/{log.stat().st_size}"
        ask = urllib.request.Request(f"{base}/log/{log.name}", headers={"Range": "bytes=-4"})
        assert urllib.request.urlopen(ask).read() == log.read_bytes()[-4:]
    finally:
        server.close()


def test_the_layout_frames_the_robot_and_names_only_its_panels():
    data = layout_for("Barrett WAM", WAM.base_link, WAM.reach)
    scene = data["configById"]["3D!scene"]
    assert scene["followTf"] == WAM.base_link and scene["layers"]["robot"]["topic"] == \
        "/robot_description" and scene["topics"]["/robot_description"]["visible"]
    assert scene["cameraState"]["distance"] == pytest.approx(1.9 * WAM.reach, abs=1e-3)
    paths = [p for c in data["configById"].values() for p in c.get("paths", [])]
    assert paths and all(p["timestampMethod"] == "receiveTime" for p in paths)
    from vic.logs.layout import panel_ids
    assert sorted(panel_ids(data)) == sorted(data["configById"])
