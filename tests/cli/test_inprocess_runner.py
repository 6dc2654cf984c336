"""The in-process runner of the CLI tests (tests/cli/conftest.py) shows what a separate process would: the
exit code, output written at the file-descriptor level (C libraries, child processes), warnings with a fresh
interpreter's filters, and it leaves the working directory and ektdae's logger as they were."""

from __future__ import annotations

import logging
import os
import warnings

import ektdae.cli.app


def test_the_runner_sees_what_a_process_shows(cli, tmp_path, monkeypatch):
    def fake(argv=None):
        os.write(1, b"fd one\n")  # as a C library or a child process writes
        os.write(2, b"fd two\n")
        print("sys out")
        warnings.warn("shown", RuntimeWarning, stacklevel=1)
        warnings.warn("hidden", DeprecationWarning, stacklevel=1)  # ignored outside __main__ by default
        return 3

    monkeypatch.setattr(ektdae.cli.app, "main", fake)
    here = os.getcwd()
    proc = cli("anything", cwd=tmp_path)
    assert proc.returncode == 3
    assert "fd one" in proc.stdout and "sys out" in proc.stdout
    assert "fd two" in proc.stderr and "RuntimeWarning: shown" in proc.stderr and "hidden" not in proc.stderr
    assert os.getcwd() == here


def test_the_runner_gives_argparse_exits_and_restores_the_logger(cli):
    log = logging.getLogger("ektdae")
    before = (list(log.handlers), log.level, log.propagate)
    assert cli("--help").returncode == 0
    bad = cli("solve", "--R", "14", "-v")  # neither --Q nor --p
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1
    assert (list(log.handlers), log.level, log.propagate) == before  # main configured it for the call only
