# SPDX-License-Identifier: GPL-3.0-or-later
"""Quality figures of the four skinning methods on a capped cylinder with
two bones (plain Python, no Blender): volume kept under twist, bulge and
collapse at a bend. tests/python/test_quality.py asserts their orderings;
run this file to print the table in README.md:

    python3 benchmarks/quality.py [--addons build/addons]
"""

import argparse
import math
import os
import sys

import numpy as np

RADIUS = 0.25
LENGTH = 2.0
METHODS = ("LBS", "DQS", "BLEND", "COR")


def cylinder(rings=60, segments=32):
    """A closed, outward-facing tube along +Y, y in [0, LENGTH], with cap
    centres; weights blend bone 0 into bone 1 across the joint at y = 1
    (smoothstep over y in [0.6, 1.4]). Returns positions, triangles,
    (V,2) bone indices and weights."""
    ys = np.linspace(0.0, LENGTH, rings)
    a = np.linspace(0.0, 2 * math.pi, segments, endpoint=False)
    ring = np.stack([RADIUS * np.cos(a), np.zeros_like(a), RADIUS * np.sin(a)], axis=1)
    positions = np.concatenate([ring + [0.0, y, 0.0] for y in ys]
                               + [[[0.0, 0.0, 0.0]], [[0.0, LENGTH, 0.0]]])
    tris = []
    for r in range(rings - 1):
        for s in range(segments):
            i0, i1 = r * segments + s, r * segments + (s + 1) % segments
            j0, j1 = i0 + segments, i1 + segments
            tris += [(i0, j0, i1), (i1, j0, j1)]
    bottom, top = rings * segments, rings * segments + 1
    last = (rings - 1) * segments
    for s in range(segments):
        tris.append((bottom, s, (s + 1) % segments))
        tris.append((top, last + (s + 1) % segments, last + s))
    u = np.clip((positions[:, 1] - 0.6) / 0.8, 0.0, 1.0)
    w1 = u * u * (3 - 2 * u)
    indices = np.tile(np.array([0, 1], dtype=np.int32), (len(positions), 1))
    weights = np.stack([1.0 - w1, w1], axis=1).astype(np.float32)
    return positions.astype(np.float32), np.array(tris, dtype=np.int32), indices, weights


def rotation(angle, axis, pivot):
    axis = np.asarray(axis, dtype=np.float64) / np.linalg.norm(axis)
    x, y, z = axis
    c, s = math.cos(angle), math.sin(angle)
    r = np.array([[c + x * x * (1 - c), x * y * (1 - c) - z * s, x * z * (1 - c) + y * s],
                  [y * x * (1 - c) + z * s, c + y * y * (1 - c), y * z * (1 - c) - x * s],
                  [z * x * (1 - c) - y * s, z * y * (1 - c) + x * s, c + z * z * (1 - c)]])
    m = np.eye(4)
    m[:3, :3] = r
    m[:3, 3] = np.asarray(pivot) - r @ np.asarray(pivot)
    return m


def skin_all(pose):
    """{method: (V,3) positions} for bone 1 posed by the 4x4 `pose`."""
    import skinkit.core as sk
    positions, tris, indices, weights = cylinder()
    matrices = np.stack([np.eye(4), pose])
    out = {}
    for m in METHODS:
        out[m] = sk.deform(m, positions, matrices, indices, weights, triangles=tris,
                           blend_factors=np.full(len(positions), 0.5, dtype=np.float32))
    return positions, tris, out


def twist_volume(degrees):
    """{method: deformed volume / rest volume} with bone 1 twisted about the
    cylinder's axis."""
    from skinkit.core import measure
    positions, tris, out = skin_all(rotation(math.radians(degrees), (0, 1, 0), (0, 1, 0)))
    rest = measure.volume(positions, tris)
    return {m: measure.volume(p, tris) / rest for m, p in out.items()}


def _distance_to_segment(p, a, b):
    ab = b - a
    t = np.clip(((p - a) @ ab) / (ab @ ab), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[:, None] * ab), axis=1)


def bend_radius_change(degrees):
    """{method: (bulge, collapse)}: the largest distance beyond the rest
    radius from the posed bones (the outside of the elbow), and the largest
    distance inside it (the inside), as fractions of the radius, with bone 1
    bent about X at the joint. Cap centres are left out."""
    pose = rotation(math.radians(degrees), (1, 0, 0), (0, 1, 0))
    positions, _, out = skin_all(pose)
    joint = np.array([0.0, 1.0, 0.0])
    tip = (pose @ [0.0, LENGTH, 0.0, 1.0])[:3]
    result = {}
    for m, p in out.items():
        p = p[:-2].astype(np.float64)
        d = np.minimum(_distance_to_segment(p, np.zeros(3), joint),
                       _distance_to_segment(p, joint, tip))
        result[m] = (float((d.max() - RADIUS) / RADIUS), float((RADIUS - d.min()) / RADIUS))
    return result


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--addons", default=os.path.join(os.path.dirname(__file__), "..", "build",
                                                    "addons"))
    args = p.parse_args()
    sys.path.insert(0, os.path.abspath(args.addons))
    print("| figure | " + " | ".join(m if m != "BLEND" else "BLEND 0.5" for m in METHODS) + " |")
    print("|---|" + "---|" * len(METHODS))
    for deg in (90, 180):
        v = twist_volume(deg)
        print("| volume / rest, twist %d° | " % deg
              + " | ".join("%.3f" % v[m] for m in METHODS) + " |")
    b = bend_radius_change(90)
    print("| bulge beyond radius, bend 90° | " + " | ".join("%.1f%%" % (100 * b[m][0])
                                                           for m in METHODS) + " |")
    print("| collapse inside radius, bend 90° | " + " | ".join("%.1f%%" % (100 * b[m][1])
                                                              for m in METHODS) + " |")


if __name__ == "__main__":
    main()
