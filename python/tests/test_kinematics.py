"""Robot loading, FK against hand-derived poses, locking, IK round trips."""

import math

import numpy as np
import pytest

import dexspace as ds
from conftest import ROOT

# A planar 3R arm (standard DH, links 1.0, 0.8, 0.5 m) with a prismatic joint along the
# last z axis: by hand, x = Σ a_i cos(θ1+…+θi), y = Σ a_i sin(θ1+…+θi), z = d4 + q4 and
# R = Rz(θ1 + θ2 + θ3).
PLANAR = """
name = "planar-3rp"
convention = "standard-dh"
[[joints]]
name = "shoulder"
a = 1.0
alpha = 0.0
d = 0.0
theta = 0.0
[[joints]]
name = "elbow"
a = 0.8
alpha = 0.0
d = 0.0
theta = 0.0
[[joints]]
name = "wrist"
a = 0.5
alpha = 0.0
d = 0.0
theta = 0.0
[[joints]]
name = "slide"
type = "prismatic"
a = 0.0
alpha = 0.0
d = 0.2
theta = 0.0
limits = [0.0, 0.5]
"""


def planar_pose(q):
    t1, t2, t3, s = q
    c1, c12, c123 = t1, t1 + t2, t1 + t2 + t3
    x = 1.0 * math.cos(c1) + 0.8 * math.cos(c12) + 0.5 * math.cos(c123)
    y = 1.0 * math.sin(c1) + 0.8 * math.sin(c12) + 0.5 * math.sin(c123)
    T = np.eye(4)
    T[:2, :2] = [[math.cos(c123), -math.sin(c123)], [math.sin(c123), math.cos(c123)]]
    T[:3, 3] = [x, y, 0.2 + s]
    return T


@pytest.fixture(scope="module")
def planar(tmp_path_factory):
    path = tmp_path_factory.mktemp("robots") / "planar.toml"
    path.write_text(PLANAR)
    return ds.Robot.load(path)


def test_paper_arm_description(arm):
    assert arm.name == "paper-7r"
    assert arm.dof == 7 and arm.source_dof == 7
    assert arm.joint_names == [f"j{i}" for i in range(1, 8)]
    assert arm.joint_numbers == list(range(1, 8))
    assert arm.limits.shape == (7, 2)
    np.testing.assert_allclose(arm.limits, [[-math.pi, math.pi]] * 7)
    assert arm.locks == {}
    assert "paper-7r" in ds.BUILTIN_ROBOTS


def test_paper_arm_initial_configuration_is_straight_up(arm):
    # Table 1 with θ = (0, 90, 0, 0, 0, 90, 0)°: the booms stand vertical, the tool is
    # 0.5 + 0.5 + 0.5 m off the axis and 0.6 + 0.5 + 5 + 5 + 0.1 m up (derived in
    # docs/conventions.md), with the world's orientation.
    q = np.radians([0, 90, 0, 0, 0, 90, 0])
    np.testing.assert_allclose(arm.configurations["initial"], q)
    T = arm.fk(q)
    assert T.shape == (4, 4) and T.dtype == np.float64
    np.testing.assert_allclose(T[:3, 3], [1.5, 0.0, 11.2], atol=1e-12)
    np.testing.assert_allclose(T[:3, :3], np.eye(3), atol=1e-12)
    np.testing.assert_array_equal(T[3], [0, 0, 0, 1])


def test_paper_arm_published_check_value(arm):
    # The check value of the FK issue: θ = (10, 110, 30, 40, 50, 150, 70)°.
    T = arm.fk(np.radians([10, 110, 30, 40, 50, 150, 70]))
    np.testing.assert_allclose(T[:3, 3], [1.164517, -8.129561, 7.232651], atol=2e-6)
    np.testing.assert_allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-12)


def test_planar_fk_matches_hand_derivation(planar):
    assert planar.dof == 4
    assert planar.prismatic == [False, False, False, True]
    rng = np.random.default_rng(7)
    lo, hi = planar.limits[:, 0], planar.limits[:, 1]
    Q = rng.uniform(lo, hi, size=(50, 4))
    batch = planar.fk(Q)
    assert batch.shape == (50, 4, 4)
    for q, T in zip(Q, batch):
        np.testing.assert_allclose(T, planar_pose(q), atol=1e-12)
        np.testing.assert_array_equal(planar.fk(q), T)


def test_fk_accepts_lists_and_large_batches(planar):
    np.testing.assert_allclose(planar.fk([0.0, 0.0, 0.0, 0.1]), planar_pose([0, 0, 0, 0.1]), atol=1e-12)
    Q = np.tile([0.3, -0.2, 0.1, 0.25], (5000, 1))  # past the parallel threshold
    batch = planar.fk(Q)
    np.testing.assert_allclose(batch, np.broadcast_to(planar_pose(Q[0]), (5000, 4, 4)), atol=1e-12)


def test_lock_by_number_and_name_merges_the_joint(arm, failed):
    by_name = arm.lock({"j6": math.radians(149)})
    assert failed.dof == by_name.dof == 6
    assert failed.source_dof == 7
    assert failed.joint_numbers == [1, 2, 3, 4, 5, 7]
    assert failed.locks == pytest.approx({6: math.radians(149)})
    # The locked arm at q equals the healthy arm at q with joint 6 inserted.
    rng = np.random.default_rng(1)
    for q in rng.uniform(-math.pi, math.pi, size=(20, 6)):
        full = failed.expand(q)
        np.testing.assert_array_equal(full, np.insert(q, 5, math.radians(149)))
        np.testing.assert_allclose(failed.fk(q), arm.fk(full), atol=1e-12)
        np.testing.assert_allclose(by_name.fk(q), failed.fk(q), atol=0)


def test_ik_round_trip(failed):
    rng = np.random.default_rng(11)
    lo, hi = failed.limits[:, 0], failed.limits[:, 1]
    Q = rng.uniform(lo, hi, size=(10, failed.dof))
    for q in Q:
        T = failed.fk(q)
        sol = failed.ik(T, seed=5)
        assert sol is not None and sol.shape == (failed.dof,)
        np.testing.assert_allclose(failed.fk(sol), T, atol=2e-6)
        # Warm-started from the answer, the solver returns it (to its tolerance).
        warm = failed.ik(T, q0=q)
        np.testing.assert_allclose(failed.fk(warm), T, atol=2e-6)


def test_ik_unreachable_is_none(failed):
    T = np.eye(4)
    T[:3, 3] = [100.0, 0.0, 0.0]  # far beyond the 11.8 m reach
    assert failed.ik(T) is None


def test_ik_batch_rows_and_nan(failed):
    rng = np.random.default_rng(2)
    Q = rng.uniform(failed.limits[:, 0], failed.limits[:, 1], size=(6, failed.dof))
    Ts = failed.fk(Q)
    Ts[2, :3, 3] = [0.0, 0.0, 50.0]
    out = failed.ik_batch(Ts, seed=9)
    assert out.shape == (6, failed.dof)
    assert np.isnan(out[2]).all()
    for i in [0, 1, 3, 4, 5]:
        np.testing.assert_allclose(failed.fk(out[i]), Ts[i], atol=2e-6)
        # Row i is ik(Ts[i], seed=seed + i).
        np.testing.assert_array_equal(out[i], failed.ik(Ts[i], seed=9 + i))
    seeded = failed.ik_batch(Ts, q0=Q, seed=9)
    np.testing.assert_allclose(failed.fk(seeded[0]), Ts[0], atol=2e-6)


def test_measures_of_the_optimally_fault_tolerant_planar_3r():
    # Links (√3, √3, 1) at (0°, −120°, −150°), rows x, y: the Jacobian columns are unit
    # vectors 120° apart, so J Jᵀ = 1.5·I, ρ_i = 1/√3 and k = 1/√2 (docs/fault-tolerance.md).
    from conftest import ROOT

    robot = ds.Robot.load(str(ROOT / "robots" / "planar3r-ft.toml"))
    q = np.radians([0.0, -120.0, -150.0])
    m = robot.measures(q, rows="x,y")
    assert m["rows"] == "x,y"
    assert m["manipulability"] == pytest.approx(1.5, abs=1e-12)
    np.testing.assert_allclose(m["relative_manipulability"], [1 / math.sqrt(3)] * 3, atol=1e-12)
    assert m["fault_tolerance"] == pytest.approx(1 / math.sqrt(2), abs=1e-12)
    # Six rows on three joints: no manipulability, ρ undefined.
    full = robot.measures(q)
    assert full["manipulability"] == 0.0 and np.isnan(full["relative_manipulability"]).all()
    with pytest.raises(ValueError, match="rows `x,q`"):
        robot.measures(q, rows="x,q")


def test_measures_identity_on_the_paper_arm(arm):
    # ρ_i² = [I − J⁺J]_ii with J the position rows from central finite differences of fk.
    q = np.radians([10.0, 80.0, -20.0, 30.0, 40.0, 60.0, -15.0])
    h = 1e-6
    J = np.empty((3, 7))
    for i in range(7):
        up, down = q.copy(), q.copy()
        up[i] += h
        down[i] -= h
        J[:, i] = (arm.fk(up)[:3, 3] - arm.fk(down)[:3, 3]) / (2 * h)
    projector = np.eye(7) - np.linalg.pinv(J) @ J
    rho = arm.measures(q, rows="position")["relative_manipulability"]
    np.testing.assert_allclose(rho**2, np.diag(projector), atol=1e-6)


def test_xacro_robot_loads_with_arguments():
    # robots/ur5.urdf.xacro is UR's DH table as xacro macros: the same FK as the
    # built-in ur5 (its TOML DH table) at a configuration chosen by hand.
    xacro = ROOT / "robots" / "ur5.urdf.xacro"
    q = np.radians([10.0, -20.0, 30.0, -40.0, 50.0, 60.0])
    arm = ds.Robot.load(xacro, xacro_args={"prefix": "r1_"})
    assert arm.dof == 6
    np.testing.assert_allclose(arm.fk(q), ds.Robot.load("ur5").fk(q), atol=1e-12)
    with pytest.raises(ValueError, match="apply only to .xacro files"):
        ds.Robot.load("ur5", xacro_args={"prefix": "x"})


def test_urdf_with_a_hand_ends_at_the_hand_unless_a_tip_link_is_given():
    # The Panda as pybullet_data ships it, hand and fingers included (a test fixture):
    # the fingers' mimic joints are not free, the chain ends at panda_hand.
    panda = ROOT / "crates" / "dexspace-cli" / "tests" / "fixtures" / "panda_with_hand.urdf"
    arm = ds.Robot.load(panda)
    assert arm.joint_names == [f"panda_joint{i}" for i in range(1, 8)]
    assert arm.chain.startswith("chain ends at panda_hand: 2 finger branches")
    left = ds.Robot.load(panda, tip_link="panda_leftfinger")
    assert left.dof == 8 and left.chain is None
    flange = ds.Robot.load(panda, base_link="panda_link0", tip_link="panda_link8")
    # The hand is the flange turned -45° about z (panda_hand_joint), at the same point.
    q = np.zeros(7)
    np.testing.assert_allclose(arm.fk(q)[:3, 3], flange.fk(q)[:3, 3], atol=1e-12)
    with pytest.raises(ValueError, match="mimics joint `panda_finger_joint1`"):
        ds.Robot.load(panda, tip_link="panda_rightfinger")
    assert ds.Robot.load("paper-7r").chain is None
