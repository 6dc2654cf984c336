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
import os
import shutil
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Any

from ..errors import one_line
from ..progress import bar, logger
from .store import MESSAGE_CHARS, Job, Outcome, Store

log = logger(__name__)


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
