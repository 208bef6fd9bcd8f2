"""A logged run as a GIF (Pillow) or an H.264 MP4 (imageio-ffmpeg, which brings its own
ffmpeg binary): frame times, the encoders, the whole render."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw
from tqdm import tqdm

from vic import numbers, outputs
from vic.logs.reader import Run
from vic.render.camera import Camera, RenderError
from vic.render.frames import Renderer

FORMATS = (".gif", ".mp4")


def frame_times(start: float, stop: float, fps: float, speed: float = 1.0) -> np.ndarray:
    """Log times (s) of the frames from `start` to `stop`: `speed` seconds of the run per
    second of video, `fps` frames per second of video."""
    count = int(np.floor((stop - start) * fps / speed + 1e-9)) + 1
    return start + np.arange(count) * speed / fps


def _span(run: Run, start: float | None, stop: float | None) -> tuple[float, float]:
    """--from and --to, checked against the log's span (default: all of it)."""
    first, last = float(run.t[0]), float(run.t[-1])
    start = first if start is None else start
    stop = last if stop is None else stop
    if not first <= start < stop <= last + 1e-9:
        raise RenderError(f"{run.path}: --from {start} and --to {stop} must satisfy "
                          f"{first} <= from < to <= {last:.3f} s (the log's span)")
    return start, stop


def render(run: Run, out: str | Path, camera: Camera, fps: float = 30.0,
           start: float | None = None, stop: float | None = None, speed: float = 1.0,
           progress: bool | None = None) -> int:
    """Write the run's frames to `out` (.gif or .mp4); return the number of frames."""
    out = Path(out)
    if out.suffix.lower() not in FORMATS:
        raise RenderError(f"{out}: expected a .gif or .mp4 file name")
    if camera.width % 2 or camera.height % 2:
        raise RenderError(f"size {camera.width}x{camera.height}: width and height must be "
                          "even (H.264 and the GIF alike, for one rule)")
    span = _span(run, start, stop)
    count = (span[1] - span[0]) * fps / speed
    if count > numbers.MAX_FRAMES:
        raise RenderError(f"{out}: {count:.3g} frames ({span[1] - span[0]:.3f} s at --fps {fps:g} "
                          f"and --speed {speed:g}); a render has at most {numbers.MAX_FRAMES}: "
                          "raise --speed or narrow --from and --to")
    times = frame_times(*span, fps, speed)
    progress = sys.stderr.isatty() if progress is None else progress
    # a failure or a signal (vic.stop.Stopped) leaves no partial file behind
    with outputs.writing(out, [run.path], what="video") as partial, \
            Renderer(run, camera) as renderer:
        frames = (renderer.frame(t, trail_from=times[0])
                  for t in tqdm(times, desc=out.name, unit="frame", disable=not progress))
        if out.suffix.lower() == ".gif":
            _gif(frames, partial, fps)
        else:
            _mp4(frames, partial, fps, camera)
    return len(times)


def side_by_side(left: Run, right: Run, out: str | Path, camera: Camera, times: np.ndarray,
                 fps: float = 10.0, labels=("baseline", "candidate")) -> int:
    """A GIF of two runs at the same log times (s), `left` beside `right`, each labelled and
    drawn through the same camera; return the number of frames."""
    with outputs.writing(out, [left.path, right.path], what="clip") as partial, \
            Renderer(left, camera) as a, Renderer(right, camera) as b:
        frames = (_beside(a.frame(t, times[0]), b.frame(t, times[0]), labels) for t in times)
        _gif(frames, partial, fps)
    return len(times)


def _beside(left: Image.Image, right: Image.Image, labels) -> Image.Image:
    both = Image.new("RGB", (left.width + right.width, left.height), "white")
    both.paste(left, (0, 0))
    both.paste(right, (left.width, 0))
    draw = ImageDraw.Draw(both)
    for x, label in ((0, labels[0]), (left.width, labels[1])):
        draw.text((x + 8, left.height - 8), label, fill=(120, 0, 0), anchor="ld")
    draw.line([(left.width, 0), (left.width, left.height)], fill=(0, 0, 0), width=1)
    return both


def _gif(frames, out: Path, fps: float) -> None:
    palette = [frame.quantize(colors=128, dither=0) for frame in frames]
    palette[0].save(out, save_all=True, append_images=palette[1:], duration=1000 / fps,
                    loop=0, optimize=True)


def _mp4(frames, out: Path, fps: float, camera: Camera) -> None:
    import imageio_ffmpeg

    writer = imageio_ffmpeg.write_frames(str(out), (camera.width, camera.height), fps=fps,
                                         codec="libx264", pix_fmt_out="yuv420p", quality=7,
                                         macro_block_size=2, output_params=["-f", "mp4"],
                                         ffmpeg_log_level="fatal")
    writer.send(None)  # start ffmpeg
    try:
        for frame in frames:
            writer.send(np.asarray(frame).tobytes())
    finally:
        writer.close()
