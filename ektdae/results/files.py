"""Writes that never destroy: a regular file (or a new one) replaced atomically, a symlink followed, anything
else refused; Ctrl-C deferred until a netCDF file is complete. Every ektdae output goes through here.

Every file is written to a temporary file in its folder and renamed into place (`atomic_output`), so that an
interrupted write never leaves a truncated file under the final name.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import signal
import stat
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import xarray as xr

#: The longest file name most file systems take (bytes); a temporary name is kept within it.
NAME_MAX = 255


def _tmp_name(path: Path) -> Path:
    name = f".{path.name}.{os.getpid()}.tmp"
    if len(os.fsencode(name)) > NAME_MAX:  # a long target name: a short temporary one in the same folder
        digest = hashlib.sha1(os.fsencode(path.name)).hexdigest()[:16]
        name = f".ektdae-{digest}.{os.getpid()}.tmp"
    return path.with_name(name)


def _kind_of(path: Path) -> str:
    mode = path.stat().st_mode
    for test, kind in (
        (stat.S_ISDIR, "folder"),
        (stat.S_ISCHR, "character device"),
        (stat.S_ISBLK, "block device"),
        (stat.S_ISFIFO, "named pipe"),
        (stat.S_ISSOCK, "socket"),
    ):
        if test(mode):
            return kind
    return "special file"


def output_path(path: str | os.PathLike) -> Path:
    """Where a write to path goes, never destroying what path is: path itself if it is new or a regular
    file; the final target of a symlink (the link stays, its target is replaced); anything else (a folder,
    a device, a named pipe) is refused with OSError, one line, before any work."""
    given = Path(path)
    target = Path(os.path.realpath(given)) if given.is_symlink() else given
    if target.is_symlink():  # realpath stops where links loop
        raise OSError(f"cannot write {given}: it is a symbolic link that loops")
    if target.exists() and not target.is_file():
        kind = _kind_of(target)
        err = IsADirectoryError if kind == "folder" else OSError
        via = f" (the target of the link {given})" if target != given else ""
        raise err(f"cannot write {target}{via}: it is a {kind}, not a regular file")
    return target


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path beside `path`; when the block succeeds it is renamed to `path`.

    If the block raises (a full disk, a file size limit, an interrupt), the temporary file is removed
    and `path` is left as it was: the old file intact, or no file at all. A symlink is followed (its
    target is replaced); a path that is neither new nor a regular file is refused (`output_path`).
    """
    path = output_path(path)
    tmp = _tmp_name(path)
    try:
        yield tmp
        with open(tmp, "rb+") as fh:  # on disk before the rename makes it visible
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()


@contextlib.contextmanager
def interrupts_deferred() -> Iterator[None]:
    """Ctrl-C (SIGINT) during the block takes effect when it ends, not inside it.

    A KeyboardInterrupt raised inside xarray's netCDF write left its file lock held, and the write's own
    cleanup then waited for that lock forever (an interrupted `ektdae sweep` hung while saving a point).
    In the main thread only (signal handlers can be set nowhere else); elsewhere the block runs as is.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: caught.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if caught:
        if callable(previous):
            previous(signal.SIGINT, None)  # Python's default handler raises KeyboardInterrupt here
        elif previous == signal.SIG_DFL:
            raise KeyboardInterrupt


def write_netcdf(ds: xr.Dataset, path: str | os.PathLike) -> Path:
    """Write a result to netCDF atomically (temporary file in the same folder, then renamed).

    A failed write (full disk, file size limit: the netCDF library's RuntimeError) raises OSError and
    leaves path as it was. Ctrl-C during the write is acted on once the file is complete.
    """
    path = output_path(path)
    try:
        # netCDF4 has no native complex type: complex variables (a stability result at complex k) as the
        # netCDF4 library's compound type (auto_complex), which `ektdae.open_dataset` reads back
        complex_ = any(v.dtype.kind == "c" for v in ds.variables.values())
        with interrupts_deferred(), atomic_output(path) as tmp:
            ds.to_netcdf(tmp, **({"auto_complex": True} if complex_ else {}))
    except (OSError, RuntimeError) as exc:
        state = "the old file is unchanged" if path.exists() else "nothing was written"
        raise OSError(f"cannot write {path}: {' '.join(str(exc).split())} ({state})") from exc
    return path


def write_text(path: str | os.PathLike, text: str) -> Path:
    """Write a text file atomically."""
    path = Path(path)
    with atomic_output(path) as tmp:
        tmp.write_text(text)
    return path


def check_writable(path: str | os.PathLike) -> Path:
    """Raise OSError (with a one-line message) unless a file can be written at path; before any work.

    The folder must exist and take a new file; path must be new, a regular file or a symlink to one
    (`output_path`). Nothing is left behind. Returns where the write will go (a symlink's target).
    """
    target = output_path(path)
    folder = target.parent if str(target.parent) else Path(".")
    if not folder.is_dir():
        raise FileNotFoundError(f"cannot write {path}: no such folder {folder}")
    probe = _tmp_name(target)
    try:
        probe.open("x").close()
    except OSError as exc:
        raise type(exc)(f"cannot write {path}: {exc.strerror or exc}") from None
    probe.unlink()
    return target
