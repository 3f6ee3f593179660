# SPDX-License-Identifier: GPL-3.0-or-later
"""skinkit.auto_weights: full coverage on every mesh of the robustness corpus
(Blender's bone heat recorded beside it), weights that sum to one on at most
K deform bones, independent of scale, as close to artist weights as bone
heat, no torn seams; options and errors."""

import os
import sys

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import harness  # noqa: E402

sys.path.insert(0, os.path.join(harness.ROOT, "benchmarks"))
import auto_weights as aw  # noqa: E402


def test_corpus_full_coverage_where_bone_heat_may_fail():
    rows = aw.corpus()
    for name, blender_cov, _, skinkit_cov, _ in rows:
        print("corpus %-16s Blender bone heat %.3f, SkinKit %.3f" % (name, blender_cov, skinkit_cov))
    assert len(rows) == 15
    assert all(r[3] == 1.0 for r in rows), [r for r in rows if r[3] < 1.0]
    # Every vertex: weights sum to one on at most 4 deform bones, each in [0, 1].
    for obj in (o for o in bpy.data.objects if o.type == 'MESH' and "." not in o.name):
        rig = bpy.data.objects[obj.name + ".Rig"]
        bones = [b.name for b in rig.data.bones if b.use_deform]
        w = aw.dense_weights(obj, bones)
        np.testing.assert_allclose(w.sum(1), 1.0, atol=1e-6, err_msg=obj.name)
        assert ((w > 0).sum(1) <= 4).all() and (w >= 0).all() and (w <= 1).all(), obj.name
        assert any(m.type == 'ARMATURE' and m.object == rig for m in obj.modifiers), obj.name


def weights_of(name):
    obj = bpy.data.objects[name]
    return aw.dense_weights(obj, ["Upper", "Lower"])


def test_weights_do_not_depend_on_scale_or_defects_that_do_not_change_the_shape():
    aw.corpus()
    clean = weights_of("Clean")
    for name in ("Scale001", "Scale100", "NegativeScale"):
        np.testing.assert_allclose(weights_of(name), clean, atol=1e-3, err_msg=name)
    # Duplicates: the same surface, every face split: the welded result per position.
    dup = bpy.data.objects["Duplicates"]
    clean_obj = bpy.data.objects["Clean"]
    co_clean = np.array([v.co for v in clean_obj.data.vertices])
    key = {tuple(np.round(c, 5)): i for i, c in enumerate(co_clean)}
    wd = weights_of("Duplicates")
    for v in dup.data.vertices:
        i = key[tuple(np.round(np.array(v.co), 5))]
        assert np.abs(wd[v.index] - clean[i]).max() < 1e-3
    # Tiny versions equal their full-size ones (same mesh data, object scale
    # 0.001 on mesh and rig).
    for name in ("IslandsTiny", "DuplicatesTiny", "ZeroAreaTiny", "InnerFacesTiny"):
        diff = np.abs(weights_of(name) - weights_of(name[:-4]))
        assert diff.max() < 1e-3, (name, diff.max())


def test_hidden_island_takes_the_weights_around_it():
    harness.open_fixture("06_weights_corpus")
    obj = bpy.data.objects["Islands"]
    rig = bpy.data.objects["Islands.Rig"]
    harness.select_only(obj)
    rig.select_set(True)
    assert bpy.ops.skinkit.auto_weights() == {'FINISHED'}
    w = weights_of("Islands")
    co = np.array([v.co for v in obj.data.vertices])
    inner = np.linalg.norm(co - [0.15, 0.0, 1.6], axis=1) < 0.035
    tube = np.linalg.norm(co[:, :2], axis=1) > 0.2
    near = tube & (np.abs(co[:, 2] - 1.6) < 0.1)
    assert inner.sum() > 10
    # Mostly the Lower bone, like the skin around it.
    assert np.abs(w[inner].mean(0) - w[near].mean(0)).max() < 0.1, (w[inner].mean(0), w[near].mean(0))


def test_quality_against_artist_weights_no_worse_than_bone_heat():
    for fixture, name in (("01_bend_tube", "Tube"), ("05_real_character", "Figure")):
        q = aw.quality_case(fixture, name)
        print("quality %s: deviation Blender %.3e, SkinKit %.3e; Dirichlet %s"
              % (name, q["blender"][0], q["skinkit"][0],
                 {k: round(v[1], 5) for k, v in q.items()}))
        assert q["skinkit"][0] <= 1.1 * q["blender"][0], (name, q)


def test_real_characters_no_worse_than_bone_heat():
    # Open-licensed glTF characters with their artists' weights (blend_fixtures/
    # sources): deviation from the artist-weighted mesh over range-of-motion
    # poses (each deform bone turned 35 deg about its X, then Z), same run.
    for name in ("Fox.glb", "RiggedFigure.gltf", "CesiumMan.glb"):
        info, rows = aw.character_case(os.path.join(aw.SOURCES, name), 0, influences=(4,))
        by = {r[0]: r for r in rows}
        heat, ours = by["bone heat"], by["SkinKit, 4"]
        print("character %s (%d vertices, %d bones): bone heat mean %.5f p99 %.5f, "
              "SkinKit mean %.5f p99 %.5f" % (name, info["vertices"], info["bones"], heat[1],
                                              heat[2], ours[1], ours[2]))
        # CesiumMan was at parity (within 1%) before the folded leaf's rule and
        # the joints' connectors (docs/auto_weights.md, items 9 and 10): now
        # no worse, as the others.
        assert ours[1] <= heat[1] and ours[2] <= heat[2], (name, heat, ours)


def test_groups_hold_exactly_the_quantized_weights():
    # The two-digit writer (REPLACE high digit, ADD low digit) stores exactly
    # units / 16384, replaces what a group held and sums to one per vertex.
    from skinkit.blender.features.auto_weights import auto_weights as baw
    harness.open_fixture("06_weights_corpus")
    obj = bpy.data.objects["Clean"]
    nv = len(obj.data.vertices)
    names = ["Upper", "Lower", "Extra"]
    stale = obj.vertex_groups.new(name="Lower")
    stale.add(list(range(nv)), 0.3, 'REPLACE')
    rng = np.random.default_rng(1)
    indices = np.stack([rng.permutation(3) for _ in range(nv)]).astype(np.int32)
    weights = rng.random((nv, 3))
    weights[::7] = [1.0, 0.0, 0.0]                    # a weight of one
    weights[1::7] = [1.0, 1e-4, 0.0]                  # a single unit
    weights[2::7] = [0.5, 0.5 - 2 ** -9, 2 ** -9]     # high digit only / low digit only
    weights /= weights.sum(1, keepdims=True)
    units = baw.quantize(weights)
    assert baw.write_groups(obj, names, indices, weights) == []
    got = aw.dense_weights(obj, names)
    want = np.zeros((nv, 3))
    for j in range(3):
        np.add.at(want, (np.arange(nv), indices[:, j]),
                  (units[:, j] / 16384).astype(np.float32).astype(np.float64))
    np.testing.assert_array_equal(got, want)
    assert (got.sum(1) == 1.0).all()
    # no entry for a weight of zero
    lower = obj.vertex_groups["Lower"].index
    zero = np.flatnonzero(want[:, 1] == 0)
    assert len(zero) and not any(g.group == lower for v in zero for g in obj.data.vertices[v].groups)


def test_split_seams_do_not_tear():
    # The real character is flat shaded: 370 vertices at 130 positions.
    harness.open_fixture("05_real_character")
    obj = bpy.data.objects["Figure"]
    rig = next(m.object for m in obj.modifiers if m.type == 'ARMATURE')
    obj.vertex_groups.clear()
    harness.select_only(obj)
    assert bpy.ops.skinkit.auto_weights() == {'FINISHED'}
    rest = np.array([v.co for v in obj.data.vertices])
    _, inverse = np.unique(np.round(rest, 5), axis=0, return_inverse=True)
    bpy.context.scene.frame_set(0)  # the most posed frame
    posed = harness.evaluated_positions(obj)
    for g in range(inverse.max() + 1):
        members = np.flatnonzero(inverse == g)
        if len(members) > 1:
            spread = np.linalg.norm(posed[members] - posed[members[0]], axis=1).max()
            assert spread < 1e-5, (g, spread)
    # ...in a pose that moves the mesh, or nothing could tear.
    moved = np.linalg.norm(posed - rest, axis=1).max()
    assert rig.pose is not None and moved > 0.05 * harness.bbox_diagonal(rest), moved


def test_options_locked_groups_selected_bones_and_mirror():
    harness.open_fixture("03_humanoid")
    obj = bpy.data.objects["Body"]
    rig = bpy.data.objects["Armature"]
    locked = obj.vertex_groups["Head"]
    before = aw.dense_weights(obj, ["Head"])
    locked.lock_weight = True
    harness.select_only(obj)
    assert bpy.ops.skinkit.auto_weights(keep_locked=True) == {'FINISHED'}
    np.testing.assert_array_equal(aw.dense_weights(obj, ["Head"]), before)
    # The others share what the locked group leaves: every vertex still sums to
    # one, up to half a step of 1/16384 (the others' units) around the locked
    # group's own float weights.
    deform = [b.name for b in rig.data.bones if b.use_deform]
    np.testing.assert_allclose(aw.dense_weights(obj, deform).sum(1), 1.0, atol=0.5 / 16384 + 1e-7)
    # Selected bones only: other groups untouched.
    locked.lock_weight = False
    others = aw.dense_weights(obj, ["Spine", "Chest"])
    from skinkit.blender import compat
    for b in rig.data.bones:
        compat.select_bone(rig, b, b.name.startswith("Thigh"))
    assert bpy.ops.skinkit.auto_weights(only_selected=True) == {'FINISHED'}
    np.testing.assert_array_equal(aw.dense_weights(obj, ["Spine", "Chest"]), others)
    # X mirror: left and right weights mirror each other.
    assert bpy.ops.skinkit.auto_weights(mirror_x=True) == {'FINISHED'}
    names = [b.name for b in rig.data.bones if b.use_deform]
    w = aw.dense_weights(obj, names)
    # Every vertex still sums to one, those on fewer bones than the limit
    # (their unused slots repeat the heaviest bone at weight 0) included.
    assert ((w > 0).sum(1) < 4).sum() > 100
    np.testing.assert_allclose(w.sum(1), 1.0, atol=1e-6)
    co = np.array([v.co for v in obj.data.vertices])
    diag = harness.bbox_diagonal(co)
    key = {tuple(k): i for i, k in enumerate(np.round(co / (1e-4 * diag)).astype(np.int64))}
    swap = [names.index(n.replace(".L", ".X").replace(".R", ".L").replace(".X", ".R")) for n in names]
    pairs = 0
    for i, k in enumerate(np.round(co / (1e-4 * diag)).astype(np.int64)):
        j = key.get((-k[0], k[1], k[2]))
        if j is not None:
            pairs += 1
            assert np.abs(w[i] - w[j][swap]).max() < 1e-3, i
    assert pairs > 100


def test_fan_triangles_read_every_polygon_as_blender_stores_it():
    # The corners come from the .corner_vert attribute on Blender 4+, from the
    # loops on 3.x; one polygon size takes a strided path, mixed sizes the
    # general one. Both against the polygons' own vertices, fan by fan.
    from skinkit.blender.data.mesh import polygon_corners
    from skinkit.blender.features.auto_weights.auto_weights import fan_triangles
    mixed = bpy.data.meshes.new("Mixed")
    verts = [(np.cos(a), np.sin(a), 0.1 * a) for a in np.linspace(0, 6, 12)]
    mixed.from_pydata(verts, [], [(0, 1, 2), (2, 3, 4, 5), (5, 6, 7, 8, 9), (9, 10, 11, 0)])
    quads = bpy.data.meshes.new("Quads")
    grid = [(x, y, 0.0) for y in range(4) for x in range(5)]
    quads.from_pydata(grid, [], [(y * 5 + x, y * 5 + x + 1, y * 5 + x + 6, y * 5 + x + 5)
                                 for y in range(3) for x in range(4)])
    tris = bpy.data.meshes.new("Triangles")
    tris.from_pydata(grid, [], [(0, 1, 6), (6, 5, 0), (7, 8, 13), (2, 3, 9)])
    for mesh in (mixed, quads, tris):
        start, total, corners = polygon_corners(mesh)
        np.testing.assert_array_equal(start, [p.loop_start for p in mesh.polygons])
        np.testing.assert_array_equal(total, [p.loop_total for p in mesh.polygons])
        np.testing.assert_array_equal(corners, [lp.vertex_index for lp in mesh.loops])
        expected = [(p.vertices[0], p.vertices[i], p.vertices[i + 1])
                    for p in mesh.polygons for i in range(1, len(p.vertices) - 1)]
        got = fan_triangles(mesh)
        assert got.shape == (len(expected), 3), mesh.name
        np.testing.assert_array_equal(got, expected)


def test_rigify_rig_weighted_on_its_deform_bones():
    # A rig generated by Rigify (bundled with Blender): hundreds of bones, of
    # which the DEF- ones deform (limbs split in two, face, fingers), their
    # parents often control or mechanism bones. A body of overlapping blobs
    # along every deform bone (separate pieces, as armour or a robot's are).
    # Every vertex weighted, on at most 4 deform bones summing to one; the
    # middle of each limb bone on that bone.
    import addon_utils
    import bmesh
    from mathutils import Matrix
    aw._clear_file()  # (factory settings would unload the add-ons under Blender 5.2)
    addon_utils.enable("rigify", default_set=True)
    bpy.ops.object.armature_human_metarig_add()
    meta = bpy.context.active_object
    assert "FINISHED" in bpy.ops.pose.rigify_generate()
    rig = next(o for o in bpy.data.objects if o.type == 'ARMATURE' and o != meta)
    deform = [b for b in rig.data.bones if b.use_deform]
    assert len(deform) > 100 and all(b.name.startswith("DEF-") for b in deform)
    bm = bmesh.new()
    for b in deform:
        for t in (0.0, 0.25, 0.5, 0.75, 1.0):
            p = b.head_local.lerp(b.tail_local, t)
            bmesh.ops.create_icosphere(bm, subdivisions=1, radius=0.05,
                                       matrix=Matrix.Translation(p))
    mesh = bpy.data.meshes.new("Body")
    bm.to_mesh(mesh)
    bm.free()
    obj = bpy.data.objects.new("Body", mesh)
    bpy.context.scene.collection.objects.link(obj)
    for o in bpy.context.view_layer.objects:
        o.select_set(o in (obj, rig))
    bpy.context.view_layer.objects.active = obj
    assert bpy.ops.skinkit.auto_weights() == {'FINISHED'}
    names = [b.name for b in deform]
    assert sorted(g.name for g in obj.vertex_groups) == sorted(names)
    w = aw.dense_weights(obj, names)
    np.testing.assert_allclose(w.sum(1), 1.0, atol=1e-6)
    assert ((w > 0).sum(1) <= 4).all()
    co = np.array([v.co for v in mesh.vertices])
    for name in ("DEF-thigh.L", "DEF-shin.R", "DEF-upper_arm.L", "DEF-forearm.R"):
        b = rig.data.bones[name]
        mid = np.array(b.head_local.lerp(b.tail_local, 0.5))
        near = np.linalg.norm(co - mid, axis=1) < 0.051
        assert near.sum() >= 12, name
        heaviest = np.array(names)[w[near].argmax(1)]
        assert (heaviest == name).all(), (name, sorted(set(heaviest)))
    assert any(m.type == 'ARMATURE' and m.object == rig for m in obj.modifiers)


def test_errors_are_clear():
    harness.open_fixture("06_weights_corpus")
    obj = bpy.data.objects["Clean"]
    harness.select_only(obj)  # no modifier, no parent, no armature selected
    harness.expect_error(lambda: bpy.ops.skinkit.auto_weights(), "No armature")
    mesh = bpy.data.meshes.new("Empty")
    empty = bpy.data.objects.new("Empty", mesh)
    bpy.context.scene.collection.objects.link(empty)
    empty.modifiers.new("Armature", 'ARMATURE').object = bpy.data.objects["Clean.Rig"]
    harness.select_only(empty)
    harness.expect_error(lambda: bpy.ops.skinkit.auto_weights(), "no vertices")


harness.run(globals())
