# SPDX-License-Identifier: GPL-3.0-or-later
"""Subdivision of a deforming cage per frame: SkinKit's OpenSubdiv stencils
(built once) against Blender's Subdivision Surface modifier re-evaluating
the same cage, same run.

    BLENDER_USER_SCRIPTS=build blender -b --factory-startup -noaudio --addons skinkit \\
        --python benchmarks/subdivision.py -- [--vertices 10000] [--levels 2] [--frames 30]
"""

import argparse
import os
import sys
import time

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import scenes  # noqa: E402


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser(prog="subdivision")
    p.add_argument("--vertices", type=int, default=10000)
    p.add_argument("--levels", type=int, default=2)
    p.add_argument("--frames", type=int, default=30)
    args = p.parse_args(argv)
    from skinkit.blender.features.bake import bake
    obj = scenes.tube("Cage", args.vertices, 64, 10.0)
    rest = np.empty(len(obj.data.vertices) * 3, dtype=np.float32)
    obj.data.vertices.foreach_get("co", rest)
    rest = rest.reshape(-1, 3)
    start = time.perf_counter()
    sub = bake.subdivider(obj, args.levels)
    build = time.perf_counter() - start
    cages = [rest + 0.01 * np.sin(rest * (1 + f)) for f in range(args.frames)]
    out = np.empty((sub.num_vertices, 3), dtype=np.float32)
    start = time.perf_counter()
    for c in cages:
        sub.apply(c, out)
    ours = (time.perf_counter() - start) / args.frames
    mod = obj.modifiers.new("Subsurf", 'SUBSURF')
    mod.levels = args.levels
    mod.use_limit_surface = False
    times = []
    for c in cages:
        obj.data.vertices.foreach_set("co", c.astype(np.float32).reshape(-1))
        obj.data.update()
        t = time.perf_counter()
        obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data.vertices
        times.append(time.perf_counter() - t)
    theirs = float(np.median(times[2:]))
    print("Blender %s: cage %d vertices -> %d at level %d: stencils built in %.3f s; per frame "
          "SkinKit stencils %.2f ms, Blender's Subdivision Surface %.2f ms (%.1fx)"
          % (bpy.app.version_string, len(rest), sub.num_vertices, args.levels, build, 1e3 * ours,
             1e3 * theirs, theirs / ours))


main()
