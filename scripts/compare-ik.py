#!/usr/bin/env python3
"""Times another IK solver on the targets of `dexspace bench ik --write-targets FILE`.

    dexspace bench ik --lock 6=149 --ik analytic --write-targets targets.json --json
    python3 scripts/compare-ik.py targets.json [--repeat 5] [--json]

The solver here is EAIK (pip install EAIK==1.2.2 numpy; a C++ solver by subproblem
decomposition, with Python bindings), built from the file's product-of-exponentials
chain (H, P) with the locked joints as its `fixed_axes`. Its time per query is that of
its batched C++ call on one worker thread (the median over --repeat batches, divided by
the number of targets), so Python's per-call overhead is not counted against it.

It also compares the two solvers' answers, target by target:
  - reached: some solution that is not a least-squares one reaches the target by
    EAIK's own forward kinematics (position and orientation tolerances of the file);
  - generating: the target's generating configuration is among its solutions
    (modulo 2π, within GENERATING_TOLERANCE);
  - missing_in_eaik / missing_in_dexspace: solutions (modulo 2π, within the joint limits)
    that one solver returns and the other does not.

To time any other solver, replace `eaik_solver` and `solve` below: the file's format
is in docs/performance.md.
"""

import argparse
import json
import math
import statistics
import sys
import time

import numpy as np

# Two joint vectors closer than this (rad, every joint, modulo 2π) are one solution:
# twice dexspace's merge tolerance of double roots.
SAME_SOLUTION = 2e-6
GENERATING_TOLERANCE = SAME_SOLUTION
# Solutions of the two solvers are matched more loosely: EAIK's own roots are polished
# less (about 1e-9 rad typically, 1e-6 near double roots).
MATCH_TOLERANCE = 1e-5


def wrap(v):
    return (v + math.pi) % (2 * math.pi) - math.pi


def same(a, b, tol):
    return all(abs(wrap(x - y)) <= tol for x, y in zip(a, b))


def in_limits(q, limits):
    """Whether some 2π copy of each angle lies within its limits."""
    for v, (lo, hi) in zip(q, limits):
        k = math.ceil((lo - v) / (2 * math.pi))
        if v + 2 * math.pi * k > hi + 1e-9:
            return False
    return True


def eaik_solver(f):
    from eaik.IK_HP import HPRobot

    h = np.array(f["healthy"]["h"], dtype=float)
    p = np.array(f["healthy"]["p"], dtype=float)
    fixed = [(int(i), float(v)) for i, v in f["fixed_axes"]]
    return HPRobot(h, p, fixed_axes=fixed)


def eaik_poses(f):
    """EAIK's end-effector frame is the world's at q = 0: the targets' rotations
    relative to the tool's rotation there."""
    r0 = np.array(f["healthy"]["tool_rotation"], dtype=float)
    poses = []
    for t in f["targets"]:
        m = np.eye(4)
        m[:3, :3] = np.array(t["rotation"]) @ r0.T
        m[:3, 3] = t["position"]
        poses.append(m)
    return poses


def rotation_distance(a, b):
    c = (np.trace(a.T @ b) - 1) / 2
    return math.acos(max(-1.0, min(1.0, c)))


def compare(f, robot, poses, solutions):
    free = f["free_joints"]
    limits = f["limits"]
    out = dict(reached=0, generating=0, missing_in_eaik=0, missing_in_dexspace=0, targets=len(poses))
    for t, pose, sol in zip(f["targets"], poses, solutions):
        found = []
        for q, ls in zip(sol.Q, sol.is_LS):
            if ls:
                continue
            reach = robot.fwdKin(q)
            dp = np.linalg.norm(reach[:3, 3] - pose[:3, 3])
            dr = rotation_distance(reach[:3, :3], pose[:3, :3])
            if dp <= f["position_tolerance"] and dr <= f["orientation_tolerance"]:
                found.append([float(q[i]) for i in free])
        out["reached"] += bool(found)
        out["generating"] += any(same(q, t["q"], GENERATING_TOLERANCE) for q in found)
        if t["solutions"] is None:
            continue
        ours = t["solutions"]
        theirs = [q for q in found if in_limits(q, limits)]
        out["missing_in_eaik"] += sum(not any(same(a, b, MATCH_TOLERANCE) for b in theirs) for a in ours)
        out["missing_in_dexspace"] += sum(not any(same(a, b, MATCH_TOLERANCE) for b in ours) for a in theirs)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("targets")
    ap.add_argument("--repeat", type=int, default=5, help="timed batches (default 5)")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    a = ap.parse_args()
    with open(a.targets) as fh:
        f = json.load(fh)
    if any(k != "revolute" for k in f["healthy"]["kinds"]):
        sys.exit(f"{a.targets}: EAIK takes revolute joints only")
    robot = eaik_solver(f)
    result = dict(solver="EAIK", robot=f["robot"], family=robot.getKinematicFamily())
    if not robot.hasKnownDecomposition():
        result.update(known_decomposition=False)
        print(json.dumps(result) if a.json else f"EAIK has no decomposition for {f['robot']} ({result['family']})")
        return
    poses = eaik_poses(f)
    times = []
    for _ in range(max(1, a.repeat)):
        start = time.perf_counter()
        solutions = robot.IK_batched(poses, num_worker_threads=1)
        times.append((time.perf_counter() - start) / len(poses) * 1e6)
    result.update(known_decomposition=True, per_query_us=statistics.median(times))
    result.update(compare(f, robot, poses, solutions))
    if a.json:
        print(json.dumps(result))
    else:
        n = result["targets"]
        print(f"EAIK on {f['robot']} ({result['family']}): {result['per_query_us']:.2f} µs per query (batched, one thread)")
        print(f"reached {result['reached']}/{n}, generating q among the solutions {result['generating']}/{n}")
        print(f"solutions dexspace has and EAIK lacks: {result['missing_in_eaik']}; EAIK has and dexspace lacks: {result['missing_in_dexspace']}")


if __name__ == "__main__":
    main()
