"""Type stubs of dexspace. Units: metres and radians; poses are 4×4 float64 arrays."""

from os import PathLike
from typing import TYPE_CHECKING, Any, Callable, Dict, List, Literal, Mapping, Optional, Sequence, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

if TYPE_CHECKING:
    import pandas

__version__: str
BUILTIN_ROBOTS: List[str]

ArrayLike = npt.ArrayLike
FloatArray = npt.NDArray[np.float64]
ProgressArg = Union[bool, Callable[[str, int, int], object], None]
CollisionMode = Literal["none", "self", "scene", "all"]

class Robot:
    """A serial-chain robot (built-in, TOML DH table or URDF chain). Immutable."""

    @staticmethod
    def load(
        robot: Union[str, "PathLike[str]"],
        *,
        tip_link: Optional[str] = None,
        base_link: Optional[str] = None,
        xacro_args: Optional[Dict[str, object]] = None,
        packages: Optional[Dict[str, Union[str, "PathLike[str]"]]] = None,
    ) -> "Robot":
        """A built-in name (``paper-7r``, ``ur5``, ``panda``) or a .toml/.urdf/.xacro path.
        ``tip_link``/``base_link`` choose the chain of a URDF or xacro file. A .xacro
        file is expanded without ROS: ``xacro_args`` set ``$(arg NAME)`` (values as
        ``str()``), ``packages`` give ``$(find NAME)`` folders (others are searched in
        the folders above the file). ``packages`` also resolve a URDF's (or xacro's)
        ``package://NAME/`` mesh paths for the collision checks."""
    @property
    def name(self) -> str: ...
    @property
    def dof(self) -> int:
        """Number of free joints."""
    @property
    def source_dof(self) -> int:
        """Number of joints of the robot file, locked ones included."""
    @property
    def chain(self) -> Optional[str]:
        """Why a URDF chain ends where it does when a gripper chose its tip (the hand
        where finger branches split), else None."""
    @property
    def joint_names(self) -> List[str]:
        """Names of the free joints, base to tip."""
    @property
    def joint_numbers(self) -> List[int]:
        """1-based robot-file numbers of the free joints."""
    @property
    def prismatic(self) -> List[bool]:
        """Per free joint: prismatic (m) rather than revolute (rad)."""
    @property
    def limits(self) -> FloatArray:
        """(dof, 2): lower, upper (rad, or m for prismatic joints)."""
    @property
    def locks(self) -> Dict[int, float]:
        """Locked joints: {1-based joint number: value (rad or m)}."""
    @property
    def configurations(self) -> Dict[str, FloatArray]:
        """Named configurations of the free joints, e.g. ``initial``."""
    @overload
    def fk(self, q: Sequence[float]) -> FloatArray: ...
    @overload
    def fk(self, q: ArrayLike) -> FloatArray:
        """(dof,) -> (4, 4); (m, dof) -> (m, 4, 4). World frame, metres."""
    def measures(self, q: ArrayLike, rows: str = "all") -> Dict[str, Any]:
        """Fault-tolerance measures at free configuration q (rad, m): {"rows", "manipulability",
        "relative_manipulability" (dof,), "fault_tolerance"} on the Jacobian rows "all",
        "position", "orientation" or a list such as "x,y" (docs/fault-tolerance.md)."""
    def lock(self, locks: Dict[Union[int, str], float]) -> "Robot":
        """A new robot with joints held: {1-based number or name: value (rad or m)}."""
    def expand(self, q: ArrayLike) -> FloatArray:
        """Free-joint values (dof,) -> every joint of the robot file (source_dof,)."""
    def ik(
        self,
        T: ArrayLike,
        q0: Optional[ArrayLike] = None,
        seed: int = 0,
        task: Literal["pose", "axis", "position"] = "pose",
    ) -> Optional[FloatArray]:
        """Joint values (dof,) putting the tool at T (4×4), or None if IK fails. ``task``:
        "pose" (all of T), "axis" (its position and z axis, the roll free) or "position"."""
    def ik_batch(
        self,
        Ts: ArrayLike,
        q0: Optional[ArrayLike] = None,
        seed: int = 0,
        task: Literal["pose", "axis", "position"] = "pose",
    ) -> FloatArray:
        """(m, 4, 4) -> (m, dof), NaN rows where IK fails; row i is ik(Ts[i], q0, seed + i, task)."""

class DexterityMap:
    """Per workspace cube of side ``voxel`` (m), the tool attitudes reachable at its centre."""

    @staticmethod
    def build(
        robot: Robot,
        voxel: float = 1.0,
        attitudes: str = "euler:72",
        samples: int = 200_000,
        seed: int = 1,
        workspace: Literal["filled", "sampled"] = "filled",
        progress: ProgressArg = None,
        exhaustive: bool = False,
        ik: Literal["auto", "analytic", "numeric"] = "auto",
        max_memory: Union[str, int, None] = None,
        *,
        collision: Optional[CollisionMode] = None,
        scene: Optional[Union[str, "PathLike[str]"]] = None,
        floor: Optional[float] = None,
        srdf: Optional[Union[str, "PathLike[str]"]] = None,
    ) -> "DexterityMap":
        """Builds the map on all cores, releasing the GIL. ``attitudes`` names the
        targets and with them the task, as the CLI's ``--attitudes``: ``euler:DEG``
        (the paper's grid, default ``euler:72``) or ``uniform:N`` for the pose task
        (the full tool pose at each attitude), ``directions:N`` for the axis task (the
        tool z axis along each of N spherical Fibonacci directions, roll free) or
        ``position`` (D in {0, 1}); a set that cannot be built raises ValueError.
        ``ik``: ``auto`` (the analytic solver decides every pair where the locked
        chain has a closed form, the numerical solver elsewhere), ``analytic`` (a
        ValueError where the chain does not decompose) or ``numeric``.
        ``progress``: True (bar on stderr) or f(stage, done, total).
        ``max_memory``: the build's memory limit, a size ("2G", "512M") or bytes; by
        default the machine's available memory. A build whose estimate exceeds it
        raises ValueError naming the estimate, before anything is allocated.
        Ctrl-C raises KeyboardInterrupt and stops the build.
        ``collision`` (``none``, ``self``, ``scene``, ``all``; default ``all`` when the
        robot file has collision geometry or a scene is given), ``scene`` (a TOML scene
        file), ``floor`` (m, world frame) and ``srdf``: as ``map --collision --scene
        --floor --srdf`` (docs/collision.md), a pair counts only with a collision-free
        solution."""
    @staticmethod
    def load(path: Union[str, "PathLike[str]"]) -> "DexterityMap":
        """Reads a .dexmap file (as written by ``save`` or ``dexspace map``)."""
    def save(self, path: Union[str, "PathLike[str]"]) -> None:
        """Writes a .dexmap file atomically, over any file already there (as
        ``numpy.save`` does)."""
    @property
    def voxel(self) -> float: ...
    @property
    def header(self) -> Dict[str, object]: ...
    @property
    def stats(self) -> Dict[str, object]: ...
    @property
    def blocked(self) -> Optional[npt.NDArray[np.uint32]]:
        """(N,) per cube, the attitudes reached kinematically but blocked by collision;
        None for a map built without collision checks."""
    @property
    def centres(self) -> FloatArray:
        """(N, 3) cube centres (m)."""
    @property
    def keys(self) -> npt.NDArray[np.int32]:
        """(N, 3) integer cube keys; centre = key * voxel."""
    @property
    def dexterity(self) -> FloatArray:
        """(N,) reached attitudes / attitudes."""
    @property
    def reached(self) -> npt.NDArray[np.bool_]:
        """(N, K) attitude k reached at cube n."""
    @property
    def rotations(self) -> FloatArray:
        """(K, 3, 3) the attitudes tested (world_from_tool rotations)."""
    @property
    def directions(self) -> FloatArray:
        """(K, 3) the targets' tool z axes (world frame): the directions of an axis-task map."""
    @property
    def task(self) -> Literal["pose", "axis", "position"]: ...
    @property
    def attitude_count(self) -> int: ...
    @property
    def mean_dexterity(self) -> float: ...
    @overload
    def query(self, points: Sequence[float]) -> float: ...
    @overload
    def query(self, points: ArrayLike) -> FloatArray:
        """(M, 3) points (m) -> (M,) dexterity, NaN outside the map; (3,) -> float."""
    def to_numpy(self) -> FloatArray:
        """(N, 4) float64, one row per workspace cube (D = 0 included), map order:
        x, y, z (cube centre, m, world frame), D (0-1); the rows of ``dexspace export``."""
    def to_pandas(self) -> "pandas.DataFrame":
        """``to_numpy()`` as a DataFrame with columns x, y, z (m), D. Needs pandas
        (optional: ``pip install pandas``); ImportError naming it otherwise."""
    def show(self) -> "Viewer":
        """The viewer of this map (the page ``dexspace view`` writes), drawn in a notebook cell."""
    def __len__(self) -> int: ...

class Plan:
    """A path through cube centres, start first."""

    @property
    def path(self) -> FloatArray:
        """(P, 3) cube centres (m)."""
    @property
    def keys(self) -> npt.NDArray[np.int32]: ...
    @property
    def dexterity(self) -> FloatArray:
        """(P,) dexterity of each cube."""
    @property
    def length(self) -> float:
        """Sum of step lengths (m)."""
    @property
    def nodes(self) -> int:
        """Cubes on the path, start and goal included."""
    @property
    def cost(self) -> float: ...
    @property
    def expanded(self) -> int: ...
    @property
    def mean_dexterity(self) -> float: ...
    @property
    def min_dexterity(self) -> float: ...
    def to_numpy(self) -> FloatArray:
        """(P, 4) float64: x, y, z (cube centre, m, world frame), D (0-1), start first;
        the rows of ``dexspace plan --out``."""
    def show(self) -> "Viewer":
        """The viewer of the map planned on with this path drawn over it."""
    def __len__(self) -> int: ...

class Trajectory:
    """Joint-space samples along a path, each verified by FK."""

    @property
    def s(self) -> FloatArray:
        """(S,) arc length (m)."""
    @property
    def q(self) -> FloatArray:
        """(S, source_dof) every joint of the robot file; locked joints at their lock value."""
    @property
    def q_free(self) -> FloatArray:
        """(S, dof) the free joints."""
    @property
    def positions(self) -> FloatArray:
        """(S, 3) tool positions (m)."""
    @property
    def rotations(self) -> FloatArray:
        """(S, 3, 3) tool attitudes."""
    @property
    def followed(self) -> bool: ...
    @property
    def failure(self) -> Optional[str]: ...
    @property
    def length(self) -> float: ...
    @property
    def max_position_error(self) -> float: ...
    @property
    def max_orientation_error(self) -> float: ...
    @property
    def max_joint_jump(self) -> float: ...
    @property
    def clearance(self) -> Optional[Dict[str, Any]]:
        """The collision check: ``min_gap`` (m), ``sample``, ``s`` (m), ``pair``,
        ``certified``, ``swept_lower_bound`` (m), ``evaluations``; None when nothing
        was checked."""
    @property
    def solver(self) -> Literal["analytic", "numeric"]: ...
    @property
    def waypoint_samples(self) -> List[int]: ...
    def to_joint_trajectory(
        self,
        *,
        max_joint_speed: Optional[float] = None,
        max_joint_acceleration: Optional[float] = None,
    ) -> Dict[str, Any]:
        """A ROS ``trajectory_msgs/JointTrajectory`` dict, as ``dexspace follow --out traj.json``
        writes it: ``header``, ``joint_names`` (every joint of the robot file) and
        ``points`` (``positions`` rad or m, ``velocities`` rad/s or m/s, ``accelerations``,
        ``effort``, ``time_from_start`` {sec, nanosec}). Timed under ``max_joint_speed``
        (rad/s) and ``max_joint_acceleration`` (rad/s²) for every joint; by default the
        robot file's limits, else 60°/s and 180°/s²."""
    def show(self) -> "Viewer":
        """The viewer of the map followed on with the arm drawn along this trajectory."""
    def __len__(self) -> int: ...

class Tolerance:
    """Which failures (joint × instant) a trajectory survives: one cell per failing joint
    and instant, each decided as ``recover`` decides it (docs/tolerance.md)."""

    @property
    def surviving_fraction(self) -> float:
        """Recoverable cells over all cells (0-1)."""
    @property
    def survived(self) -> int:
        """Recoverable cells."""
    @property
    def summary(self) -> Dict[str, Any]:
        """The summary ``dexspace tolerance --json`` prints: ``cells``, ``survived``,
        ``surviving_fraction``, ``length`` (m), ``goal`` (m), ``joints`` (per joint),
        ``worst_unrecoverable``, ``largest_extra`` (cells; lock values in rad / m)."""
    def to_numpy(self) -> FloatArray:
        """(N, 8) float64 in the scan's order (joint-major): joint (1-based), sample, s
        (path fraction 0-1), lock_value (rad / m), recoverable (0 / 1), length (m),
        extra (m), min_dexterity; NaN where a cell has no value."""
    def to_pandas(self) -> "pandas.DataFrame":
        """The cells with the CSV's columns (joint, name, sample, s, lock_value in rad / m,
        recoverable, reason, length, extra, min_dexterity). Needs pandas (optional)."""
    def __len__(self) -> int: ...

class Viewer:
    """A viewer page; a notebook draws it in the cell (an iframe ``srcdoc``: no server,
    no network)."""

    @property
    def html(self) -> str:
        """The self-contained page (three.js and the data inlined), as ``dexspace view`` writes it."""
    @property
    def title(self) -> str:
        """The page's heading, e.g. ``paper-7r, joint 6 locked at 149°``."""
    def save(self, path: Union[str, "PathLike[str]"]) -> None:
        """Writes the page (.html) atomically, over any file already there."""
    def _repr_html_(self) -> str:
        """The page in an iframe (``srcdoc``, 100 % wide, 600 px high)."""

def plan(
    m: DexterityMap,
    start: ArrayLike,
    goal: ArrayLike,
    cost: Literal["plain", "paper-a", "paper-b"] = "paper-a",
    lam: Optional[float] = None,
    k: Optional[float] = None,
    *,
    q_in: Literal["cost", "priority"] = "cost",
    search: Literal["astar", "greedy"] = "astar",
    collision: Optional[CollisionMode] = None,
    scene: Optional[Union[str, "PathLike[str]"]] = None,
    floor: Optional[float] = None,
) -> Optional[Plan]:
    """Plans from ``start`` to ``goal`` (m) through ``m``; None when there is no path.
    ``lam`` (voxel lengths) and ``k`` default to the CLI's 0.25 and 0.25. ``scene`` and
    ``floor`` block the cubes whose centre lies inside an obstacle grown by its margin,
    as ``plan --scene --floor`` does (``collision="none"`` or ``"self"`` ignores them)."""

def follow(
    robot: Robot,
    m: DexterityMap,
    p: Union[Plan, ArrayLike],
    attitude: Union[Literal["best"], ArrayLike, None] = None,
    *,
    step: float = 0.01,
    max_jump: Optional[float] = None,
    seed: int = 1,
    partial: bool = False,
    ik: Literal["auto", "analytic", "numeric"] = "auto",
    collision: Optional[CollisionMode] = None,
    scene: Optional[Union[str, "PathLike[str]"]] = None,
    floor: Optional[float] = None,
    srdf: Optional[Union[str, "PathLike[str]"]] = None,
) -> Optional[Trajectory]:
    """Follows ``p`` with ``robot`` (the model ``m`` was built for, or the healthy robot
    it was locked from). ``attitude``: "best" (also None, the
    default) or a 3×3 rotation. None when the arm cannot follow (``partial=True``: the part it can).
    ``ik``: "auto" (every analytic solution where the chain has a closed form, else
    warm-started LM), "analytic" (also the 1-D search; ValueError where the chain does
    not decompose) or "numeric"; ``Trajectory.solver`` says which tracked it.
    ``collision``, ``scene``, ``floor``, ``srdf``: as ``follow --collision --scene --floor
    --srdf``, every sample and the motion between samples are checked (a robot without
    geometry and no ``collision`` mode checks nothing); ``Trajectory.clearance`` reports it."""

def view(
    m: DexterityMap,
    plans: Union[Sequence[Union[Plan, ArrayLike]], Mapping[str, Union[Plan, ArrayLike]], None] = None,
    trajectory: Optional[Trajectory] = None,
    *,
    title: Optional[str] = None,
    scene: Optional[str] = None,
    floor: Optional[float] = None,
) -> Viewer:
    """The viewer of ``m`` (the page ``dexspace view`` writes) with ``plans`` drawn over
    it (Plans or (P, 3) points in m; a dict names them), the arm along ``trajectory``
    (of the map's arm), and the obstacles of the TOML scene file ``scene`` and of a floor
    at height ``floor`` (m, world frame; docs/collision.md), as ``view --scene --floor``
    draws them. A notebook draws it in the cell; ``.html`` is the page."""

def recover(
    robot: Robot,
    q: ArrayLike,
    fail: Union[int, str],
    goal: Tuple[float, float, float],
    goal_attitude: Optional[ArrayLike] = None,
    *,
    voxel: float = 1.0,
    attitudes: str = "euler:72",
    k: Optional[float] = None,
    step: float = 0.01,
    seed: int = 1,
    collision: Optional[CollisionMode] = None,
    scene: Optional[Union[str, "PathLike[str]"]] = None,
    floor: Optional[float] = None,
    srdf: Optional[Union[str, "PathLike[str]"]] = None,
) -> Optional[Trajectory]:
    """Joint ``fail`` (1-based number or name) fails where the arm stands at ``q`` (every
    joint of the robot file, rad / m) and locks at ``q[fail]``. Returns the locked arm's
    trajectory from ``q`` itself (its first sample) to ``goal`` (m) with ``goal_attitude``
    (3×3; default the tool's attitude at ``q``), planned over the degraded dexterity decided
    per cube on first use; None when the failure cannot be recovered from. ``collision``,
    ``scene``, ``floor``, ``srdf``: the collision checks of every sample and of the motion
    between samples, as ``recover --collision --scene --floor --srdf``."""

def tolerance(
    robot: Robot,
    trajectory: Union[str, "PathLike[str]", Trajectory, ArrayLike],
    goal: Optional[Tuple[float, float, float]] = None,
    goal_attitude: Optional[ArrayLike] = None,
    *,
    every: Optional[int] = None,
    joints: Optional[Sequence[Union[int, str]]] = None,
    voxel: float = 1.0,
    attitudes: str = "euler:72",
    k: Optional[float] = None,
    step: float = 0.01,
    seed: int = 1,
    collision: Optional[CollisionMode] = None,
    scene: Optional[Union[str, "PathLike[str]"]] = None,
    floor: Optional[float] = None,
    srdf: Optional[Union[str, "PathLike[str]"]] = None,
) -> Tolerance:
    """Every joint of ``robot`` (or of ``joints``: 1-based numbers or names) failing at each
    instant of ``trajectory`` (a CSV as ``follow`` writes it, a ``Trajectory``, or an
    (S, source_dof) array of configurations in rad / m), each recovered as ``recover``
    would to ``goal`` (m) with ``goal_attitude`` (3×3), by default the last row's pose.
    ``every``: an instant every N rows (default at most 100, evenly spread). ``collision``,
    ``scene``, ``floor``, ``srdf``: the recoveries' collision checks, as ``tolerance
    --collision --scene --floor --srdf``."""
def survey(
    robot: Robot,
    *,
    angles: int = 4,
    voxel: float = 1.5,
    attitudes: str = "uniform:64",
    samples: int = 200_000,
    seed: int = 1,
    pairs: bool = False,
) -> Dict[str, Any]:
    """What every single failure costs ``robot`` (each free joint locked in turn at the
    midpoints of ``angles`` equal bins of its limits), or with ``pairs=True`` every double
    failure (each pair of joints at ``angles`` × ``angles`` values), as ``dexspace survey``
    computes it: a dict of the settings, ``healthy_mean_dexterity`` and ``cases`` (one per
    case: its lock(s), ``mean_dexterity``, ``volume_m3``, ``cubes``); ``pairs`` adds, per
    joint pair, the grid of mean D (docs/survey.md)."""
