"""One job runner for studies: jobs on local processes or a dask.distributed cluster, results in a store.

A job is a module-level function returning an xarray Dataset (an `ektdae.solve` or `ektdae.trace`,
or any study's own) with keyword arguments, and a stable key naming it. `run` computes the jobs not
already in the store and returns every job's Outcome. The store is a folder with one netCDF file per
finished job (`<key>.nc`) and one JSON record per failed job with its reason (`<key>.failed.json`),
each written atomically (temporary file, then renamed) by this process as soon as the job finishes:
an interrupted or killed run loses only the jobs in flight, and `resume` continues it. On resume the
store's files are read up front: a truncated or unreadable one is reported (a warning) and computed
again. A lock (`<store>/.lock`, fcntl.flock) keeps a second run off a store in use: it raises Busy.

Local workers exit when this process dies (also by SIGKILL): they watch their parent. Results travel
back to this process, which alone writes the store, so a Dask cluster needs no shared file system.

A study of one's own (ektdae.sweep and ektdae.paper are built the same way):

    import ektdae
    from ektdae.runs.runner import Job, run

    jobs = [Job(f"R{R:g}", ektdae.solve, {"R": R, "p": 2.0}, label=f"R = {R:g}") for R in (5, 6, 7)]
    outcomes = run(jobs, "study.parts", workers=2, resume=True)  # key -> Outcome(ok, ds, reason, ...)
"""

from __future__ import annotations

import contextlib
import errno
import json
import math
import os
import shutil
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import xarray as xr

from ..errors import Busy, one_line
from ..progress import bar, logger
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


# --- the worker side ------------------------------------------------------------------------------


def execute(job: Job) -> Outcome:
    """Run one job and catch its failure: SolveError (its reason), ValueError (invalid_input), any other error."""
    from ..errors import SolveError

    t0 = time.perf_counter()
    try:
        ds = job.func(**job.kwargs)
        out = Outcome(True, ds)
    except SolveError as exc:
        out = Outcome(False, reason=str(exc.reason), message=str(exc))
    except ValueError as exc:
        out = Outcome(False, reason="invalid_input", message=str(exc))
    except (KeyboardInterrupt, MemoryError):
        raise
    except Exception as exc:  # a bug or a numerical breakdown: record it, do not lose the other jobs
        out = Outcome(False, reason="error", message=f"{type(exc).__name__}: {exc}")
    out.wall_time_s = time.perf_counter() - t0
    return out


def _die_with_parent(parent: int) -> None:
    """In a worker: exit as soon as the parent process dies (even by SIGKILL), never linger on a pipe."""
    if sys.platform.startswith("linux"):
        with contextlib.suppress(Exception):
            import ctypes
            import signal

            PR_SET_PDEATHSIG = 1
            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)

    def watch() -> None:  # the portable fallback (and for a parent thread that exits before the process)
        while True:
            if os.getppid() != parent:
                os._exit(1)
            time.sleep(0.5)

    threading.Thread(target=watch, name="ektdae-parent-watch", daemon=True).start()
    if os.getppid() != parent:  # died before the watch started
        os._exit(1)


# --- the store ------------------------------------------------------------------------------------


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


# --- running --------------------------------------------------------------------------------------


def run(
    jobs: Sequence[Job],
    store: str | os.PathLike,
    *,
    workers: int | None = None,
    scheduler: Any = None,
    resume: bool = False,
    retry_failed: bool = False,
    progress: bool = True,
    desc: str = "jobs",
    describe: Callable[[Job, Outcome], str] | None = None,
) -> dict[str, Outcome]:
    """Compute the jobs not already in the store and return every job's Outcome by key.

    workers: local processes (default os.cpu_count(); 1 runs inline in this process). scheduler: a
    dask.distributed Client or scheduler address, instead of local processes. Without resume the store
    must be new or empty; with resume its results are reused (failures too, unless retry_failed) after
    being read back. progress: a bar on a terminal. describe(job, outcome): the log line of a finished job.
    On an interrupt the workers are stopped, the finished jobs stay in the store, and it is re-raised.
    """
    if workers is None:
        workers = os.cpu_count() or 1
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers = {workers!r} must be a positive integer")
    st = Store(store)
    new = not st.path.exists()
    st.create()
    try:
        return _run_in(st, jobs, workers, scheduler, resume, retry_failed, progress, desc, describe)
    except BaseException:
        if new and st.is_empty():  # nothing finished (e.g. an unreachable scheduler): leave no store behind
            shutil.rmtree(st.path, ignore_errors=True)
        raise


def _run_in(st: Store, jobs, workers, scheduler, resume, retry_failed, progress, desc, describe) -> dict[str, Outcome]:
    with st.locked():
        for f in st.remove_stale():
            log.info("removed %s, left by an interrupted write", f)
        if not resume and not st.is_empty():
            raise ValueError(
                f"store {st.path} already holds results of an earlier run: resume it (--resume / resume=True) "
                "or remove the directory"
            )
        unique = list({j.key: j for j in jobs}.values())
        results = st.verify(unique, retry_failed) if resume else {}
        todo = [j for j in unique if j.key not in results]
        n_ok = sum(o.ok for o in results.values())
        if results:
            log.info("%s: reusing %d finished and %d failed from %s", desc, n_ok, len(results) - n_ok, st.path)
        where = (
            f"the Dask scheduler {scheduler_name(scheduler)}"
            if scheduler is not None
            else f"{min(workers, max(len(todo), 1))} local process(es)"
        )
        log.info("%s: %d of %d to compute on %s", desc, len(todo), len(unique), where)
        describe = describe or _describe
        t0 = time.perf_counter()
        with bar(len(todo), desc=desc, unit="job", enabled=progress) as pb:
            n_failed = 0

            def on_done(job: Job, out: Outcome) -> None:
                nonlocal n_failed
                st.write(job, out)  # on disk before anything else
                results[job.key] = out
                n_failed += not out.ok
                pb.update(1)
                pb.set_postfix_str(f"{n_failed} failed" if n_failed else "", refresh=False)
                log.info(
                    "[%d/%d] %s: %s (%.1f s; %.0f s elapsed)",
                    pb.n,
                    len(todo),
                    job.label or job.key,
                    describe(job, out),
                    out.wall_time_s,
                    time.perf_counter() - t0,
                )

            if todo:
                if scheduler is not None:
                    _run_dask(todo, scheduler, on_done)
                elif workers == 1 or len(todo) == 1:
                    for job in todo:
                        on_done(job, execute(job))
                else:
                    _run_pool(todo, min(workers, len(todo)), on_done)
        log.info("%s: done, %d computed, %d failed, %.1f s", desc, len(todo), n_failed, time.perf_counter() - t0)
    return {j.key: results[j.key] for j in unique}


def _describe(job: Job, out: Outcome) -> str:
    if not out.ok:
        return f"FAILED ({out.reason}: {one_line(Exception(out.message), MESSAGE_CHARS)})"
    ds = out.ds
    if ds is not None and "Q_max" in ds and "point" in ds.dims:
        return f"{ds.sizes['point']} points, Q_max = {float(ds['Q_max']):.6g}"
    if ds is not None and "Q" in ds and ds["Q"].ndim == 0:
        return f"Q = {float(ds['Q']):.6g}, p = {float(ds['p']):.6g}"
    return "done"


@contextlib.contextmanager
def _main_not_rerun(todo: list[Job]) -> Iterator[None]:
    """While the workers start: a spawned worker does not re-run the user's script.

    A spawned process imports the parent's __main__ (by path, or by module name under `python -m`) to
    find what the jobs refer to; a script that calls `ektdae.sweep` at top level, without an
    `if __name__ == "__main__":` guard, then runs the sweep again in every worker, which dies trying to
    start its own (BrokenProcessPool). The jobs' functions live in importable modules (Job's rule), so
    unless one of them is defined in __main__ the workers need nothing from it: __main__'s path and
    spec are hidden from multiprocessing while the pool runs, and restored after.
    """
    main = sys.modules.get("__main__")
    if main is None or any(getattr(j.func, "__module__", None) == "__main__" for j in todo):
        yield
        return
    saved = {k: main.__dict__[k] for k in ("__file__", "__spec__") if k in main.__dict__}
    main.__dict__.pop("__file__", None)
    main.__dict__["__spec__"] = None
    try:
        yield
    finally:
        main.__dict__.pop("__spec__", None)
        main.__dict__.update(saved)


def _run_pool(todo: list[Job], workers: int, on_done: Callable[[Job, Outcome], None]) -> None:
    with _main_not_rerun(todo):
        _run_pool_of(todo, workers, on_done)


def _run_pool_of(todo: list[Job], workers: int, on_done: Callable[[Job, Outcome], None]) -> None:
    import multiprocessing

    # spawn: a clean interpreter per worker (no forked locks or threads); workers die with this process
    ex = ProcessPoolExecutor(
        max_workers=workers,
        mp_context=multiprocessing.get_context("spawn"),
        initializer=_die_with_parent,
        initargs=(os.getpid(),),
    )
    try:
        pending = {ex.submit(execute, job): job for job in todo}
        while pending:
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for fut in done:
                on_done(pending.pop(fut), fut.result())
    except BaseException:
        # stop the running jobs too (their results would be lost anyway); shutdown() forgets the
        # processes, so take them first
        procs = list((getattr(ex, "_processes", None) or {}).values())
        for proc in procs:
            if proc.is_alive():
                proc.terminate()
        ex.shutdown(wait=False, cancel_futures=True)
        for proc in procs:
            proc.join(timeout=10)
        raise
    ex.shutdown(wait=True)


def scheduler_name(scheduler: Any) -> str:
    """A Dask scheduler's address (or what was given)."""
    if isinstance(scheduler, str):
        return scheduler
    try:
        return str(scheduler.scheduler.address)
    except AttributeError:
        return repr(scheduler)


def _run_dask(todo: list[Job], scheduler: Any, on_done: Callable[[Job, Outcome], None]) -> None:
    try:
        from dask.distributed import Client, as_completed
    except ImportError as exc:  # pragma: no cover - depends on the installed extras
        raise ValueError("a Dask scheduler needs dask.distributed: pip install 'ektdae[dask]'") from exc
    own = not isinstance(scheduler, Client)
    client = Client(scheduler) if own else scheduler
    futures = []
    try:
        by_key = {}
        for job in todo:
            fut = client.submit(execute, job, key=f"ektdae-{job.key}", pure=False)
            by_key[fut.key] = job
            futures.append(fut)
        for fut in as_completed(futures):
            on_done(by_key[fut.key], fut.result())
    except BaseException:
        client.cancel(futures)
        raise
    finally:
        if own:
            client.close()
