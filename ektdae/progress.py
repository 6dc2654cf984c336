"""Progress bars and log messages the usual way: tqdm on a terminal, `logging` for diagnostics.

Long work (trace, sweep, figures) shows a progress bar when its stream (stderr) is a terminal and
nothing otherwise, or when the caller asks for quiet. Messages go to the "ektdae" logger (logging):
`ektdae -v` shows INFO, `-vv` DEBUG; a library user configures logging as usual.

For long work in a function:

    from .progress import bar, logger
    log = logger(__name__)
    with bar(total=n, desc="trace R=14", unit="point", enabled=progress) as pb:
        ...
        pb.update(1)
        pb.set_postfix_str(f"p = {p:.4g}")
        log.info("point %d: p = %.6g", i, p)

`enabled` is the caller's wish (False: never a bar); a bar is drawn only when it is True and the
stream is a terminal.
"""

from __future__ import annotations

import logging
import os
import sys
from typing import IO, Any

LOGGER = "ektdae"


def logger(name: str = LOGGER) -> logging.Logger:
    """The logger of an ektdae module (a child of "ektdae")."""
    return logging.getLogger(name if name.startswith(LOGGER) else f"{LOGGER}.{name}")


class _NoBar:
    """What `bar` gives when no bar is shown: the same methods, doing nothing."""

    n = 0

    def update(self, n: int = 1) -> None:
        self.n += n

    def set_postfix_str(self, s: str = "", refresh: bool = True) -> None:
        pass

    def set_description(self, desc: str | None = None, refresh: bool = True) -> None:
        pass

    def write(self, s: str) -> None:
        pass

    def close(self) -> None:
        pass

    def __enter__(self) -> _NoBar:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def is_terminal(stream: IO[str] | None) -> bool:
    try:
        return bool(stream is not None and stream.isatty())
    except (AttributeError, ValueError):  # closed or replaced streams
        return False


#: The size a bar assumes on a terminal that reports none (columns, lines).
UNSIZED = (80, 24)


def _unsized(stream: IO[str]) -> bool:
    """A terminal that reports no size (0 x 0: a pseudo-terminal opened without one, as many tools open them).
    tqdm reads the size again at every update and draws nothing on it."""
    try:
        size = os.get_terminal_size(stream.fileno())
    except (AttributeError, OSError, ValueError):  # no descriptor (a stream in memory): tqdm's own defaults
        return False
    return size.columns <= 0 or size.lines <= 0


def bar(total: int | None, desc: str = "", unit: str = "it", enabled: bool = True, file: IO[str] | None = None) -> Any:
    """A tqdm progress bar on `file` (default stderr) if enabled and it is a terminal, else a silent stand-in."""
    stream = sys.stderr if file is None else file
    if not enabled or not is_terminal(stream):
        return _NoBar()
    try:
        from tqdm.auto import tqdm
    except ImportError:  # pragma: no cover - tqdm is a dependency
        return _NoBar()
    # mininterval 0: every update is drawn. With tqdm's default 0.1 s a job finishing sooner after the
    # previous one was not, and the bar (leave=False) was cleared before it showed the last count (a sweep
    # of two solves given p, ~0.06 s each, ended at 1/2 on the terminal)
    size = {"ncols": UNSIZED[0], "nrows": UNSIZED[1], "dynamic_ncols": False} if _unsized(stream) else {}
    return tqdm(**{"dynamic_ncols": True, **size}, total=total, desc=desc, unit=unit, file=stream, leave=False,
                mininterval=0)  # fmt: skip


class _OneLine(logging.Formatter):
    """'ektdae: message' (warnings say so): one line per message."""

    def format(self, record: logging.LogRecord) -> str:
        prefix = "ektdae: warning: " if record.levelno >= logging.WARNING else "ektdae: "
        return prefix + record.getMessage()


def configure_logging(verbosity: int = 0, quiet: bool = False, stream: IO[str] | None = None) -> logging.Logger:
    """For the command line: ektdae's messages on stderr, one line each.

    Default WARNING; verbosity 1 (-v) INFO, 2 (-vv) DEBUG; quiet keeps warnings and errors only.
    """
    log = logging.getLogger(LOGGER)
    for h in list(log.handlers):
        if getattr(h, "_ektdae_cli", False):
            log.removeHandler(h)
    handler = logging.StreamHandler(stream or sys.stderr)
    handler._ektdae_cli = True  # type: ignore[attr-defined]
    handler.setFormatter(_OneLine())
    log.addHandler(handler)
    level = logging.WARNING if quiet or verbosity <= 0 else (logging.INFO if verbosity == 1 else logging.DEBUG)
    log.setLevel(level)
    log.propagate = False
    return log
