"""dexspace: fault-tolerant path planning for robot manipulators with locked joints.

SI units throughout (metres, radians); poses are 4×4 float64 ``world_from_tool``
matrices. Joints are given by 1-based number (the robot file's numbering) or name.
In a notebook, ``m.show()``, ``p.show()`` and ``ds.view(m, plans=[p], trajectory=t)``
draw the 3D viewer of ``dexspace view`` in the cell.
Bad input raises ``ValueError`` with the CLI's one-line message, missing files raise
``FileNotFoundError``, and "no solution" / "no path" results are ``None``.

>>> import numpy as np, dexspace as ds
>>> arm = ds.Robot.load("paper-7r")
>>> failed = arm.lock({6: np.radians(149)})
>>> failed.dof
6
"""

from ._dexspace import (
    BUILTIN_ROBOTS,
    DexterityMap,
    Plan,
    Robot,
    Tolerance,
    Trajectory,
    Viewer,
    __version__,
    follow,
    plan,
    recover,
    survey,
    tolerance,
    view,
)

__all__ = [
    "BUILTIN_ROBOTS",
    "DexterityMap",
    "Plan",
    "Robot",
    "Tolerance",
    "Trajectory",
    "Viewer",
    "__version__",
    "follow",
    "plan",
    "recover",
    "survey",
    "tolerance",
    "view",
]
