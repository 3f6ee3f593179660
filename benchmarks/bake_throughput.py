# SPDX-License-Identifier: GPL-3.0-or-later
"""Bake throughput on a real character, same scene, same frames, same run:
SkinKit's bake (the bound skin reused, poses straight from the action where
that equals Blender, native deform, a writer thread) against the plain-bpy
route a script would take (frame_set, the evaluated mesh through Blender's
own Armature modifier, foreach_get, PC2 written with the same writer).

    BLENDER_USER_SCRIPTS=build blender -b --factory-startup -noaudio --addons skinkit \\
        --python benchmarks/bake_throughput.py -- [--levels 4] [--frames 48 250] [--repeat 3]

The character is blend_fixtures/05_real_character.blend (the artist's rig,
weights and walk); its mesh is refined with Blender's Subdivision Surface
(applied before the Armature modifier, weights interpolated) to about 60k
vertices at --levels 4, and its 31-frame clip loops (a Cycles modifier on
each F-curve) to fill the longer shots. Each figure is the best of --repeat
runs; SkinKit's time is the whole bake call (setup, every frame, files
renamed), so the fixed cost per bake is in it; it is printed apart as the
time of a one-frame bake. (An intercept fitted over the shot lengths is not:
on a loaded machine the longer shot's file writes make it meaningless.)
"""

import argparse
import os
import sys
import tempfile
import time

import bpy
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
FIXTURE = os.path.join(HERE, "..", "blend_fixtures", "05_real_character.blend")


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser(prog="bake_throughput")
    p.add_argument("--levels", type=int, default=4, help="Subdivision Surface levels")
    p.add_argument("--frames", type=int, nargs="+", default=[48, 250])
    p.add_argument("--repeat", type=int, default=3)
    return p.parse_args(argv)


def character(levels):
    bpy.ops.wm.open_mainfile(filepath=os.path.abspath(FIXTURE))
    obj = bpy.data.objects["Figure"]
    view_layer = bpy.context.view_layer
    for o in view_layer.objects:
        o.select_set(o == obj)
    view_layer.objects.active = obj
    if levels > 0:
        sub = obj.modifiers.new("Subdivide", 'SUBSURF')
        sub.levels = levels
        with bpy.context.temp_override(object=obj, active_object=obj):
            bpy.ops.object.modifier_move_to_index(modifier=sub.name, index=0)
            bpy.ops.object.modifier_apply(modifier=sub.name)
    arm = bpy.data.objects["Armature"]
    from skinkit.blender import compat
    action = arm.animation_data.action
    for fc in compat.action_fcurves(arm):
        fc.modifiers.new('CYCLES')  # the clip loops: its own walk, as long as the shot
    action.update_tag()  # else Blender keeps evaluating its copy without the modifiers
    return obj, arm


def plain_bpy(obj, frames, path):
    """frame_set, evaluated mesh (Blender's Armature modifier), foreach_get, PC2."""
    from skinkit.core import point_cache
    scene = bpy.context.scene
    start = time.perf_counter()
    with point_cache.PC2Writer(path, len(obj.data.vertices), frames[0]) as w:
        co = np.empty(len(obj.data.vertices) * 3, dtype=np.float32)
        for f in frames:
            scene.frame_set(f)
            mesh = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
            mesh.vertices.foreach_get("co", co)
            w.write(co.reshape(-1, 3))
    return time.perf_counter() - start


def skinkit_bake(obj, frames, path):
    from skinkit.blender.features.bake import bake
    start = time.perf_counter()
    bake.bake_to_files([obj], frames, "PC2", lambda o: path, progress=False)
    return time.perf_counter() - start


def best(fn, repeat):
    return min(fn() for _ in range(repeat))


def main():
    args = parse_args()
    from skinkit.blender.features.bake import bake
    from skinkit.core import point_cache
    obj, arm = character(args.levels)
    scene = bpy.context.scene
    folder = tempfile.mkdtemp(prefix="skinkit_bake_bench_")
    shots = {n: list(range(scene.frame_start, scene.frame_start + n)) for n in args.frames}
    plain = {n: best(lambda: plain_bpy(obj, shots[n], os.path.join(folder, "plain.pc2")),
                     args.repeat) for n in args.frames}
    truth = point_cache.read_pc2(os.path.join(folder, "plain.pc2"))[0]  # the longest shot last
    view_layer = bpy.context.view_layer
    for o in view_layer.objects:
        o.select_set(o == obj)
    view_layer.objects.active = obj
    assert bpy.ops.skinkit.bind() == {'FINISHED'}
    obj.skinkit.method = 'LBS'
    src = bake.bake_source(obj)
    reason = bake.direct_reason(src)
    bake.release(src)
    ours = {n: best(lambda: skinkit_bake(obj, shots[n], os.path.join(folder, "skinkit.pc2")),
                    args.repeat) for n in args.frames}
    got = point_cache.read_pc2(os.path.join(folder, "skinkit.pc2"))[0]
    diag = float(np.linalg.norm(truth[0].max(0) - truth[0].min(0)))
    err = float(np.linalg.norm(got - truth, axis=2).max()) / diag
    one = best(lambda: skinkit_bake(obj, shots[args.frames[0]][:1],
                                    os.path.join(folder, "one.pc2")), args.repeat)
    print("Blender %s, %s: %d vertices (Subdivision Surface %d), %d bones"
          % (bpy.app.version_string, os.path.basename(FIXTURE), len(obj.data.vertices),
             args.levels, len(arm.data.bones)))
    print("  SkinKit path: %s" % ("poses from the action" if reason is None
                                 else "Blender evaluates each frame (%s)" % reason))
    print("  largest difference from the Armature modifier: %.2g of the size" % err)
    print("  %6s %14s %14s %8s" % ("frames", "plain bpy f/s", "SkinKit f/s", "ratio"))
    for n in args.frames:
        print("  %6d %14.1f %14.1f %7.1fx" % (n, n / plain[n], n / ours[n], plain[n] / ours[n]))
    print("  SkinKit fixed cost per bake (a one-frame bake, the whole call): %.1f ms"
          % (1000 * one))

if __name__ == "__main__":
    main()
