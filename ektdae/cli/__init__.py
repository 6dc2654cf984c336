"""The command line: `ektdae SUBCOMMAND ...` (`main` parses and dispatches; `run` is the console script)."""

from .app import main, run

__all__ = ["main", "run"]
