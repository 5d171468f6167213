"""The simulation layer: a controller in closed loop with the true plant.

It holds the simulator (:class:`Simulator`: the reduced plant, Pinocchio's
``constraintDynamics`` plant or MuJoCo, RK4, sampled or continuous control, any
:class:`pcontrol.Controller`), its loops (:mod:`~pcontrol.simulation.loops`) and
integrator (:mod:`~pcontrol.simulation.integrators`), measurement faults
(:class:`Faults`), external wrenches (:class:`ExternalWrench`, :class:`SpringDamperWall`),
how a run ended (:class:`Termination`) and the results (:class:`SimulationResult`: time
series, metrics, saving), and a MuJoCo plant (:class:`MujocoPlant`, optional:
``pip install "pcontrol[mujoco]"``). It may import the control and model layers and
pcontrol's foundation modules.
"""

from .faults import Faults
from .mujoco_plant import MujocoPlant
from .result import SimulationResult
from .simulator import PLANT_MODELS, Simulator, check_reference
from .termination import TERMINATIONS, Termination
from .wrenches import ExternalWrench, FrameMotion, SpringDamperWall

__all__ = [
    "PLANT_MODELS",
    "TERMINATIONS",
    "ExternalWrench",
    "Faults",
    "FrameMotion",
    "MujocoPlant",
    "SimulationResult",
    "Simulator",
    "SpringDamperWall",
    "Termination",
    "check_reference",
]
