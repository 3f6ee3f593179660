# SPDX-License-Identifier: GPL-3.0-or-later
"""The main job: bake a fixture with SkinKit's LBS and DQS side by side in
background mode, print per-frame figures, and time it against Blender's own
Armature modifier in the same run.

    blender -b FILE.blend --addons skinkit --python scripts/bake_compare.py -- \
        [--object NAME] [--frames A-B] [--out DIR]

Writes OUT/<object>_LBS.pc2 and OUT/<object>_DQS.pc2 (Mesh Cache modifier format).
"""

import argparse
import os
import sys
import time

import bpy
import numpy as np

from skinkit.blender.features.bake import bake
from skinkit.core import measure, point_cache


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser(prog="bake_compare")
    p.add_argument("--object", help="mesh object (default: every mesh with an Armature modifier)")
    p.add_argument("--frames", help="A-B (default: the scene's range)")
    p.add_argument("--out", default=os.path.join("build", "bake"), help="output folder")
    return p.parse_args(argv)


def triangles(obj):
    mesh = obj.data
    mesh.calc_loop_triangles()
    tris = np.empty(len(mesh.loop_triangles) * 3, dtype=np.int32)
    mesh.loop_triangles.foreach_get("vertices", tris)
    return tris.reshape(-1, 3)


def blender_route(obj, frames, preserve_volume):
    """Positions per frame from Blender's own Armature modifier, and the time
    it took (frame_set + evaluated mesh read, as a script-based bake does)."""
    mod = next(m for m in obj.modifiers if m.type == 'ARMATURE')
    saved = (mod.show_viewport, mod.use_deform_preserve_volume)
    mod.show_viewport, mod.use_deform_preserve_volume = True, preserve_volume
    scene = bpy.context.scene
    out = {}
    start = time.perf_counter()
    for f in frames:
        scene.frame_set(f)
        mesh = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
        co = np.empty(len(mesh.vertices) * 3, dtype=np.float32)
        mesh.vertices.foreach_get("co", co)
        out[f] = co.reshape(-1, 3)
    elapsed = time.perf_counter() - start
    mod.show_viewport, mod.use_deform_preserve_volume = saved
    return out, elapsed


def main():
    args = parse_args()
    scene = bpy.context.scene
    if args.frames:
        a, b = (int(x) for x in args.frames.split("-"))
    else:
        a, b = scene.frame_start, scene.frame_end
    frames = list(range(a, b + 1))
    if args.object:
        objects = [bpy.data.objects[args.object]]
    else:
        objects = [o for o in scene.objects
                   if o.type == 'MESH' and any(m.type == 'ARMATURE' for m in o.modifiers)]
    os.makedirs(args.out, exist_ok=True)
    print("SkinKit bake: %s, frames %d-%d" % (bpy.data.filepath or "(unsaved)", a, b))

    for obj in objects:
        src = bake.bake_source(obj)
        rest = np.empty((len(obj.data.vertices), 3), dtype=np.float32)
        obj.data.vertices.foreach_get("co", rest.reshape(-1))
        tris = triangles(obj)
        closed = measure.is_closed(tris)
        rest_volume = measure.volume(rest, tris) if closed else None
        diag = float(np.linalg.norm(rest.max(0) - rest.min(0)))
        print("\n%s: %d vertices, %d bones, %d influences/vertex max, bbox diagonal %.4g"
              % (obj.name, src.num_vertices, len(src.bone_names),
                 src.skin.influences_per_vertex, diag))
        print("%6s %12s %12s %14s %14s" % ("frame", "LBS vol %", "DQS vol %", "max |L-D| %",
                                           "mean |L-D| %"))
        lbs_frames, dqs_frames = {}, {}
        writers = {m: point_cache.PC2Writer(os.path.join(args.out, "%s_%s.pc2" % (obj.name, m)),
                                            len(rest), a) for m in ("LBS", "DQS")}
        start = time.perf_counter()
        for f, out in bake.deform_frames([src], frames, ("LBS", "DQS")):
            lbs, dqs = out[(obj.name, "LBS")], out[(obj.name, "DQS")]
            writers["LBS"].write(lbs)
            writers["DQS"].write(dqs)
            lbs_frames[f], dqs_frames[f] = lbs.copy(), dqs.copy()
        skinkit_time = time.perf_counter() - start
        for w in writers.values():
            w.close()
        for f in frames:
            lbs, dqs = lbs_frames[f], dqs_frames[f]
            d = measure.displacement(lbs, dqs)
            if closed:
                vol = ["%+12.3f" % (100.0 * (measure.volume(x, tris) / rest_volume - 1.0))
                       for x in (lbs, dqs)]
            else:
                vol = ["%12s" % "open mesh"] * 2
            print("%6d %s %s %14.4f %14.4f" % (f, vol[0], vol[1], 100 * d.max() / diag,
                                              100 * d.mean() / diag))

        truth_lbs, blender_lbs_time = blender_route(obj, frames, False)
        truth_dqs, blender_dqs_time = blender_route(obj, frames, True)
        err_lbs = max(measure.displacement(lbs_frames[f], truth_lbs[f]).max() for f in frames)
        err_dqs = max(measure.displacement(dqs_frames[f], truth_dqs[f]).max() for f in frames)
        n = len(frames)
        skinkit_rate = 2 * n / skinkit_time  # two methods per frame
        blender_rate = 2 * n / (blender_lbs_time + blender_dqs_time)
        print("\nagreement with Blender's Armature modifier (max over all frames, fraction of "
              "the bbox diagonal): LBS %.2e, DQS %.2e" % (err_lbs / diag, err_dqs / diag))
        print("SkinKit bake (armature-only evaluation + native LBS and DQS + PC2 write): "
              "%.1f method-frames/s" % skinkit_rate)
        print("Blender Armature modifier (frame_set + evaluated mesh read):           "
              "%.1f method-frames/s" % blender_rate)
        print("ratio SkinKit / Blender: %.2fx" % (skinkit_rate / blender_rate))
        print("wrote %s" % ", ".join(os.path.join(args.out, "%s_%s.pc2" % (obj.name, m))
                                     for m in ("LBS", "DQS")))
        src.close()


main()
