"""The one way vic writes a file a user named (docs/errors.md, "Outputs").

- An output is written to a partial file beside it and renamed over it when complete: a
  failed or stopped write leaves the old file (or none) and no partial file.
- An output that is a symlink writes its target; the link stays.
- An output that is a device or a FIFO is written through (the bytes are copied into it;
  nothing is renamed); a folder, a socket or anything else that is no regular file is
  refused (InputError, exit 2), never replaced.
- An output that is the same file as one of the command's inputs (same device and inode:
  also through hard links, symlinks and `dir/../`) is refused.
- A write that fails (a full disk, a file-size limit, no permission) is an OutputError
  (exit 1) naming the file.
"""

from __future__ import annotations

import contextlib
import errno
import os
import shutil
import stat
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path

from vic.errors import InputError, RunError


class OutputError(RunError):
    """An output that could not be written (exit 1)."""


def _same(a: os.stat_result, b: os.stat_result) -> bool:
    return (a.st_dev, a.st_ino) == (b.st_dev, b.st_ino)


def check(path: str | Path, inputs: Iterable[str | Path] = (), *, what: str = "output",
          stream: bool = False) -> Path:
    """The file to write for output `path` (a symlink's target), refused (InputError) if it
    is a folder, a socket or the like, or the same file as one of `inputs` (files, or
    folders whose files are inputs). `stream`: the output is written as it goes (a run's
    log), so it must be a regular file or a new one."""
    target = Path(os.path.realpath(path))
    try:
        info = target.stat()
    except FileNotFoundError:
        return target
    except OSError as exc:  # a file on the way where a folder should be, no permission
        raise OutputError(f"{path}: cannot write the {what}: {exc.strerror}") from None
    mode = info.st_mode
    if stat.S_ISDIR(mode):
        raise InputError(f"{path}: is a folder; the {what} must be a file name")
    if not stat.S_ISREG(mode) and (stream or not (
            stat.S_ISCHR(mode) or stat.S_ISBLK(mode) or stat.S_ISFIFO(mode))):
        kind = "a socket" if stat.S_ISSOCK(mode) else "not a regular file"
        raise InputError(f"{path}: is {kind}; the {what} must be a regular file"
                         + ("" if stream else ", a device or a FIFO"))
    for given in inputs:
        for source in _files(Path(given)):
            with contextlib.suppress(OSError):
                if _same(info, source.stat()):
                    same = "" if str(source) == str(path) else f" ({source})"
                    raise InputError(f"{path}: is an input of this command{same}; write the "
                                     f"{what} to another file")
    return target


def _files(path: Path) -> list[Path]:
    if path.is_dir():
        return [p for p in path.iterdir() if p.is_file()]
    return [path]


@contextlib.contextmanager
def writing(path: str | Path, inputs: Iterable[str | Path] = (), *,
            what: str = "output") -> Iterator[Path]:
    """Yield a partial file's path to write `path`'s bytes to (named with `path`'s suffix,
    for writers that choose the format by it); it becomes `path` when the block ends
    without an error. Checked first as check() does."""
    target = check(path, inputs, what=what)
    regular = not target.exists() or target.is_file()
    try:
        if regular:
            target.parent.mkdir(parents=True, exist_ok=True)
            partial = target.with_name(f".{target.name}.{os.getpid()}.partial{target.suffix}")
        else:  # a device or a FIFO: the bytes are copied into it once complete
            handle, name = tempfile.mkstemp(suffix=f".partial{target.suffix}")
            os.close(handle)
            partial = Path(name)
    except OSError as exc:
        raise OutputError(f"{path}: cannot write: {exc.strerror}") from None
    try:
        yield partial
        if regular:
            os.replace(partial, target)
        else:
            with open(partial, "rb") as source, _open_through(target) as sink:
                shutil.copyfileobj(source, sink)
    except OSError as exc:
        raise OutputError(f"{path}: cannot write: {exc.strerror or exc}") from None
    finally:
        partial.unlink(missing_ok=True)


def _open_through(target: Path):
    """A device or a FIFO opened for writing; a FIFO that no process reads is an
    OutputError, not a wait without end."""
    try:
        fd = os.open(target, os.O_WRONLY | os.O_NONBLOCK)
    except OSError as exc:
        if exc.errno == errno.ENXIO:
            raise OutputError(f"{target}: a FIFO that no process reads") from None
        raise
    os.set_blocking(fd, True)
    return os.fdopen(fd, "wb")


def folder(path: str | Path, *, what: str = "output folder") -> Path:
    """A folder to write files into, made if missing; InputError if it is a file,
    OutputError if it cannot be made."""
    folder_path = Path(path)
    if folder_path.exists() and not folder_path.is_dir():
        raise InputError(f"{path}: is a file; the {what} must be a folder")
    try:
        folder_path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"{path}: cannot make the {what}: {exc.strerror}") from None
    return folder_path
