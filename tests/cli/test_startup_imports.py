"""The command line's start-up stays lazy (issue 18): the parser imports no heavy library, and a command that
does not use dask runs with dask hidden when it owns its process (`ektdae.cli.app.run`), not when `main` is
called in a Python session. Times are benchmarks/bench_startup.py's; these tests only check what is imported."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

#: what building every subcommand's parser and reading a solve's options must not import
HEAVY = ("xarray", "pandas", "dask", "distributed", "numba", "scipy", "sksundae", "matplotlib", "netCDF4")

PARSER = f"""
import sys
from ektdae.cli import app as cli
from ektdae.cli.common import params_of_args
a = cli.build_parser().parse_args(["solve", "--R", "14", "--Q", "150"])
params_of_args(a)
print(sorted(m for m in {HEAVY!r} if m in sys.modules))
"""

#: a command that imports xarray (info opens a file; this one is missing: exit 2) with or without its own process,
#: then a first xarray Variable
COMMAND = """
import sys
from ektdae.cli.app import main
rc = main(["info", "/nonexistent/ektdae-startup-probe.nc"], own_process={own})
import xarray
xarray.Variable("x", [0.0])  # where dask is installed and not hidden, xarray imports dask.array here
dask = sorted(m for m in sys.modules if m.split(".")[0] in ("dask", "distributed") and sys.modules[m] is not None)
print(rc, "xarray" in sys.modules, sys.modules.get("dask", "absent") is None, dask)
"""


def _run(code: str) -> str:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, env=env, timeout=120)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout.strip().splitlines()[-1]


def test_the_parser_and_the_solve_options_import_no_heavy_library():
    assert _run(PARSER) == "[]"


def test_a_command_in_its_own_process_runs_with_dask_hidden():
    rc, xarray_imported, hidden, dask = _run(COMMAND.format(own=True)).split(" ", 3)
    assert (rc, xarray_imported, hidden, dask) == ("2", "True", "True", "[]")


def test_main_in_a_python_session_hides_nothing():
    rc, xarray_imported, hidden, _ = _run(COMMAND.format(own=False)).split(" ", 3)
    assert (rc, xarray_imported, hidden) == ("2", "True", "False")


def test_only_a_sweep_on_a_dask_scheduler_keeps_dask():
    from ektdae.cli.app import build_parser, uses_dask

    ap = build_parser()
    assert uses_dask(ap.parse_args(["sweep", "--R", "10,12", "-o", "s.nc", "--scheduler", "tcp://host:8786"]))
    assert not uses_dask(ap.parse_args(["sweep", "--R", "10,12", "-o", "s.nc"]))
    assert not uses_dask(ap.parse_args(["solve", "--R", "14", "--Q", "150", "-o", "s.nc"]))


#: `ektdae solve` prints its summary from the verified Record (ektdae.chute): no xarray or pandas; with -o the
#: Dataset is made to be written
SOLVE = """
import sys
from ektdae.cli.app import main
rc = main(["solve", "--R", "5", "--p", "2"{more}], own_process=True)
print(rc, "xarray" in sys.modules, "pandas" in sys.modules)
"""


def test_the_solve_command_imports_no_xarray_unless_it_writes_a_file(tmp_path):
    assert _run(SOLVE.format(more="")) == "0 False False"
    assert _run(SOLVE.format(more=f', "-o", "{tmp_path / "s.nc"}"')) == "0 True True"
    assert (tmp_path / "s.nc").exists()
