r"""The distribution layer: realising a reduced generalised force u with redundant actuators.

Every method solves one problem class, :class:`DistributionProblem`
(:math:`\min \tfrac12\tau^TW\tau + \tfrac12|G\tau - g|^2` s.t. :math:`J_a^T\tau = u` and
the torque limits; the paper's section 4 generalised): :class:`MinimumNorm` (closed form,
any r), :class:`ExactBounded` (exact with limits, r <= 1), :class:`QuadraticProgram`
(qpsolvers, any installed solver) and :class:`InPlaceOSQP` (OSQP updated in place), with
one fallback when the limits cannot realise u (:func:`least_motion_error`) and damped
solutions near an actuation singularity (:func:`damped_distribution`). One module per
method; :func:`make_distributor` builds one by name. It may import numpy, scipy,
qpsolvers, osqp and :mod:`pcontrol.errors` / :mod:`pcontrol.validation`: it knows nothing
of robots (its inputs are matrices), so any controller can use it.
"""

from .exact_bounded import ExactBounded
from .factory import DISTRIBUTORS, make_distributor
from .fallback import damped_distribution, least_motion_error
from .min_norm import MinimumNorm, paper_gamma
from .osqp_in_place import InPlaceOSQP
from .problem import Distribution, DistributionProblem, DistributionStatus
from .qp import QuadraticProgram

__all__ = [
    "DISTRIBUTORS",
    "Distribution",
    "DistributionProblem",
    "DistributionStatus",
    "ExactBounded",
    "InPlaceOSQP",
    "MinimumNorm",
    "QuadraticProgram",
    "damped_distribution",
    "least_motion_error",
    "make_distributor",
    "paper_gamma",
]
