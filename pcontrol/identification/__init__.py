"""Identification of dynamic parameters from logged runs of a closed chain.

:func:`identify` stacks the closed chain's equations over one or more runs
(:class:`~pcontrol.SimulationResult` s or plain arrays), returns the identifiable (base)
parameter combinations with their map and conditioning, and a full physically
consistent parameter vector from a convex fit with the pseudo-inertia LMIs
(``pip install "pcontrol[identification]"`` for cvxpy). :func:`fourier_excitation` makes
exciting references. ``docs/formulation.md``, section 9.

Layer: beside :mod:`pcontrol.control` and :mod:`pcontrol.robots`; it imports the model
(and the foundation), never the simulation: runs are read duck-typed.
"""

from .excitation import FourierTrajectory, fourier_excitation
from .identify import DEFAULT_RCOND, IdentificationResult, identify
from .physical_fit import SDP_SOLVERS, PhysicalFit, physical_fit
from .runs import METHODS, Run, as_run, dynamic_rows, energy_rows

__all__ = [
    "DEFAULT_RCOND",
    "METHODS",
    "SDP_SOLVERS",
    "FourierTrajectory",
    "IdentificationResult",
    "PhysicalFit",
    "Run",
    "as_run",
    "dynamic_rows",
    "energy_rows",
    "fourier_excitation",
    "identify",
    "physical_fit",
]
