"""The simulation layer: a controller in closed loop with the true plant.

It holds the simulator (:class:`Simulator`: the reduced plant or Pinocchio's
``constraintDynamics`` plant, RK4, sampled or continuous control), its integrator
(:mod:`~pcontrol.simulation.integrators`), measurement faults (:class:`Faults`) and the
results (:class:`SimulationResult`: time series, metrics, saving), and a MuJoCo plant
(:class:`MujocoPlant`, optional: ``pip install "pcontrol[mujoco]"``). It may import the
control and model layers and pcontrol's foundation modules.
"""

from .faults import Faults
from .mujoco_plant import MujocoPlant
from .result import SimulationResult
from .simulator import Simulator, check_reference

__all__ = ["Faults", "MujocoPlant", "SimulationResult", "Simulator", "check_reference"]
