# SPDX-License-Identifier: GPL-3.0-or-later
"""Automatic weights against Blender's bone heat, in the same run:

    BLENDER_USER_SCRIPTS=build blender -b --factory-startup -noaudio --addons skinkit \\
        --python benchmarks/auto_weights.py -- [--corpus] [--quality] [--speed 10000 50000 200000]

--corpus   blend_fixtures/06_weights_corpus.blend: share of vertices weighted and time,
           Blender vs SkinKit, per case.
--quality  fixtures with artist weights (01 bend tube, 05 real character): mean vertex
           deviation from the artist-weighted animation (fraction of the bbox diagonal)
           with Blender's and SkinKit's weights, and the weights' Dirichlet energy.
--speed    tubes of N vertices around a chain of 19 bones: seconds for each.
The functions are also used by tests/blender/test_auto_weights.py.
"""

import argparse
import os
import sys
import time

import bpy
import numpy as np

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import scenes  # noqa: E402


def dense_weights(obj, bone_names):
    """(V,B) weights of obj's groups named bone_names (0 where absent)."""
    index = {g.index: i for i, g in enumerate(obj.vertex_groups) if g.name in bone_names}
    column = {g.index: bone_names.index(g.name) for g in obj.vertex_groups if g.name in bone_names}
    out = np.zeros((len(obj.data.vertices), len(bone_names)))
    for v in obj.data.vertices:
        for g in v.groups:
            if g.group in index:
                out[v.index, column[g.group]] = g.weight
    return out


def coverage(obj, bone_names):
    return float((dense_weights(obj, bone_names).sum(1) > 0).mean())


def copy_of(obj):
    c = obj.copy()
    c.data = obj.data.copy()
    for coll in obj.users_collection:
        coll.objects.link(c)
    return c


def blender_bone_heat(obj, rig):
    """Runs Ctrl+P > With Automatic Weights; returns seconds."""
    for o in bpy.context.view_layer.objects:
        o.select_set(o in (obj, rig))
    bpy.context.view_layer.objects.active = rig
    start = time.perf_counter()
    bpy.ops.object.parent_set(type='ARMATURE_AUTO')
    return time.perf_counter() - start


def skinkit_weights(obj, rig, **options):
    """Runs skinkit.auto_weights; returns (seconds, result)."""
    for o in bpy.context.view_layer.objects:
        o.select_set(o in (obj, rig))
    bpy.context.view_layer.objects.active = obj
    start = time.perf_counter()
    result = bpy.ops.skinkit.auto_weights(**options)
    return time.perf_counter() - start, result


def clear_groups(obj):
    obj.vertex_groups.clear()
    for m in [m for m in obj.modifiers if m.type == 'ARMATURE']:
        obj.modifiers.remove(m)


def corpus():
    """[(case, blender coverage, blender s, skinkit coverage, skinkit s)]."""
    bpy.ops.wm.open_mainfile(filepath=os.path.join(ROOT, "blend_fixtures", "06_weights_corpus.blend"))
    rows = []
    for obj in sorted((o for o in bpy.data.objects if o.type == 'MESH'), key=lambda o: o.name):
        rig = bpy.data.objects[obj.name + ".Rig"]
        bones = [b.name for b in rig.data.bones if b.use_deform]
        theirs = copy_of(obj)
        t_blender = blender_bone_heat(theirs, rig)
        t_skinkit, result = skinkit_weights(obj, rig)
        rows.append((obj.name, coverage(theirs, bones), t_blender,
                     coverage(obj, bones) if result == {'FINISHED'} else 0.0, t_skinkit))
    return rows


def evaluated(obj):
    mesh = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    co = np.empty(len(mesh.vertices) * 3, dtype=np.float32)
    mesh.vertices.foreach_get("co", co)
    return co.reshape(-1, 3).astype(np.float64)


def dirichlet(obj, weights):
    """Sum over edges of the squared weight differences (all bones), per edge."""
    e = np.empty(len(obj.data.edges) * 2, dtype=np.int64)
    obj.data.edges.foreach_get("vertices", e)
    e = e.reshape(-1, 2)
    return float(((weights[e[:, 0]] - weights[e[:, 1]]) ** 2).sum() / max(len(e), 1))


def quality_case(fixture, name):
    """{'blender': (deviation, dirichlet), 'skinkit': (...), 'artist': (0, dirichlet)}:
    mean over frames and vertices of |auto - artist| positions / bbox diagonal."""
    bpy.ops.wm.open_mainfile(filepath=os.path.join(ROOT, "blend_fixtures", fixture + ".blend"))
    obj = bpy.data.objects[name]
    rig = next(m.object for m in obj.modifiers if m.type == 'ARMATURE')
    bones = [b.name for b in rig.data.bones if b.use_deform]
    scene = bpy.context.scene
    frames = list(range(scene.frame_start, scene.frame_end + 1, max(1, (scene.frame_end - scene.frame_start) // 6)))
    rest = np.array([v.co for v in obj.data.vertices])
    diag = float(np.linalg.norm(rest.max(0) - rest.min(0)))
    artist = {}
    for f in frames:
        scene.frame_set(f)
        artist[f] = evaluated(obj)
    out = {"artist": (0.0, dirichlet(obj, dense_weights(obj, bones)))}
    for who in ("blender", "skinkit"):
        other = copy_of(obj)
        clear_groups(other)
        other.parent = None
        other.matrix_world = obj.matrix_world.copy()
        if who == "blender":
            blender_bone_heat(other, rig)
            other.matrix_world = obj.matrix_world.copy()
        else:
            skinkit_weights(other, rig)
        dev = []
        for f in frames:
            scene.frame_set(f)
            m = np.array(other.matrix_world)
            mo = np.array(obj.matrix_world)
            a = evaluated(other) @ m[:3, :3].T + m[:3, 3]
            b = artist[f] @ mo[:3, :3].T + mo[:3, 3]
            dev.append(np.linalg.norm(a - b, axis=1).mean() / diag)
        out[who] = (float(np.mean(dev)), dirichlet(other, dense_weights(other, bones)))
        bpy.data.objects.remove(other)
    return out


def speed_scene(num_vertices, bones=19):
    """A tube of about num_vertices around a chain of `bones` bones."""
    for c in (bpy.data.objects, bpy.data.meshes, bpy.data.armatures):
        for item in list(c):
            c.remove(item)
    obj = scenes.tube("Tube", num_vertices, 64, 10.0, radius=lambda z: 0.5 + 0.1 * np.sin(z * 3))
    return obj, scenes.bone_chain("Rig", bones, 10.0)


def speed(sizes):
    rows = []
    for n in sizes:
        obj, rig = speed_scene(n)
        theirs = copy_of(obj)
        t_blender = blender_bone_heat(theirs, rig)
        t_skinkit, _ = skinkit_weights(obj, rig)
        rows.append((len(obj.data.vertices), t_blender, t_skinkit))
    return rows


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser(prog="auto_weights")
    p.add_argument("--corpus", action="store_true")
    p.add_argument("--quality", action="store_true")
    p.add_argument("--speed", type=int, nargs="*")
    args = p.parse_args(argv)
    print("Blender %s" % bpy.app.version_string)
    if args.corpus:
        print("| case | Blender bone heat: weighted | time | SkinKit: weighted | time |")
        print("|---|---|---|---|---|")
        for name, cb, tb, cs, ts in corpus():
            print("| %s | %.1f%% | %.3f s | %.1f%% | %.3f s |" % (name, 100 * cb, tb, 100 * cs, ts))
    if args.quality:
        print("| mesh | deviation, Blender | deviation, SkinKit | Dirichlet: artist / Blender / SkinKit |")
        print("|---|---|---|---|")
        for fixture, name in (("01_bend_tube", "Tube"), ("05_real_character", "Figure"),
                              ("03_humanoid", "Body")):
            q = quality_case(fixture, name)
            print("| %s | %.2e | %.2e | %.2e / %.2e / %.2e |" % (
                name, q["blender"][0], q["skinkit"][0], q["artist"][1], q["blender"][1],
                q["skinkit"][1]))
    if args.speed:
        print("| vertices | Blender bone heat | SkinKit | ratio |")
        print("|---|---|---|---|")
        for n, tb, ts in speed(args.speed):
            print("| %d | %.2f s | %.2f s | %.1fx |" % (n, tb, ts, tb / ts))


if __name__ == "__main__":
    main()
