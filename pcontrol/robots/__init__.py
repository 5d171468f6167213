"""The robots layer: the bundled robots, their generators and :func:`load_robot`.

It holds the registry of bundled robot descriptions (:mod:`~pcontrol.robots.registry`:
names to files, :func:`load_robot`, :func:`composed_urdf`), the builders of planar
mechanisms (:mod:`~pcontrol.robots.planar_legs`: N legs meeting at a point;
:mod:`~pcontrol.robots.planar_platform`: N RRR legs carrying a platform;
:mod:`~pcontrol.robots.bundled`: the bundled planar files they generate) and of
Gough-Stewart platforms (:mod:`~pcontrol.robots.stewart`). It may import the model layer
and pcontrol's foundation modules; controllers and simulations do not need it.
"""

from .bundled import bundled_description, write_bundled
from .planar_legs import planar_legs, planar_legs_mjcf, planar_legs_urdf
from .planar_parts import regular_pivots, two_link_inverse_kinematics
from .planar_platform import planar_platform, planar_platform_mjcf, planar_platform_urdf
from .registry import bundled_robots, composed_urdf, load_robot, robot_directory
from .stewart import stewart_geometry, stewart_urdf

__all__ = [
    "bundled_description",
    "bundled_robots",
    "composed_urdf",
    "load_robot",
    "planar_legs",
    "planar_legs_mjcf",
    "planar_legs_urdf",
    "planar_platform",
    "planar_platform_mjcf",
    "planar_platform_urdf",
    "regular_pivots",
    "robot_directory",
    "stewart_geometry",
    "stewart_urdf",
    "two_link_inverse_kinematics",
    "write_bundled",
]
