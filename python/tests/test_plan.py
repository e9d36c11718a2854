"""Planning and following on the paper's scenario."""

import math

import numpy as np
import pytest

import dexspace as ds
from conftest import PAPER_GOAL, PAPER_START


def test_plain_astar_length_is_5_plus_4_root_2(paper_map):
    # Start (0, 6, -3) to goal (0, -3, 1): displacement (0, -9, 4) cubes, so the shortest
    # 26-connected path is 4 diagonal steps in the y-z plane and 5 straight ones.
    p = ds.plan(paper_map, PAPER_START, PAPER_GOAL, cost="plain")
    assert p is not None
    assert p.length == pytest.approx(5 + 4 * math.sqrt(2), abs=1e-9)
    assert p.nodes == 10 and p.path.shape == (10, 3) and p.dexterity.shape == (10,)
    np.testing.assert_array_equal(p.path[0], PAPER_START)
    np.testing.assert_array_equal(p.path[-1], PAPER_GOAL)
    steps = np.linalg.norm(np.diff(p.path, axis=0), axis=1)
    assert p.length == pytest.approx(steps.sum())
    np.testing.assert_array_equal(p.dexterity, paper_map.query(p.path))


def test_improved_plan_keeps_to_dexterous_cubes(paper_map):
    plain = ds.plan(paper_map, PAPER_START, PAPER_GOAL, cost="plain")
    improved = ds.plan(paper_map, PAPER_START, PAPER_GOAL)  # paper-a, λ = k = 0.25
    assert improved is not None
    assert improved.length >= plain.length - 1e-12
    assert improved.min_dexterity >= 0.25  # reading A forbids cubes with D < k
    assert improved.mean_dexterity >= plain.mean_dexterity
    strict = ds.plan(paper_map, PAPER_START, PAPER_GOAL, cost="paper-a", lam=0.25, k=0.3)
    assert strict is None or strict.min_dexterity >= 0.3


def test_follow_every_sample_fk_equals_its_position(arm, failed, paper_map):
    p = ds.plan(paper_map, PAPER_START, PAPER_GOAL)
    t = ds.follow(failed, paper_map, p, attitude="best")
    assert t is not None and t.followed and t.failure is None
    S = len(t)
    assert t.s.shape == (S,) and t.positions.shape == (S, 3)
    assert t.q.shape == (S, 7) and t.q_free.shape == (S, 6)
    assert np.all(np.diff(t.s) > 0)
    assert t.s[-1] == pytest.approx(p.length)
    # Joint 6 sits at its lock value in every sample.
    np.testing.assert_array_equal(t.q[:, 5], math.radians(149))
    # The healthy arm's FK of the full joint vectors (independent of the locked model).
    T = arm.fk(t.q)
    np.testing.assert_allclose(T[:, :3, 3], t.positions, atol=1e-6)
    np.testing.assert_allclose(T[:, :3, :3], t.rotations, atol=1e-6)
    # Waypoints are the plan's cube centres.
    np.testing.assert_allclose(t.positions[t.waypoint_samples], p.path, atol=1e-12)
    # The healthy arm may be given instead: the map's locks are applied to it.
    again = ds.follow(arm, paper_map, p)
    np.testing.assert_array_equal(again.q, t.q)


def test_follow_with_an_unreachable_attitude_is_none(failed, paper_map):
    path = np.array([[0.0, 0.0, 20.0], [0.0, 0.0, 21.0]])  # not in the map either
    with pytest.raises(ValueError, match="not in a workspace cube"):
        ds.follow(failed, paper_map, path)
    p = ds.plan(paper_map, PAPER_START, PAPER_GOAL, cost="plain")
    # Plain A* crosses cubes of D = 0: no attitude at all is reachable there.
    assert p.min_dexterity == 0.0
    assert ds.follow(failed, paper_map, p) is None
    partial = ds.follow(failed, paper_map, p, partial=True)
    assert partial is not None and not partial.followed and partial.failure


def test_follow_takes_the_solver_of_the_cli(arm, failed, paper_map):
    # Joint 6 locked: a closed form, which auto and analytic track with; LM when asked.
    p = ds.plan(paper_map, PAPER_START, PAPER_GOAL)
    auto = ds.follow(failed, paper_map, p)
    assert auto.solver == "analytic"
    numeric = ds.follow(failed, paper_map, p, ik="numeric")
    assert numeric is not None and numeric.followed and numeric.solver == "numeric"
    # Both end at the goal; the healthy arm's FK checks the numeric joints.
    np.testing.assert_allclose(numeric.positions[-1], auto.positions[-1], atol=1e-9)
    T = arm.fk(numeric.q)
    np.testing.assert_allclose(T[:, :3, 3], numeric.positions, atol=1e-6)
    with pytest.raises(ValueError, match="ik `lm`: expected auto, analytic or numeric"):
        ds.follow(failed, paper_map, p, ik="lm")


def test_follow_analytic_needs_a_chain_that_decomposes():
    # Joint 6 locked at 0: axes 5 and 7 parallel, no decomposition.
    arm = ds.Robot.load("paper-7r")
    degenerate = arm.lock({6: 0.0})
    m = ds.DexterityMap.build(degenerate, voxel=4.0, attitudes="uniform:4", samples=2_000, seed=1, ik="numeric")
    with pytest.raises(ValueError, match='ik="analytic"'):
        ds.follow(degenerate, m, np.array([[0.0, 0.0, 8.0]]), ik="analytic")
