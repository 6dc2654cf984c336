"""Progress the usual way (issue 11): a tqdm bar on a terminal only, diagnostics through logging (-v)."""

from __future__ import annotations

import fcntl
import io
import logging
import os
import pty
import struct
import subprocess
import sys
import termios
from pathlib import Path

import ektdae
from ektdae.progress import bar, configure_logging, logger

ROOT = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_a_bar_only_on_a_terminal_and_when_enabled():
    from tqdm import tqdm

    term = Terminal()
    with bar(3, desc="work", enabled=True, file=term) as pb:
        assert isinstance(pb, tqdm)
        pb.update(3)
        assert pb.n == 3
    assert "0/3" in term.getvalue() and "work" in term.getvalue()  # drawn (tqdm refreshes at most every 0.1 s)
    pipe = io.StringIO()
    for enabled, stream in ((True, pipe), (False, Terminal())):
        with bar(3, enabled=enabled, file=stream) as pb:
            assert not isinstance(pb, tqdm)
            pb.update(2)
            pb.set_postfix_str("x")
            assert pb.n == 2
        assert stream.getvalue() == ""


def test_the_sweep_draws_its_bar_on_a_terminal_stderr(monkeypatch):
    term = Terminal()
    monkeypatch.setattr(sys, "stderr", term)
    ektdae.sweep({"R": [5.0], "p": [2.0, 4.0]}, "solve", jobs=1)
    assert "2/2" in term.getvalue() and "sweep of solve" in term.getvalue()
    quiet = Terminal()
    monkeypatch.setattr(sys, "stderr", quiet)
    ektdae.sweep({"R": [5.0], "p": [2.0]}, "solve", jobs=1, progress=False)
    assert quiet.getvalue() == ""


def test_configure_logging_levels():
    stream = io.StringIO()
    log = configure_logging(0, stream=stream)
    logger("ektdae.runs.sweep").info("hidden")
    logger("ektdae.runs.sweep").warning("shown")
    assert stream.getvalue() == "ektdae: warning: shown\n"
    assert configure_logging(1, stream=stream).level == logging.INFO
    assert configure_logging(2, stream=stream).level == logging.DEBUG
    assert configure_logging(2, quiet=True, stream=stream).level == logging.WARNING
    assert len([h for h in log.handlers if getattr(h, "_ektdae_cli", False)]) == 1
    log.setLevel(logging.NOTSET)
    log.propagate = True
    for h in list(log.handlers):
        log.removeHandler(h)


def _sweep_cli(tmp_path: Path, *extra: str, tty: bool = False) -> str:
    args = [sys.executable, "-m", "ektdae", "sweep", "--R", "5", "--p", "2,4", "--jobs", "1", *extra]
    args += ["-o", str(tmp_path / f"s{len(extra)}{tty}.nc")]
    if not tty:
        proc = subprocess.run(args, capture_output=True, text=True, env=ENV, timeout=300)
        assert proc.returncode == 0, proc.stderr
        return proc.stderr
    return _stderr_on_pty(args, columns=100)


def _stderr_on_pty(args: list[str], columns: int | None = None) -> str:
    """What a command writes to stderr on a pseudo-terminal: `columns` wide, or opened without a size (0 x 0)."""
    master, slave = pty.openpty()
    if columns is not None:
        fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, columns, 0, 0))
    proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=slave, env=ENV)
    os.close(slave)
    chunks = []
    while True:
        try:
            data = os.read(master, 4096)
        except OSError:  # the terminal closed with the process
            break
        if not data:
            break
        chunks.append(data)
    os.close(master)
    assert proc.wait(timeout=300) == 0
    return b"".join(chunks).decode(errors="replace")


def test_cli_progress_on_a_terminal_logs_with_v_and_nothing_otherwise(tmp_path):
    assert "2/2" in _sweep_cli(tmp_path, tty=True)
    assert _sweep_cli(tmp_path, "--quiet", tty=True) == ""
    assert _sweep_cli(tmp_path) == ""
    verbose = _sweep_cli(tmp_path, "-v")
    assert "[2/2] R=5, p=4: Q = " in verbose
    assert all(line.startswith("ektdae: ") for line in verbose.splitlines())


def _on_unsized_terminal(args: list[str]) -> str:
    """What a command writes to stderr on a pseudo-terminal opened without a size (0 x 0, as many tools open
    them): tqdm, left to read the size, drew nothing there."""
    return _stderr_on_pty([sys.executable, "-m", "ektdae", *args])


def test_a_trace_and_a_familys_stability_draw_their_bars_on_a_terminal_of_no_size(tmp_path):
    family = tmp_path / "tr.nc"
    shown = _on_unsized_terminal(["trace", "--R", "5", "--max-points", "3", "-o", str(family)])
    assert "trace R=5" in shown and "3/3" in shown
    shown = _on_unsized_terminal(["stability", str(family), "--k", "0", "--n", "8", "--no-check"])
    assert "stability: verifying the points" in shown and "3/3" in shown  # the whole family, first
    assert "stability of a family" in shown and "1/1" in shown  # then its jobs on the runner (4 points per job)

