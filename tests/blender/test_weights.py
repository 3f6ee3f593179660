# SPDX-License-Identifier: GPL-3.0-or-later
"""The two vertex-group readers (Geometry Nodes, Python loop) give Blender's
own vertex groups as CSR influences, the Armature modifier's groups only, and
refuse bad weights."""

import os
import sys

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import harness  # noqa: E402

from skinkit.blender.data import rig, stack, weights  # noqa: E402
from skinkit.blender.errors import UserError  # noqa: E402


def blender_influences(obj, names):
    """The reference, from Blender's own data: each vertex's groups
    (MeshVertex.groups) that name a bone of names, weight not 0, ordered by
    bone index, as CSR (offsets, bone indices, float32 weights)."""
    index = {n: i for i, n in enumerate(names)}
    bone_of_group = {g.index: index[g.name] for g in obj.vertex_groups if g.name in index}
    offsets, bones, values = [0], [], []
    for v in obj.data.vertices:
        row = sorted((bone_of_group[g.group], g.weight) for g in v.groups
                     if g.group in bone_of_group and g.weight != 0.0)
        bones += [b for b, _ in row]
        values += [w for _, w in row]
        offsets.append(len(bones))
    return np.array(offsets), np.array(bones), np.array(values, dtype=np.float32)


def both(obj, names):
    """Both readers (Geometry Nodes, Python loop) give Blender's own weights."""
    expected = blender_influences(obj, names)
    for by_nodes in (True, False):
        start = len(harness._log)
        got = weights.read_influences(obj, names, by_nodes=by_nodes)
        printed = "".join(harness._log[start:])
        assert "through nodes failed" not in printed, printed  # no silent fallback
        for a, b, what in zip(got, expected, ("offsets", "bones", "weights")):
            np.testing.assert_array_equal(a, b, err_msg="%s reader, %s" % (
                "node" if by_nodes else "loop", what))
    return expected


def test_readers_agree_on_the_fixtures():
    for name, obj_name in (("03_humanoid", "Body"), ("04_messy_rig", "Messy"),
                           ("05_real_character", "Figure")):
        harness.open_fixture(name)
        obj = bpy.data.objects[obj_name]
        mod = stack.armature_modifier(obj)
        names = rig.deform_bone_names(obj, mod.object)
        offsets, bones, values = both(obj, names)
        assert offsets[-1] == len(bones) > len(obj.data.vertices) // 2
    # The reader leaves nothing behind.
    assert not [o for o in bpy.data.objects if o.name.startswith(".SkinKit")]
    assert not [g for g in bpy.data.node_groups if g.name.startswith(".SkinKit")]
    assert bpy.data.objects[obj_name].data.users == 1


def test_several_chunks_name_clashes_and_a_failing_node_path():
    from skinkit.blender.data import updates
    harness.open_fixture("03_humanoid")
    obj = bpy.data.objects["Body"]
    names = rig.deform_bone_names(obj, stack.armature_modifier(obj).object)
    assert len(names) > 8
    saved = weights._CHUNK_FLOATS
    weights._CHUNK_FLOATS = 1  # 8 groups per evaluation: this rig needs two
    try:
        both(obj, names)
        calls = []
        original = weights._reader_group

        def failing_second_chunk(chunk):
            calls.append(chunk)
            if len(calls) == 2:
                raise RuntimeError("simulated failure")
            return original(chunk)
        weights._reader_group = failing_second_chunk
        try:
            fast = weights.read_influences(obj, names, by_nodes=True)  # falls back to the loop
        finally:
            weights._reader_group = original
        assert len(calls) == 2
        for a, b in zip(fast, blender_influences(obj, names)):
            np.testing.assert_array_equal(a, b)
    finally:
        weights._CHUNK_FLOATS = saved
    assert not updates.held()
    assert not [o for o in bpy.data.objects if o.name.startswith(".SkinKit")]
    assert not [g for g in bpy.data.node_groups if g.name.startswith(".SkinKit")]
    # A UV map named like a bound bone: the Named Attribute node would read the
    # UV map, so the loop must be used, and binding still matches Blender.
    obj.data.uv_layers.new(name=names[0])
    obj.data.attributes.new("position_like", 'FLOAT', 'POINT')
    both(obj, names)
    worst = harness.max_errors(obj, [10, 20])
    assert worst["LBS"] < 1e-5 and worst["DQS"] < 1e-4, worst


def test_readers_report_nan_and_missing_groups():
    harness.open_fixture("01_bend_tube")
    obj = bpy.data.objects["Tube"]
    obj.vertex_groups["Lower"].add([7], float("nan"), 'REPLACE')
    for by_nodes in (True, False):
        try:
            weights.read_influences(obj, ["Upper", "Lower"], by_nodes=by_nodes)
            raise AssertionError("a NaN weight must be refused")
        except UserError as e:
            assert "Vertex 7" in str(e) and "'Lower'" in str(e), e
        try:
            weights.read_influences(obj, ["Upper", "Nope"], by_nodes=by_nodes)
            raise AssertionError("a missing group must be refused")
        except UserError as e:
            assert "'Nope'" in str(e), e
    assert not [o for o in bpy.data.objects if o.name.startswith(".SkinKit")]


harness.run(globals())
