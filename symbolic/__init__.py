"""The EKT chute model written once, in SymPy, and the generator of ektdae's numeric kernels.

Nothing in ``ektdae`` imports this package at run time: ``python -m symbolic.generate`` turns the
expressions here into plain Python modules under ``ektdae/_generated/``, for the paper's model and for
every closure variant of ``variants.py``. The paper: Islam, Jenkins & Das (2022), "Extended kinetic theory
for granular flow in a vertical chute", J. Fluid Mech. (open access); the model as implemented, with its
decisions where the paper is ambiguous, is described in docs/model.md.
"""
