"""The robot model: the robot file and URDF, rigid-body dynamics, support polygons, the ZMP and
the joint trajectories (report §3, §2.1.2).
"""

from .dynamics import SymbolicBiped
from .robot import Biped, FootGeometry, Side, load_robot, load_robot_from_hdf5
from .support import ConvexPolygon, convex_hull, support_polygon
from .trajectory import PiecewiseBezier

__all__ = [
    "Biped",
    "ConvexPolygon",
    "FootGeometry",
    "PiecewiseBezier",
    "Side",
    "SymbolicBiped",
    "convex_hull",
    "load_robot",
    "load_robot_from_hdf5",
    "support_polygon",
]
