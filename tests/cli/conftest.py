"""The command line run in the test process: `cli(*args, cwd=...)` is `python -m ektdae *args` without the
interpreter's start-up (1-3 s of CPU per command, most of the CLI tests' cost).

What a separate process would show is kept: file descriptors 1 and 2 are redirected to files for the call
(so C libraries' messages, e.g. HDF5's, and the output of child processes land in stdout / stderr as they
would in a pipe, neither is a terminal), warnings are printed to stderr with a fresh interpreter's filters
(pytest would otherwise record them silently), SystemExit gives the exit code, and the working directory
and ektdae's logger are restored afterwards. Tests whose subject is the process itself (a start-up's
imports and stderr, a broken pipe, signals, a terminal, ulimit, a named pipe that could block) keep a real
subprocess.
"""

from __future__ import annotations

import io
import logging
import os
import sys
import tempfile
import warnings
from dataclasses import dataclass
from pathlib import Path

import pytest

#: the warning filters of a fresh interpreter without -W or PYTHONWARNINGS (Python 3.11, release build)
FRESH_FILTERS = (
    ("default", DeprecationWarning, "__main__"),
    ("ignore", DeprecationWarning, None),
    ("ignore", PendingDeprecationWarning, None),
    ("ignore", ImportWarning, None),
    ("ignore", ResourceWarning, None),
)


@dataclass(frozen=True)
class Completed:
    """What `subprocess.run(..., capture_output=True, text=True)` returns, for the assertions on it."""

    args: tuple[str, ...]
    returncode: int
    stdout: str
    stderr: str


def _exit_code(code) -> int:
    if code is None:
        return 0
    return code if isinstance(code, int) else 1


def run_cli(*args: str, cwd: Path | str | None = None) -> Completed:
    """`ektdae *args` in this process, as `python -m ektdae` does it (`sys.exit(main())`)."""
    from ektdae.cli.app import main

    log = logging.getLogger("ektdae")
    saved_log = (list(log.handlers), log.level, log.propagate)
    saved_cwd = os.getcwd()
    saved_sys = sys.stdout, sys.stderr
    sys.stdout.flush()
    sys.stderr.flush()
    saved_fds = os.dup(1), os.dup(2)
    with tempfile.TemporaryFile() as out_f, tempfile.TemporaryFile() as err_f:
        os.dup2(out_f.fileno(), 1)
        os.dup2(err_f.fileno(), 2)
        sys.stdout = io.TextIOWrapper(io.FileIO(1, "w", closefd=False), encoding="utf-8", write_through=True)
        sys.stderr = io.TextIOWrapper(io.FileIO(2, "w", closefd=False), encoding="utf-8", write_through=True)
        try:
            if cwd is not None:
                os.chdir(cwd)
            with warnings.catch_warnings(record=True) as caught:
                warnings.resetwarnings()
                for action, category, module in FRESH_FILTERS:
                    warnings.filterwarnings(action, category=category, module=module or "", append=True)
                try:
                    code = _exit_code(main(list(args)))
                except SystemExit as exc:
                    if isinstance(exc.code, str):
                        print(exc.code, file=sys.stderr)
                    code = _exit_code(exc.code)
            for w in caught:
                sys.stderr.write(warnings.formatwarning(w.message, w.category, w.filename, w.lineno, w.line))
            sys.stdout.flush()
            sys.stderr.flush()
        finally:
            sys.stdout, sys.stderr = saved_sys
            os.dup2(saved_fds[0], 1)
            os.dup2(saved_fds[1], 2)
            os.close(saved_fds[0])
            os.close(saved_fds[1])
            os.chdir(saved_cwd)
            log.handlers[:] = saved_log[0]
            log.setLevel(saved_log[1])
            log.propagate = saved_log[2]
        out_f.seek(0)
        err_f.seek(0)
        stdout = out_f.read().decode("utf-8", "replace")
        stderr = err_f.read().decode("utf-8", "replace")
    return Completed(("ektdae", *args), code, stdout, stderr)


@pytest.fixture(scope="session")
def cli():
    """`run_cli`: the command line in this process (for fixtures of any scope)."""
    return run_cli
