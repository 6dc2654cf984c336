"""SUNDIALS' messages kept off the terminal, per thread: what an integration printed stays on its result."""

from __future__ import annotations

import contextlib
import io
import sys
import threading
from collections.abc import Iterator


class _RoutedStdout:
    """Stand-in for sys.stdout while integrations run: a capturing thread's writes go to its own buffer.

    scikit-sundae reports SUNDIALS errors with print() (its error handler replaces SUNDIALS' own, which
    would write to the C stderr), so capturing sys.stdout per thread keeps them off the terminal without
    redirecting file descriptor 1 (which threads share) or opening a file per integration.
    """

    def __init__(self, target):
        self.target = target

    def write(self, text: str) -> int:
        buf = getattr(_capture, "buffer", None)
        if buf is not None:
            return buf.write(text)
        return self.target.write(text) if self.target is not None else len(text)

    def flush(self) -> None:
        if getattr(_capture, "buffer", None) is None and self.target is not None:
            self.target.flush()

    def __getattr__(self, name):
        return getattr(self.target, name)


_capture = threading.local()
_route_lock = threading.Lock()
_route_users = 0


@contextlib.contextmanager
def captured_stdout() -> Iterator[list[str]]:
    """Capture what this thread prints (SUNDIALS' messages) into the yielded list, for this thread only."""
    global _route_users
    out: list[str] = []
    buf = io.StringIO()
    with _route_lock:
        if not isinstance(sys.stdout, _RoutedStdout):
            sys.stdout = _RoutedStdout(sys.stdout)
        router = sys.stdout
        _route_users += 1
    previous = getattr(_capture, "buffer", None)
    _capture.buffer = buf
    try:
        yield out
    finally:
        _capture.buffer = previous
        out.append(buf.getvalue())
        with _route_lock:
            _route_users -= 1
            if _route_users == 0 and sys.stdout is router:
                sys.stdout = router.target
