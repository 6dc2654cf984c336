"""Jobs and their store: a job (key, function, arguments, fingerprint), its outcome, the folder of finished
results and failure records that a run reuses, and the lock that keeps two processes off one store."""

from __future__ import annotations

import contextlib
import errno
import json
import math
import os
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import xarray as xr

from ..errors import Busy, one_line
from ..progress import logger
from ..results.dataset import open_dataset
from ..results.files import write_netcdf, write_text

log = logger(__name__)

STORE_VERSION = 1


LOCK_NAME = ".lock"


#: Times a lock file that its holder removed meanwhile is opened again
LOCK_ATTEMPTS = 5


@dataclass(frozen=True)
class Job:
    """One unit of work: func(**kwargs) -> xr.Dataset, stored under key.

    func must be importable at module level (it is pickled to the workers) and kwargs picklable.
    label is what progress and logs show; record is JSON-able and written with a failure. fingerprint: the
    attrs a stored result (or the record of a failure) must hold, equal as text, to be reused on resume, e.g.
    ``{"model_hash": params.kernels.model_hash}``: a result computed before a change of the model is stale and
    computed again, not passed off as the current model's.
    """

    key: str
    func: Callable[..., xr.Dataset]
    kwargs: dict[str, Any] = field(default_factory=dict)
    label: str = ""
    record: dict[str, Any] = field(default_factory=dict)
    fingerprint: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not self.key or "/" in self.key or self.key.startswith("."):
            raise ValueError(f"job key {self.key!r} must be a non-empty file name not starting with '.'")


@dataclass
class Outcome:
    """What became of a job: its Dataset, or the reason it failed (a SolveError reason or an error code)."""

    ok: bool
    ds: xr.Dataset | None = None
    reason: str = ""
    message: str = ""
    wall_time_s: float = math.nan
    reused: bool = False
    stored: dict[str, Any] = field(default_factory=dict)  # a reused failure's record as read back


class Store:
    """A folder of per-job results: `<key>.nc` when the job finished, `<key>.failed.json` when it failed."""

    def __init__(self, path: str | os.PathLike):
        self.path = Path(path)
        self._lock_fh: Any = None

    def nc(self, key: str) -> Path:
        return self.path / f"{key}.nc"

    def failed(self, key: str) -> Path:
        return self.path / f"{key}.failed.json"

    def create(self) -> None:
        if self.path.exists() and not self.path.is_dir():
            raise ValueError(f"store {self.path} exists and is not a directory")
        self.path.mkdir(parents=True, exist_ok=True)

    def remove_stale(self) -> list[Path]:
        """Remove the temporary files a killed run left (under the lock, no other process is writing)."""
        stale = [f for f in self.path.glob(".*.tmp") if f.is_file()]
        for f in stale:
            with contextlib.suppress(FileNotFoundError):
                f.unlink()
        return stale

    def is_empty(self) -> bool:
        """No result in it (the lock file and temporary files aside)."""
        return not any(not f.name.startswith(".") for f in self.path.iterdir())

    @contextlib.contextmanager
    def locked(self) -> Iterator[Store]:
        with lock(self.path / LOCK_NAME, f"store {self.path}"):
            yield self

    def status(self, key: str, retry_failed: bool = False) -> str | None:
        """ "ok", "failed" or None (still to compute)."""
        if self.nc(key).exists():
            return "ok"
        if self.failed(key).exists() and not retry_failed:
            return "failed"
        return None

    def write(self, job: Job, out: Outcome) -> None:
        """The outcome on disk (atomically); a success replaces an earlier failure of the same job."""
        if out.ok:
            assert out.ds is not None
            write_netcdf(out.ds, self.nc(job.key))
            with contextlib.suppress(FileNotFoundError):
                self.failed(job.key).unlink()
        else:
            rec = {
                "store_version": STORE_VERSION,
                "key": job.key,
                "label": job.label,
                **job.record,
                **job.fingerprint,
                "reason": out.reason,
                "message": out.message,
                "wall_time_s": out.wall_time_s,
            }
            write_text(self.failed(job.key), json.dumps(rec, indent=1, default=str))

    def load(self, key: str) -> Outcome:
        """The stored outcome of a job (ValueError if its file is unreadable)."""
        if self.nc(key).exists():
            return Outcome(True, open_dataset(self.nc(key)), reused=True)
        try:
            rec = json.loads(self.failed(key).read_text())
            return Outcome(
                False,
                reason=str(rec["reason"]),
                message=str(rec["message"]),
                wall_time_s=float(rec.get("wall_time_s", math.nan)),
                reused=True,
                stored=rec,
            )
        except (json.JSONDecodeError, KeyError, TypeError) as exc:
            raise ValueError(f"{self.failed(key)} is not a readable failure record ({exc})") from exc

    def fresh(self, job: Job) -> tuple[Outcome | None, str]:
        """The stored result of a job if it is readable and holds the job's fingerprint, else (None, why not).
        Read only: unlike `verify`, nothing is removed (a figure drawn from stored results only)."""
        if not self.nc(job.key).exists():
            return None, "failed" if self.failed(job.key).exists() else "not computed"
        try:
            out = self.load(job.key)
        except (ValueError, OSError) as exc:
            return None, f"unreadable ({one_line(exc, MESSAGE_CHARS)})"
        stale = _stale(job, out)
        return (None, f"computed with {stale}") if stale else (out, "")

    def verify(self, jobs: Sequence[Job], retry_failed: bool = False) -> dict[str, Outcome]:
        """Read every stored result of the jobs up front; an unreadable file is removed (with a warning), and
        so is a stale one (its attrs or failure record do not hold the job's fingerprint; logged).

        Returns the readable outcomes; the jobs whose file was unreadable or stale are then computed again.
        """
        found: dict[str, Outcome] = {}
        for job in {j.key: j for j in jobs}.values():
            st = self.status(job.key, retry_failed)
            if st is None:
                continue
            bad = self.nc(job.key) if st == "ok" else self.failed(job.key)
            try:
                out = self.load(job.key)
            except (ValueError, OSError) as exc:
                log.warning("%s is truncated or unreadable (%s); computing it again", bad, one_line(exc, MESSAGE_CHARS))
                out = None
            if out is not None and (stale := _stale(job, out)):
                log.info("%s was computed with %s; computing it again", bad, stale)
                out = None
            if out is None:
                with contextlib.suppress(FileNotFoundError):
                    bad.unlink()
                continue
            found[job.key] = out
        return found


def _stale(job: Job, out: Outcome) -> str:
    """What of the job's fingerprint a stored outcome does not hold ("" if it holds all of it)."""
    have = out.ds.attrs if out.ok else out.stored
    wrong = [f"{k} {have.get(k)!r} (now {v!r})" for k, v in job.fingerprint.items() if str(have.get(k)) != str(v)]
    return ", ".join(wrong)


#: The longest message a log line or a failure record of a job keeps.
MESSAGE_CHARS = 300


@contextlib.contextmanager
def lock(path: str | os.PathLike, what: str, *, remove: bool = False) -> Iterator[None]:
    """Hold an exclusive lock on the file path (fcntl.flock) while the block runs; Busy if another process has it.

    The lock goes with the process: a killed run leaves no stale lock. remove: delete the lock file when the
    block ends (while still holding it; a process that opened the file before then finds on locking that
    it is no longer the one at path, and takes the new one). On platforms without fcntl, no lock.
    """
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX
        yield
        return
    path = Path(path)
    for _ in range(LOCK_ATTEMPTS):
        fh = open(path, "a+")  # noqa: SIM115 - held for the duration of the block
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            fh.seek(0)
            holder = fh.read().strip() or "?"
            fh.close()
            if exc.errno not in (errno.EAGAIN, errno.EACCES, errno.EWOULDBLOCK):
                raise
            raise Busy(f"{what} is busy: another ektdae process (pid {holder}) is using it") from None
        try:
            same = os.fstat(fh.fileno()).st_ino == os.stat(path).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        fh.close()  # removed (or replaced) by its last holder since we opened it: lock the one at path
    else:  # pragma: no cover - a lock file replaced LOCK_ATTEMPTS times in a row
        raise Busy(f"{what} is busy: its lock file keeps changing")
    try:
        fh.seek(0)
        fh.truncate()
        fh.write(str(os.getpid()))
        fh.flush()
        yield
    finally:
        if remove:
            with contextlib.suppress(FileNotFoundError):
                path.unlink()
        fh.close()
