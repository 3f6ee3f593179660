# SPDX-License-Identifier: GPL-3.0-or-later
"""Bake throughput, same scene, same frames, same run: SkinKit's bake
(armature-only evaluation, native deform, native file) against a
hand-written frame_set + foreach_get loop writing PC2 and against Blender's
bundled PC2 exporter (io_export_pc2, where this Blender has it).

    BLENDER_USER_SCRIPTS=build blender -b --factory-startup -noaudio --addons skinkit \\
        --python benchmarks/bake_throughput.py -- [--vertices 50000] [--frames 250]
"""

import argparse
import os
import sys
import tempfile
import time

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import blender_live_update as live  # noqa: E402


def animate(arm, frames):
    for pb in arm.pose.bones:
        pb.rotation_mode = 'QUATERNION'
    for f in (1, frames // 2, frames):
        for i, pb in enumerate(arm.pose.bones):
            a = 0.03 * np.sin(0.3 * i + f * 0.05)
            pb.rotation_quaternion = (np.cos(a), np.sin(a), 0.0, 0.0)
            pb.keyframe_insert("rotation_quaternion", frame=f)
    bpy.context.scene.frame_start, bpy.context.scene.frame_end = 1, frames


def hand_written(obj, frames, path):
    from skinkit.core import point_cache
    scene = bpy.context.scene
    start = time.perf_counter()
    with point_cache.PC2Writer(path, len(obj.data.vertices), 1) as w:
        co = np.empty(len(obj.data.vertices) * 3, dtype=np.float32)
        for f in range(1, frames + 1):
            scene.frame_set(f)
            mesh = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
            mesh.vertices.foreach_get("co", co)
            w.write(co.reshape(-1, 3))
    return time.perf_counter() - start


def bundled_exporter(obj, frames, path):
    import addon_utils
    if addon_utils.enable("io_export_pc2", default_set=True) is None:
        return None
    for o in bpy.context.view_layer.objects:
        o.select_set(o == obj)
    bpy.context.view_layer.objects.active = obj
    start = time.perf_counter()
    bpy.ops.export_shape.pc2(filepath=path, check_existing=False, rot_x90=False,
                             world_space=False, apply_modifiers=True, range_start=1,
                             range_end=frames)
    return time.perf_counter() - start


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser(prog="bake_throughput")
    p.add_argument("--vertices", type=int, default=50000)
    p.add_argument("--frames", type=int, default=250)
    args = p.parse_args(argv)
    from skinkit.blender.features.bake import bake
    obj = live.build_scene(args.vertices)
    arm = bpy.data.objects["Rig"]
    animate(arm, args.frames)
    folder = tempfile.mkdtemp()
    t_hand = hand_written(obj, args.frames, os.path.join(folder, "hand.pc2"))
    t_bundled = bundled_exporter(obj, args.frames, os.path.join(folder, "bundled.pc2"))
    _, t_skinkit = bake.bake_to_files([obj], list(range(1, args.frames + 1)), "PC2",
                                      lambda o: os.path.join(folder, "skinkit.pc2"), "LBS",
                                      progress=False)
    n = args.frames
    print("Blender %s, %d vertices, %d frames (frames/s):" % (bpy.app.version_string,
                                                            len(obj.data.vertices), n))
    print("  hand-written frame_set + foreach_get: %.1f" % (n / t_hand))
    if t_bundled is not None:
        print("  bundled PC2 exporter:                 %.1f" % (n / t_bundled))
    else:
        print("  bundled PC2 exporter:                 not bundled with this Blender")
    print("  SkinKit bake:                         %.1f  (%.1fx the hand-written route%s)"
          % (n / t_skinkit, t_hand / t_skinkit,
             ", %.1fx the bundled exporter" % (t_bundled / t_skinkit) if t_bundled else ""))


main()
