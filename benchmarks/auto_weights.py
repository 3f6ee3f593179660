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
--characters [FILE[:LEVELS] ...]
           real characters with artist weights (glTF; default: the open-licensed ones in
           blend_fixtures/sources, each as shipped and subdivided): range-of-motion deviation
           from the artist-weighted mesh (every deform bone turned 35 deg about its X and
           its Z axis in turn, children following; per vertex and pose |auto - artist| /
           bbox diagonal; mean, p99, and the worst region: the artist's dominant bone whose
           vertices deviate most), for Blender's bone heat (as it writes, and cut to the same
           influence limit) and SkinKit (defaults, and --influences), with the time of each
           whole operator (Ctrl+P > With Automatic Weights; skinkit.auto_weights: read,
           solve, write groups).
--tail     with --characters: after each character, where SkinKit (K = 4) deviates more
           than bone heat: the (region, pose) pairs with more elements above the p99, and
           each region's part in the difference of the means.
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


SOURCES = os.path.join(ROOT, "blend_fixtures", "sources")
CHARACTERS = ("CesiumMan.glb:0", "CesiumMan.glb:2", "Fox.glb:0", "Fox.glb:3",
              "RiggedFigure.gltf:0")


def _numpy_aliases():
    """Blender 3.4's glTF importer uses np.bool and friends (gone in numpy 1.24)."""
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for name, value in (("bool", bool), ("int", int), ("float", float), ("object", object),
                            ("str", str)):
            if not hasattr(np, name):
                setattr(np, name, value)


def _clear_file():
    for c in (bpy.data.objects, bpy.data.meshes, bpy.data.armatures, bpy.data.actions,
              bpy.data.materials, bpy.data.images, bpy.data.collections):
        for item in list(c):
            c.remove(item)


def load_character(path, levels=0):
    """Imports a skinned glTF into an emptied file: (mesh object, armature object).
    Several skinned meshes of one armature are joined; levels > 0 applies a
    Catmull-Clark subdivision first (the artist's weights interpolated with it)."""
    _clear_file()
    _numpy_aliases()
    if not hasattr(bpy.ops.import_scene, "gltf"):
        import addon_utils
        addon_utils.enable("io_scene_gltf2", default_set=True)
    if "FINISHED" not in bpy.ops.import_scene.gltf(filepath=path):
        raise RuntimeError("glTF import failed: " + path)
    skinned = [o for o in bpy.data.objects if o.type == 'MESH'
               and any(m.type == 'ARMATURE' and m.object for m in o.modifiers)]
    rig = next(m.object for m in skinned[0].modifiers if m.type == 'ARMATURE')
    skinned = [o for o in skinned if any(m.type == 'ARMATURE' and m.object == rig
                                         for m in o.modifiers)]
    for o in bpy.context.view_layer.objects:
        o.select_set(o in skinned)
    bpy.context.view_layer.objects.active = obj = skinned[0]
    if len(skinned) > 1:
        bpy.ops.object.join()
    if rig.animation_data is not None:
        rig.animation_data_clear()
    if levels:
        # Welded first (glTF splits every UV seam and hard edge): subdividing the
        # split pieces would shrink each one alone, opening the surface.
        import bmesh
        bm = bmesh.new()
        bm.from_mesh(obj.data)
        size = max(obj.dimensions) or 1.0
        bmesh.ops.remove_doubles(bm, verts=bm.verts, dist=1e-6 * size)
        bm.to_mesh(obj.data)
        bm.free()
        mod = obj.modifiers.new("Subdivision", 'SUBSURF')
        mod.levels = levels
        mod.render_levels = levels
        while obj.modifiers[0] != mod:
            bpy.ops.object.modifier_move_up(modifier=mod.name)
        bpy.ops.object.modifier_apply(modifier=mod.name)
    return obj, rig


def dense_weights_fast(obj, bone_names):
    """dense_weights, one pass over the vertices."""
    column = {g.index: bone_names.index(g.name) for g in obj.vertex_groups if g.name in bone_names}
    out = np.zeros((len(obj.data.vertices), len(bone_names)))
    for v in obj.data.vertices:
        row = out[v.index]
        for g in v.groups:
            c = column.get(g.group)
            if c is not None:
                row[c] = g.weight
    return out


def top_k(dense, k):
    """The k heaviest weights of each vertex, the rest dropped (Blender's Limit Total)."""
    if dense.shape[1] <= k:
        return dense.copy()
    cut = np.sort(dense, axis=1)[:, -k][:, None]
    out = np.where(dense >= cut, dense, 0.0)
    # ties at the cut could keep more than k: keep the first k of them
    order = np.argsort(-out, axis=1, kind="stable")[:, k:]
    np.put_along_axis(out, order, 0.0, 1)
    return out


def rom_pose_matrices(rig, bone_names, angle=35.0):
    """[(bone, axis, (B,4,4) skinning matrices in armature space)] for each deform
    bone turned by angle about its own X, then Z (one bone at a time)."""
    from mathutils import Quaternion
    poses = []
    pbones = rig.pose.bones
    for pb in pbones:
        pb.rotation_mode = 'QUATERNION'
    inv_rest = [np.linalg.inv(np.array(rig.data.bones[n].matrix_local)) for n in bone_names]
    for name in bone_names:
        for axis in ((1, 0, 0), (0, 0, 1)):
            for pb in pbones:
                pb.rotation_quaternion = (1, 0, 0, 0)
                pb.location = (0, 0, 0)
                pb.scale = (1, 1, 1)
            pbones[name].rotation_quaternion = Quaternion(axis, np.radians(angle))
            bpy.context.view_layer.update()
            mats = np.array([np.array(pbones[n].matrix) @ inv_rest[i]
                             for i, n in enumerate(bone_names)])
            poses.append((name, "XZ"[axis[2]], mats))
    for pb in pbones:
        pb.rotation_quaternion = (1, 0, 0, 0)
    bpy.context.view_layer.update()
    return poses


def lbs(rest, weights, mats):
    """Blender's Armature modifier (LBS): co + sum w (B co - co) / W where W > 1e-4."""
    total = weights.sum(1)
    moved = [j for j in range(len(mats)) if not np.allclose(mats[j], np.eye(4), atol=1e-9)]
    d = np.zeros_like(rest)
    for j in moved:
        w = weights[:, j]
        rows = np.flatnonzero(w)
        if len(rows):
            d[rows] += w[rows, None] * (rest[rows] @ mats[j][:3, :3].T + mats[j][:3, 3] - rest[rows])
    ok = total > 1e-4
    out = rest.copy()
    out[ok] += d[ok] / total[ok, None]
    return out


def rom_deviation(rest, diag, artist, weights, poses):
    """(P,V) |auto - artist| / diag over the poses."""
    return np.array([np.linalg.norm(lbs(rest, weights, m) - lbs(rest, artist, m), axis=1) / diag
                     for _, _, m in poses])


def tail_report(dev_ours, dev_heat, dominant, bones, poses, top=8):
    """Where one method's deviation is above the other's (debugging the last gaps):
    the (region, pose) pairs with the most more elements above each method's own p99,
    and each region's part in the difference of the means. Lines of text."""
    p_ours, p_heat = np.percentile(dev_ours, 99), np.percentile(dev_heat, 99)
    pairs, regions = [], []
    for b in np.unique(dominant):
        m = dominant == b
        regions.append(((dev_ours[:, m].mean() - dev_heat[:, m].mean()) * m.sum() / len(dominant),
                        bones[b], int(m.sum())))
        for p, (bone, axis, _) in enumerate(poses):
            a, h = int((dev_ours[p, m] > p_ours).sum()), int((dev_heat[p, m] > p_heat).sum())
            if a != h:
                pairs.append((a - h, bones[b], "%s:%s" % (bone, axis), a, h))
    pairs.sort(key=lambda r: -abs(r[0]))
    regions.sort(key=lambda r: -abs(r[0]))
    lines = ["  tail: p99 %.5f against %.5f; elements above it, by region and pose:" % (p_ours, p_heat)]
    lines += ["    %+5d region %s, pose %s (%d against %d)" % r for r in pairs[:top]]
    lines.append("  mean: %+.3e in all; by region:" % (dev_ours.mean() - dev_heat.mean()))
    lines += ["    %+.3e region %s (%d vertices)" % r for r in regions[:top]]
    return lines


def character_case(path, levels=0, influences=(4, 8), tail=False):
    """Rows (method, mean, p99, worst region, its mean, seconds) on one character;
    with tail, info["tail"] holds tail_report's lines for SkinKit at the first
    influence limit against bone heat as it writes."""
    obj, rig = load_character(path, levels)
    bones = [b.name for b in rig.data.bones if b.use_deform]
    to_arm = np.linalg.inv(np.array(rig.matrix_world)) @ np.array(obj.matrix_world)
    co = np.empty(len(obj.data.vertices) * 3)
    obj.data.vertices.foreach_get("co", co)
    rest = co.reshape(-1, 3) @ to_arm[:3, :3].T + to_arm[:3, 3]
    diag = float(np.linalg.norm(rest.max(0) - rest.min(0)))
    artist = dense_weights_fast(obj, bones)
    dominant = np.argmax(artist, axis=1)
    poses = rom_pose_matrices(rig, bones)
    info = dict(name=os.path.basename(path), levels=levels, vertices=len(rest), bones=len(bones),
                poses=len(poses))
    results = []
    devs = {}

    def add(method, weights, seconds):
        dev = rom_deviation(rest, diag, artist, weights, poses)
        if tail:
            devs[method] = dev
        per_vertex = dev.mean(0)
        region = [(per_vertex[dominant == b].mean(), b) for b in np.unique(dominant)]
        worst = max(region)
        results.append((method, float(dev.mean()), float(np.percentile(dev, 99)),
                        bones[worst[1]], float(worst[0]), seconds))

    theirs = copy_of(obj)
    clear_groups(theirs)
    t_heat = blender_bone_heat(theirs, rig)
    heat = dense_weights_fast(theirs, bones)
    bpy.data.objects.remove(theirs)
    add("bone heat", heat, t_heat)
    for k in influences:
        add("bone heat, top %d" % k, top_k(heat, k), t_heat)
    for k in influences:
        ours = copy_of(obj)
        clear_groups(ours)
        t_ours, result = skinkit_weights(ours, rig, max_influences=k)
        assert result == {'FINISHED'}, result
        add("SkinKit, %d" % k, dense_weights_fast(ours, bones), t_ours)
        bpy.data.objects.remove(ours)
    if tail:
        info["tail"] = tail_report(devs["SkinKit, %d" % influences[0]], devs["bone heat"], dominant,
                                   bones, poses)
    return info, results


def characters(specs, tail=False):
    out = []
    for spec in specs or CHARACTERS:
        path, _, levels = spec.partition(":")
        if not os.path.isabs(path) and not os.path.exists(path):
            path = os.path.join(SOURCES, path)
        out.append(character_case(path, int(levels or 0), tail=tail))
    return out


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser(prog="auto_weights")
    p.add_argument("--corpus", action="store_true")
    p.add_argument("--quality", action="store_true")
    p.add_argument("--speed", type=int, nargs="*")
    p.add_argument("--characters", nargs="*")
    p.add_argument("--tail", action="store_true",
                   help="with --characters: where SkinKit (K = 4) is above bone heat, by region and pose")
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

    if args.characters is not None:
        print("| character | vertices | bones | method | mean | p99 | worst region (mean) | seconds |"
              " speed vs bone heat |")
        print("|---|---|---|---|---|---|---|---|---|")
        for spec in args.characters or CHARACTERS:
            info, rows = characters([spec], tail=args.tail)[0]
            label = info["name"] + (" subdivided x%d" % info["levels"] if info["levels"] else "")
            t_heat = rows[0][5]
            for method, mean, p99, region, region_mean, seconds in rows:
                print("| %s | %d | %d | %s | %.6f | %.5f | %s (%.5f) | %.2f | %.1fx |" % (
                    label, info["vertices"], info["bones"], method, mean, p99, region,
                    region_mean, seconds, t_heat / seconds))
            for line in info.get("tail", ()):
                print(line)
            sys.stdout.flush()


if __name__ == "__main__":
    main()
