"""Independent distances for tests/external/collision_oracle.rs: coal 3.0.3 (the
successor of FCL), with its GJK run to a tolerance of 1e-12.

stdin: one JSON case per line, {"a": SHAPE, "pa": POSE, "b": SHAPE, "pb": POSE};
SHAPE is {"kind": "sphere|capsule|box|cylinder|convex|halfspace", ...} with
radius, length (full, along z), size (full), points; POSE is 12 numbers, the
rotation matrix row by row then the translation. A half-space is z <= 0 in its
own frame. stdout: one line per case, the signed distance (negative: overlap)."""

import json
import sys

import coal
import numpy as np


def shape(s):
    k = s["kind"]
    if k == "sphere":
        return coal.Sphere(s["radius"])
    if k == "capsule":
        return coal.Capsule(s["radius"], s["length"])
    if k == "box":
        return coal.Box(*s["size"])
    if k == "cylinder":
        return coal.Cylinder(s["radius"], s["length"])
    if k == "convex":
        pts = coal.StdVec_Vec3s()
        for p in s["points"]:
            pts.append(np.array(p, dtype=float))
        return coal.Convex.convexHull(pts, False, None)
    if k == "halfspace":
        return coal.Halfspace(np.array([0.0, 0.0, 1.0]), 0.0)
    raise SystemExit(f"unknown kind {k}")


def pose(p):
    r = np.array(p[:9], dtype=float).reshape(3, 3)
    return coal.Transform3s(r, np.array(p[9:12], dtype=float))


def main():
    req = coal.DistanceRequest()
    # 1e-12: tighter tolerances stop coal's GJK on rounding, not on convergence
    # (at 1e-15 a cylinder pair drifts by 7e-7 from its 1e-12 and 1e-9 values).
    req.gjk_tolerance = 1e-12
    req.gjk_max_iterations = 100000
    out = []
    for line in sys.stdin:
        if not line.strip():
            continue
        c = json.loads(line)
        d = coal.distance(shape(c["a"]), pose(c["pa"]), shape(c["b"]), pose(c["pb"]), req, coal.DistanceResult())
        out.append(repr(float(d)))
    print("\n".join(out))


main()
