# SPDX-License-Identifier: GPL-3.0-or-later
"""Per-frame cost of pose-space correctives, plain Python (no Blender): 20
correctives on a 50k-vertex mesh, each driven by 2 bones through its own
Gaussian RBF, evaluated at a pose and applied to the rest shape in one
product, as the live deformer does before skinning.

    python3 benchmarks/correctives.py [--addons build/addons] [--vertices 50000] [--count 20]
"""

import argparse
import os
import sys
import time

import numpy as np


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--addons", default=os.path.join(os.path.dirname(__file__), "..", "build",
                                                    "addons"))
    p.add_argument("--vertices", type=int, default=50000)
    p.add_argument("--count", type=int, default=20)
    p.add_argument("--frames", type=int, default=200)
    args = p.parse_args()
    sys.path.insert(0, os.path.abspath(args.addons))
    from skinkit.core import psd
    rng = np.random.default_rng(1)
    rest = rng.normal(size=(args.vertices, 3)).astype(np.float32)
    deltas = (0.01 * rng.normal(size=(args.count, args.vertices, 3))).astype(np.float32)

    def random_rotations(n):
        q = rng.normal(size=(n, 4))
        q[:, 0] = np.abs(q[:, 0]) + 2.0
        return q / np.linalg.norm(q, axis=1, keepdims=True)

    rbfs = [psd.RBF(random_rotations(2)[None], np.ones((1, 1))) for _ in range(args.count)]
    out = np.empty_like(rest)
    poses = [random_rotations(2) for _ in range(args.frames)]
    start = time.perf_counter()
    for pose in poses:
        w = np.array([rbf(pose)[0] for rbf in rbfs])
        psd.apply(deltas, w, rest, out=out)
    per_frame = (time.perf_counter() - start) / args.frames
    print("%d correctives on %d vertices: %.3f ms per frame (RBF weights + applying the deltas)"
          % (args.count, args.vertices, 1000 * per_frame))


if __name__ == "__main__":
    main()
