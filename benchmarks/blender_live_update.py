# SPDX-License-Identifier: GPL-3.0-or-later
"""Scripted Blender benchmark: the live per-frame cost of SkinKit's deformer
against Blender's own Armature modifier, in the same run.

    BLENDER_USER_SCRIPTS=build blender -b --factory-startup -noaudio --addons skinkit \
        --python benchmarks/blender_live_update.py -- [--vertices 50000 1000000] [--frames 30]

A tube of V vertices around a chain of 64 bones, 4 influences per vertex, two
keyframed poses; per frame the scene is scrubbed (frame_set) and the
depsgraph evaluated, as the viewport does. Prints ms/frame for the Armature
modifier (LBS and DQS) and for SkinKit (all four methods), their ratios, and
the share of SkinKit's frame spent in the native deform.
"""

import argparse
import sys
import time

import os

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import scenes  # noqa: E402

BONES = 64


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser(prog="blender_live_update")
    p.add_argument("--vertices", type=int, nargs="+", default=[50000, 1000000])
    p.add_argument("--frames", type=int, default=30)
    return p.parse_args(argv)


def clear_scene():
    """Removes every object and its data (without resetting preferences, which
    would disable the add-on when Blender runs as a Python module)."""
    for collection in (bpy.data.objects, bpy.data.meshes, bpy.data.armatures, bpy.data.actions):
        for item in list(collection):
            collection.remove(item)


def build_scene(num_vertices):
    clear_scene()
    obj = scenes.tube("Tube", num_vertices, 100, 10.0)
    co = np.empty(len(obj.data.vertices) * 3, dtype=np.float32)
    obj.data.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3)
    arm = scenes.bone_chain("Rig", BONES, 10.0)
    scene = bpy.context.scene
    # 4 influences: the bones whose centres are nearest along Z, weights ~ 1/distance.
    centres = (np.arange(BONES) + 0.5) * 10.0 / BONES
    d = np.abs(co[:, 2:3] - centres[None, :])
    nearest = np.argsort(d, axis=1)[:, :4]
    w = 1.0 / (np.take_along_axis(d, nearest, 1) + 0.05)
    w = np.round(w / w.sum(1, keepdims=True), 2)
    for b in range(BONES):
        group = obj.vertex_groups.new(name="B%02d" % b)
        rows, cols = np.nonzero(nearest == b)
        for value in np.unique(w[rows, cols]):
            if value > 0:
                group.add(rows[w[rows, cols] == value].tolist(), float(value), 'REPLACE')
    mod = obj.modifiers.new("Armature", 'ARMATURE')
    mod.object = arm
    for pb in arm.pose.bones:
        pb.rotation_mode = 'QUATERNION'
        for frame, angle in ((1, 0.0), (2, 0.05)):
            pb.rotation_quaternion = (np.cos(angle), np.sin(angle), 0.0, 0.0)
            pb.keyframe_insert("rotation_quaternion", frame=frame)
    scene.frame_start, scene.frame_end = 1, 2
    return obj


class NativeTimer:
    """Adds up the time spent inside the native deform (skinkit.core.Skin.deform)."""

    def __init__(self):
        from skinkit.core import skin
        self.skin = skin
        self.original = skin.Skin.deform
        self.seconds = 0.0
        timer = self

        def timed(this, *args, **kwargs):
            start = time.perf_counter()
            try:
                return timer.original(this, *args, **kwargs)
            finally:
                timer.seconds += time.perf_counter() - start
        skin.Skin.deform = timed

    def close(self):
        self.skin.Skin.deform = self.original


def time_scrub(frames, timer=None):
    """Median ms per frame over `frames` scrubs, and the mean ms per frame
    spent in the native deform (with a timer)."""
    scene = bpy.context.scene
    samples = []
    native = 0.0
    for i in range(frames + 2):
        if timer is not None:
            timer.seconds = 0.0
        start = time.perf_counter()
        scene.frame_set(1 + i % 2)
        bpy.context.evaluated_depsgraph_get()
        samples.append(time.perf_counter() - start)
        if timer is not None and i >= 2:
            native += timer.seconds
    return 1000.0 * float(np.median(samples[2:])), 1000.0 * native / frames


def main():
    args = parse_args()
    import skinkit.core as sk
    info = sk.runtime_info()
    print("Blender %s, live update per frame (median ms over %d frames); native deform on %d "
          "threads, %s" % (bpy.app.version_string, args.frames, info["threads"], info["isa"]))
    print("%10s %8s %8s | %8s %8s %8s %8s | %6s %6s | %s" % (
        "vertices", "Arm LBS", "Arm DQS", "SK LBS", "SK DQS", "SK BLEND", "SK COR", "LBS x",
        "DQS x", "native share LBS/DQS/BLEND/COR"))
    for n in args.vertices:
        obj = build_scene(n)
        mod = obj.modifiers["Armature"]
        mod.use_deform_preserve_volume = False
        arm_lbs, _ = time_scrub(args.frames)
        mod.use_deform_preserve_volume = True
        arm_dqs, _ = time_scrub(args.frames)
        mod.use_deform_preserve_volume = False
        bpy.context.view_layer.objects.active = obj
        t0 = time.perf_counter()
        assert bpy.ops.skinkit.bind() == {'FINISHED'}
        bind_s = time.perf_counter() - t0
        timer = NativeTimer()
        try:
            times, shares = {}, {}
            for method in ("LBS", "DQS", "BLEND", "COR"):
                t0 = time.perf_counter()
                obj.skinkit.method = method  # COR: computes (and caches) the centers
                setup_s = time.perf_counter() - t0
                total, native = time_scrub(args.frames, timer)
                times[method], shares[method] = total, native / total
                if method == "COR":
                    centers_s = setup_s
        finally:
            timer.close()
        print("%10d %8.2f %8.2f | %8.2f %8.2f %8.2f %8.2f | %6.2f %6.2f | %s   (bind %.2f s, "
              "COR centers %.2f s)"
              % (len(obj.data.vertices), arm_lbs, arm_dqs, times["LBS"], times["DQS"],
                 times["BLEND"], times["COR"], arm_lbs / times["LBS"], arm_dqs / times["DQS"],
                 "/".join("%.0f%%" % (100 * shares[m]) for m in ("LBS", "DQS", "BLEND", "COR")),
                 bind_s, centers_s))


if __name__ == "__main__":
    main()
