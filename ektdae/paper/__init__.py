"""The reproduction of the paper's EKT figures (2-15) and REPORT.md: a study built on ektdae's public API.

`run_figures(out)` computes the solves and traces the figures need (`figures.FIGURES`) with
`ektdae.runs.runner` into `<out>/data/` (one netCDF per run, reused on the next invocation; failures are
recorded with their reason and tried again), draws the figures (`<out>/figNN.png`) and writes
`<out>/REPORT.md` (`report`). `ektdae figures` and `make run` call it.
"""

from __future__ import annotations

import time
from pathlib import Path

from ..progress import logger
from ..results.files import check_writable
from ..runs.runner import run as run_jobs
from ..runs.store import Job
from ..views.plotting import pyplot, save_figure
from .absolute_figures import ABSOLUTE_FIGURES
from .absolute_figures import compute_all as compute_absolute
from .figures import FIGURES, MAIN_JOB, Figure, Results, RunFailed, png_name
from .regime import REGIME_FIGURES, compute_map, load_into
from .report import write_report
from .runs import Run, compute
from .stability_figures import STABILITY_FIGURES
from .stability_figures import compute_all as compute_stability
from .validation import run_validation

FIGURES.update(STABILITY_FIGURES)  # issue 17: linear stability (ektdae/paper/stability_figures.py)
FIGURES.update(ABSOLUTE_FIGURES)  # issue 27: absolute or convective instability (paper/absolute_figures.py)
FIGURES.update(REGIME_FIGURES)  # issue 27: the regime map, from stored results (paper/regime.py)

log = logger(__name__)


def run_figures(
    out: str | Path,
    only: list[str] | None = None,
    quick: bool = False,
    jobs: int | None = None,
    progress: bool = True,
    regime: bool = False,
    scheduler=None,
) -> dict[str, object]:
    """Compute and draw the figures (all, or `only`), write their data and REPORT.md into out/.

    quick: coarser traces (for tests and previews). jobs: local processes (default: the core count).
    regime: also compute the regime map's missing or stale results (`make regime`; else it is drawn from the
    stored ones only), on local processes or the dask.distributed scheduler given.
    Returns the matplotlib Figure of every figure drawn, by number; a figure whose runs failed is not
    drawn (its failures are listed in REPORT.md).
    """
    out = Path(out)
    names = list(only or FIGURES)
    unknown = [n for n in names if n not in FIGURES]
    if unknown:
        raise ValueError(f"figure(s) {', '.join(unknown)} not available; available: {', '.join(FIGURES)}")
    out.mkdir(parents=True, exist_ok=True)
    check_writable(out / "REPORT.md")
    runs = list(dict.fromkeys(r.as_quick(quick) for n in names for r in FIGURES[n].runs))
    outcomes = run_jobs(
        [Job(r.name, compute, {"run": r}, label=r.name, fingerprint={"model_hash": r.model_hash}) for r in runs],
        out / "data",
        workers=jobs,
        resume=True,
        retry_failed=True,
        progress=progress,
        desc="figure runs",
    )
    results = Results({r: outcomes[r.name].ds if outcomes[r.name].ok else None for r in runs}, quick)
    failures = {r.name: f"{o.reason}: {o.message}" for r in runs if not (o := outcomes[r.name]).ok}
    failures.update(compute_stability(names, results, out / "data", jobs, progress))  # on results.stability
    failures.update(compute_absolute(names, results, out / "data", jobs, progress))  # on results.absolute
    if "regime" in names:
        if regime:
            failures.update(compute_map(out, jobs, scheduler, progress))
        failures.update(load_into(results, out))  # on results.regime: what is stored
    drawn: dict[str, object] = {}
    for n in names:
        t0 = time.perf_counter()
        try:
            fig = FIGURES[n].draw(results)
        except RunFailed as exc:
            log.warning("figure %s not drawn (%s)", n, exc)
            continue
        save_figure(fig, out / png_name(n))
        pyplot().close(fig)
        drawn[n] = fig
        log.info("figure %s: %s -> %s (%.1f s)", n, FIGURES[n].title, png_name(n), time.perf_counter() - t0)
    if only is None:  # every figure: also the plane-shear comparison with DEM data (its figure, table, data)
        run_validation(out)
    report = write_report(out, results, failures)
    log.info("wrote %s", report)
    return drawn


__all__ = ["FIGURES", "MAIN_JOB", "Figure", "Results", "Run", "run_figures"]
