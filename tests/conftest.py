"""Make the repository root importable so that tests can import ``symbolic`` (the SymPy model), and start the
longest test files first.

`make test` runs the suite on every core (pytest-xdist, ``--dist loadfile``: a file's tests and its module
fixtures stay on one worker; ``--no-loadscope-reorder``: files are handed out in collection order, not sorted
by their number of tests). A long file handed out last would leave the other workers idle while it runs, so
the files measured longest (docs/performance.md) are collected first; the order of everything else is
pytest's. Tests do not depend on their order.
"""

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

#: the longest files, longest first (process time of their tests and their child processes, docs/performance.md,
#: 2026-12-18, after the torquato step budget and the single SymPy generation of test_generate)
LONGEST_FIRST = (
    "tests/project/test_readme_examples.py",
    "tests/chute/test_solve_anywhere.py",
    "tests/chute/test_variant_solves.py",
    "tests/runs/test_sweep.py",
    "tests/chute/test_branch_labels.py",
    "tests/symbolic/test_generate.py",
    "tests/project/test_packaging.py",
    "tests/cli/test_string_coordinates.py",
    "tests/chute/test_trace.py",
    "tests/stability/test_stability_variants.py",
    "tests/engine/test_engine_paths.py",
)


def pytest_collection_modifyitems(session, config, items):
    rank = {name: i for i, name in enumerate(LONGEST_FIRST)}

    def key(item) -> int:
        path = Path(str(item.fspath)).resolve().relative_to(ROOT).as_posix()
        return rank.get(path, len(rank))

    items.sort(key=key)  # stable: pytest's order within each file and among the rest
