"""The EKT chute model written once, in SymPy, and the generator of ektdae's numeric kernels.

Nothing in ``ektdae`` imports this package at run time: ``python -m symbolic.generate`` turns the
expressions here into plain Python modules under ``ektdae/_generated/``.
"""
