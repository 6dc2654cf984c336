"""ektdae: extended kinetic theory of dense granular flow in a vertical chute with bumpy walls."""

from __future__ import annotations

__version__ = "0.1.0"

from .params import Params

__all__ = ["Params", "__version__"]
