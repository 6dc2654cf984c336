"""IDA's callbacks compiled ahead of time into a C extension in the kernel cache, imported without numba.

A fresh process that loads the callbacks from numba's cache pays numba's start first (its import, its target
initialisation, each cached function's load: about 1 s of process time on the development machine, most of a
command-line solve's overhead; docs/performance.md, "Start-up, third round"). The callbacks never change between
runs, so `compiled.compile_region` has numba's ahead-of-time compiler (`numba.pycc`) build the same wrapper
module, with the same signatures, into an extension module beside numba's cache, once (`build`), and later
processes import it like any extension module, with no numba (`load`).

The extension's functions unbox their arguments without numba's type dispatch: each must be called with the
array kinds of its signature (`compiled._signatures`: float64, C-contiguous), as scikit-sundae and
`compiled.userdata` pass them. They are wrapped in Python functions with named parameters, because
scikit-sundae reads the callbacks' parameter lists (`inspect.signature`), which an extension's functions do not
carry.

Where the build fails (no C compiler, a numba without `pycc`, which numba has marked as pending deprecation) or
the built extension does not load, the reason is written beside the module (`<name>_aot.failed`, so later
processes do not retry; delete it to retry) and logged, and `compiled` uses numba's just-in-time path as
before. ``EKTDAE_AOT=0`` in the environment selects that path outright.
"""

from __future__ import annotations

import contextlib
import importlib.machinery
import importlib.util
import inspect
import io
import os
import warnings
from collections.abc import Callable
from pathlib import Path
from types import ModuleType

from ..progress import logger

#: the environment variable that turns the ahead-of-time path off ("0")
ENV_SWITCH = "EKTDAE_AOT"
#: appended to the wrapper module's name to name its extension module
SUFFIX = "_aot"
#: the extension's file-name ending for this interpreter (ABI tag included: another Python never loads it)
_EXT = importlib.machinery.EXTENSION_SUFFIXES[0]

_log = logger("aot")


def enabled() -> bool:
    """Whether callbacks are built and loaded ahead of time (not with ``EKTDAE_AOT=0``)."""
    return os.environ.get(ENV_SWITCH, "1").strip() != "0"


def _paths(name: str, directory: Path) -> tuple[Path, Path]:
    """The extension module of the wrapper module `name`, and the file recording why its build failed."""
    return directory / f"{name}{SUFFIX}{_EXT}", directory / f"{name}{SUFFIX}.failed"


def load(name: str, directory: Path) -> tuple[Callable, ...] | None:
    """The callbacks (residual, jacobian, events, extras_rows) of the built extension of `name`, or None where
    there is none or it failed (then the reason is recorded, as for a failed build)."""
    ext, failed = _paths(name, directory)
    if failed.exists() or not ext.exists():
        return None
    try:
        spec = importlib.util.spec_from_file_location(name + SUFFIX, ext)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return _with_parameters(module)
    except (ImportError, OSError, AttributeError) as exc:  # unloadable here (a library moved, a foreign file)
        _failed(name, failed, f"loading {ext.name}: {type(exc).__name__}: {exc}")
        return None


def failed_before(name: str, directory: Path) -> bool:
    """Whether building the extension of `name` failed in an earlier process (then it is not tried again)."""
    return _paths(name, directory)[1].exists()


def build(name: str, directory: Path, functions: dict[str, Callable], signatures: dict) -> tuple[Callable, ...] | None:
    """Compile the Python functions (their callees numba-compiled in their globals) with `numba.pycc` into
    the extension of `name` in directory, then load it; None if the build failed (the reason recorded)."""
    ext, failed = _paths(name, directory)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # NumbaPendingDeprecationWarning; setuptools' own
            from numba.pycc import CC

            cc = CC(name + SUFFIX)
            cc.output_dir = str(directory)
            cc.output_file = f"{name}{SUFFIX}.{os.getpid()}.tmp{_EXT}"
            for fname, function in functions.items():
                cc.export(fname, signatures[fname])(function)
            out = io.StringIO()
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):  # the compiler's chatter
                cc.compile()
        os.replace(directory / cc.output_file, ext)  # atomic: a reader sees a whole extension or none
    except Exception as exc:  # noqa: BLE001 - any failure means: use numba's just-in-time path instead
        _failed(name, failed, f"{type(exc).__name__}: {exc}")
        return None
    return load(name, directory)


def _failed(name: str, failed: Path, reason: str) -> None:
    """Record (for later processes) and log why the extension of `name` cannot be used (on one line)."""
    reason = " ".join(reason.split())
    failed.write_text(reason + "\n")
    _log.warning("ahead-of-time callbacks %s unusable (%s); using numba's just-in-time compilation", name, reason)


def _with_parameters(module: ModuleType) -> tuple[Callable, ...]:
    """The extension's callbacks behind Python functions whose parameters scikit-sundae can count."""
    residual_c, jacobian_c, events_c = module.residual, module.jacobian, module.events

    def residual(t, y, yp, res, ud):
        residual_c(t, y, yp, res, ud)

    def jacobian(t, y, yp, rr, cj, JJ, ud):
        jacobian_c(t, y, yp, rr, cj, JJ, ud)

    def events(t, y, yp, ev, ud):
        events_c(t, y, yp, ev, ud)

    for wrapper in (residual, jacobian, events):  # read at every IDA built (~80 per solve): computed once here
        wrapper.__signature__ = inspect.signature(wrapper)
    return residual, jacobian, events, module.extras_rows
