"""Serve a run's log to a web viewer (Lichtblick's static build, or any folder laid out as one)
from 127.0.0.1, with vic's layout as the viewer's default layout (docs/log.md).

The viewer reads a remote log by HTTP Range requests, so every file is served with
`Accept-Ranges: bytes` and answers a range with 206 Partial Content. The viewer's own
index.html is served with vic's layout in place of its default-layout placeholder (the
folder is not changed): a browser profile without a saved layout opens on it.
"""

from __future__ import annotations

import json
import mimetypes
import os
import re
import sys
import tempfile
import threading
from functools import partial
from http import HTTPStatus
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from urllib.parse import quote, unquote, urlsplit

from vic.errors import InputError
from vic.logs import layout as vic_layout

ENVIRONMENT = "VIC_VIEWER"  # the viewer folder, when --viewer is not given
PLACEHOLDER = b"/*LICHTBLICK_SUITE_DEFAULT_LAYOUT_PLACEHOLDER*/"
HOST = "127.0.0.1"
LOG_PATH = "/log/"  # the log is served under this path, by its own file name
RANGE = re.compile(r"bytes=(\d*)-(\d*)$")
mimetypes.add_type("application/wasm", ".wasm")
mimetypes.add_type("text/javascript", ".js")


def viewer_folder(given: str | None) -> Path | None:
    """The viewer folder: `given`, or $VIC_VIEWER, or None. InputError if it has no
    index.html."""
    where = given or os.environ.get(ENVIRONMENT) or None
    if where is None:
        return None
    folder = Path(where)
    if not (folder / "index.html").is_file():
        how = "--viewer" if given else f"${ENVIRONMENT}"
        raise InputError(f"{folder}: no index.html there ({how} must be a web viewer's folder, "
                         "e.g. Lichtblick's static build)")
    return folder


def check_log(path: Path) -> None:
    """InputError unless `path` is a readable, finished MCAP file (a viewer reads a remote
    file through its index, which an unfinished one lacks)."""
    from vic.logs.recover import state

    try:
        kind = state(path)
    except IsADirectoryError:
        raise InputError(f"{path}: a folder, not a log") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot read the log: {exc.strerror}") from None
    if kind == "not mcap":
        raise InputError(f"{path}: not an MCAP file (a vic log starts with the MCAP magic)")
    if kind == "unfinished":
        raise InputError(f"{path}: an unfinished log (its run was killed, or a write failed): "
                         f"`vic-run recover {path} -o FIXED.mcap` finishes it")


def log_layout(path: Path) -> dict:
    """vic's layout for the robot the log at `path` was made with (its metadata and URDF); the
    WAM's when the log does not say (a log of another tool)."""
    from mcap.reader import make_reader

    from vic.model.robots import SHIPPED, WAM, reach_of
    from vic.model.urdf import read_chain

    try:
        with path.open("rb") as f:
            reader = make_reader(f)
            meta = next((m.metadata for m in reader.iter_metadata() if m.name == "vic"), {})
            robot = json.loads(meta.get("robot", "{}"))
            urdf = next((a.data for a in reader.iter_attachments()), None)
    except Exception:  # noqa: BLE001 - an unfinished or foreign log: the WAM's layout
        robot, urdf = {}, None
    if not robot or urdf is None:
        return vic_layout.layout(WAM)
    with tempfile.TemporaryDirectory() as tmp:
        file = Path(tmp) / "robot.urdf"
        file.write_bytes(urdf)
        try:
            reach = reach_of(read_chain(file, robot["tool_link"], robot["base_link"]))
        except Exception:  # noqa: BLE001 - a URDF vic cannot read: the WAM's reach
            reach = WAM.reach
    shipped = SHIPPED.get(robot.get("name"))
    title = shipped.title if shipped is not None else robot.get("name", "robot")
    return vic_layout.layout_for(title, robot["base_link"], reach)


def write_layout(path: Path, layout: dict) -> None:
    from vic import outputs

    with outputs.writing(path, what="layout") as partial:
        partial.write_text(json.dumps(layout, indent=2) + "\n")


def display_available() -> bool:
    """Whether a browser can be shown: a desktop session (Linux: $DISPLAY or $WAYLAND_DISPLAY)."""
    if sys.platform.startswith("linux"):
        return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    return True


class _Handler(SimpleHTTPRequestHandler):
    """Files of the viewer folder, the log under LOG_PATH, index.html with the layout; ranges."""

    def __init__(self, *args, log: Path, index: bytes, **kwargs):
        self._log, self._index = log, index
        super().__init__(*args, **kwargs)

    def log_message(self, format, *args):  # noqa: A002 - quiet: the terminal shows the URL
        pass

    def do_GET(self):  # noqa: N802
        self._send(body=True)

    def do_HEAD(self):  # noqa: N802
        self._send(body=False)

    def _target(self) -> tuple[Path | None, bytes | None]:
        path = unquote(urlsplit(self.path).path)
        if path in ("/", "/index.html"):
            return None, self._index
        if path == LOG_PATH + self._log.name:
            return self._log, None
        file = Path(self.translate_path(path))
        return (file, None) if file.is_file() else (None, None)

    def _send(self, body: bool) -> None:
        file, data = self._target()
        if file is None and data is None:
            self.send_error(HTTPStatus.NOT_FOUND)
            return
        size = len(data) if data is not None else file.stat().st_size
        start, stop, status = 0, size, HTTPStatus.OK
        match = RANGE.match(self.headers.get("Range", "").strip())
        if match and (match[1] or match[2]):
            if match[1]:
                start, stop = int(match[1]), min(size, int(match[2]) + 1) if match[2] else size
            else:
                start = max(0, size - int(match[2]))
            if start >= stop:
                self.send_response(HTTPStatus.REQUESTED_RANGE_NOT_SATISFIABLE)
                self.send_header("Content-Range", f"bytes */{size}")
                self.end_headers()
                return
            status = HTTPStatus.PARTIAL_CONTENT
        self.send_response(status)
        kind = "text/html" if data is not None else (mimetypes.guess_type(file.name)[0]
                                                     or "application/octet-stream")
        self.send_header("Content-Type", kind)
        self.send_header("Accept-Ranges", "bytes")
        self.send_header("Content-Length", str(stop - start))
        if status == HTTPStatus.PARTIAL_CONTENT:
            self.send_header("Content-Range", f"bytes {start}-{stop - 1}/{size}")
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        if not body:
            return
        if data is not None:
            self.wfile.write(data[start:stop])
            return
        with file.open("rb") as f:
            f.seek(start)
            left = stop - start
            while left > 0:
                chunk = f.read(min(left, 1 << 20))
                if not chunk:
                    break
                self.wfile.write(chunk)
                left -= len(chunk)


class Server:
    """The viewer and the log served from 127.0.0.1:`port` (0: any free port)."""

    def __init__(self, log: Path, viewer: Path, port: int, layout: dict):
        index = (viewer / "index.html").read_bytes()
        self.layout_placed = PLACEHOLDER in index
        index = index.replace(PLACEHOLDER, json.dumps(layout).encode())
        handler = partial(_Handler, directory=str(viewer), log=log, index=index)
        try:
            self._http = ThreadingHTTPServer((HOST, port), handler)
        except OSError as exc:
            raise InputError(f"port {port} on {HOST}: {exc.strerror or exc} (give another "
                             "with --port, or --port 0 for any free one)") from None
        self._http.daemon_threads = True
        self.port = self._http.server_address[1]
        log_url = f"http://{HOST}:{self.port}{LOG_PATH}{quote(log.name)}"
        self.url = f"http://{HOST}:{self.port}/?ds=remote-file&ds.url={quote(log_url, safe='')}"

    def serve(self) -> None:
        """Serve until interrupted (Ctrl-C); the socket is closed however it ends."""
        try:
            self._http.serve_forever(poll_interval=0.2)
        finally:
            self._http.server_close()

    def serve_in_thread(self) -> threading.Thread:
        """Serve from a thread (for tests); close() ends it."""
        thread = threading.Thread(target=self._http.serve_forever, daemon=True)
        thread.start()
        return thread

    def close(self) -> None:
        self._http.shutdown()
        self._http.server_close()
