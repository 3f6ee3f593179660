# SPDX-License-Identifier: GPL-3.0-or-later
"""Compare: a second method live beside the first, its heat map and figures,
checked against Blender's own Armature modifier and independent numpy
computations; everything removed when turned off; files saved with Compare
on open cleanly with and without the add-on."""

import os
import subprocess
import sys
import tempfile

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import harness  # noqa: E402

from skinkit.blender.features.compare import compare  # noqa: E402


def world(obj):
    co = harness.evaluated_positions(obj)
    m = np.array(obj.matrix_world)
    return co @ m[:3, :3].T + m[:3, 3]


def second(obj):
    """The second method's positions, as written for the companion."""
    attr = obj.skinkit.compare_object.data.attributes["skinkit_position"]
    co = np.empty(len(attr.data) * 3, dtype=np.float32)
    attr.data.foreach_get("vector", co)
    return co.reshape(-1, 3).astype(np.float64)


def heat(obj):
    attr = obj.data.color_attributes[compare.HEAT_ATTRIBUTE]
    c = np.empty(len(attr.data) * 4, dtype=np.float32)
    attr.data.foreach_get("color", c)
    return c.reshape(-1, 4)


def signed_volume(p, tris):
    a, b, c = p[tris[:, 0]], p[tris[:, 1]], p[tris[:, 2]]
    return float(np.sum(a * np.cross(b, c)) / 6.0)


def triangles(obj):
    # Fan triangulation of the polygons: independent of Blender's own.
    tris = []
    for poly in obj.data.polygons:
        v = list(poly.vertices)
        tris += [(v[0], v[i], v[i + 1]) for i in range(1, len(v) - 1)]
    return np.array(tris)


def setup(fixture="02_twist_forearm", name="Forearm"):
    harness.open_fixture(fixture)
    obj = bpy.data.objects[name]
    return obj


def test_second_method_heat_map_and_figures():
    obj = setup()
    truth = {m: harness.armature_modifier_truth(obj, m == "DQS", [1, 24]) for m in ("LBS", "DQS")}
    harness.bind(obj)
    s = obj.skinkit
    s.method = 'LBS'
    s.compare_method = 'DQS'
    s.compare = True
    other = s.compare_object
    assert other is not None and other.parent == obj and compare.HEAT_ATTRIBUTE in obj.data.color_attributes
    scene = bpy.context.scene
    rest = harness.rest_positions(obj)
    diag = harness.bbox_diagonal(rest)
    tris = triangles(obj)

    scene.frame_set(1)
    fig = compare.figures[obj.name]
    assert fig.max_distance < 1e-6 * diag
    assert np.allclose(heat(obj)[:, :3], heat(obj)[0, :3])  # one colour at rest: cold

    scene.frame_set(24)
    a, b = harness.evaluated_positions(obj), second(obj)
    # The suite's own bounds against the Armature modifier (harness.max_errors users).
    assert np.abs(a - truth["LBS"][24]).max() < 1e-5 * diag, np.abs(a - truth["LBS"][24]).max()
    assert np.abs(b - truth["DQS"][24]).max() < 1e-4 * diag
    d = np.linalg.norm(a - b, axis=1)
    fig = compare.figures[obj.name]
    assert abs(fig.max_distance - d.max()) < 1e-5 and abs(fig.mean_distance - d.mean()) < 1e-5
    v0 = signed_volume(rest, tris)
    for method, p in (("LBS", a), ("DQS", b)):
        assert abs(fig.volume[method] - 100 * (signed_volume(p, tris) / v0 - 1)) < 0.05, method
    assert fig.volume["LBS"] < -5 and abs(fig.volume["DQS"]) < 2  # the candy wrapper
    colors = heat(obj)
    hot, cold = int(np.argmax(d)), int(np.argmin(d))
    assert colors[hot, 0] > 0.5 and colors[hot, 1] < 0.1 and colors[hot, 2] < 0.1, colors[hot]  # red
    assert colors[cold, 2] > colors[cold, 0], colors[cold]  # blue
    assert abs(fig.heat_scale - d.max()) < 1e-5

    # Posing a bone (no frame change) updates the comparison too.
    wrist = bpy.data.objects["Armature"].pose.bones["Wrist"]
    saved = tuple(wrist.rotation_quaternion)
    wrist.rotation_quaternion = (1.0, 0.0, 0.0, 0.0)
    bpy.context.view_layer.update()
    assert compare.figures[obj.name].max_distance < 1e-5 * diag
    wrist.rotation_quaternion = saved
    bpy.context.view_layer.update()
    assert abs(compare.figures[obj.name].max_distance - d.max()) < 1e-5

    # A user range: the hottest colour at that distance.
    s.compare_auto_range = False
    s.compare_range = float(d.max() / 2)
    assert (heat(obj)[d >= d.max() / 2, 0] > 0.5).all()

    # Side by side: the copy moves by the offset, in the mesh's space.
    s.compare_side_by_side = True
    s.compare_offset = (0.7, 0.0, 0.0)
    bpy.context.view_layer.update()
    np.testing.assert_allclose(world(other) - world(obj) - (b - a), np.tile([0.7, 0, 0], (len(a), 1)),
                               atol=1e-5)

    # The most affected vertices.
    harness.select_only(obj)
    assert bpy.ops.skinkit.compare_select(fraction=0.5) == {'FINISHED'}
    selected = np.zeros(len(obj.data.vertices), dtype=bool)
    obj.data.vertices.foreach_get("select", selected)
    assert selected.sum() == (d >= 0.5 * d.max()).sum() > 0

    # Off: everything Compare made is gone.
    mesh_name = other.data.name
    s.compare = False
    assert s.compare_object is None and companion_count() == 0
    assert mesh_name not in bpy.data.meshes and compare.MATERIAL not in bpy.data.materials
    assert compare.HEAT_ATTRIBUTE not in obj.data.color_attributes


def companion_count():
    return sum(1 for o in bpy.data.objects if o.name.endswith("(SkinKit Compare)"))


def test_stress_shows_where_lbs_collapses():
    obj = setup()
    harness.bind(obj)
    s = obj.skinkit
    s.method = 'LBS'
    s.compare = True
    s.compare_heat = 'STRESS'
    bpy.context.scene.frame_set(24)
    fig = compare.figures[obj.name]
    assert fig.heat_mode == 'STRESS' and fig.heat_scale > 0.05
    colors = heat(obj)
    # The twisted middle of the forearm shrinks under LBS: blue there (red < blue).
    rest = harness.rest_positions(obj)
    middle = np.abs(rest[:, 1] - 1.0) < 0.1
    assert (colors[middle, 0] < colors[middle, 2]).mean() > 0.8


def test_saved_with_compare_on_opens_with_and_without_the_addon():
    obj = setup()
    harness.bind(obj)
    obj.skinkit.compare = True
    bpy.context.scene.frame_set(20)
    shown = second(obj)
    path = harness.temp_blend("compare")
    bpy.ops.wm.save_as_mainfile(filepath=path)

    harness.factory_reset()
    bpy.ops.wm.open_mainfile(filepath=path)
    obj = bpy.data.objects["Forearm"]
    assert obj.skinkit.compare and companion_count() == 1
    np.testing.assert_allclose(second(obj), shown, atol=1e-6)
    bpy.context.scene.frame_set(5)
    bpy.context.scene.frame_set(20)
    np.testing.assert_allclose(second(obj), shown, atol=1e-5)

    inner = os.path.join(tempfile.mkdtemp(), "inner.py")
    with open(inner, "w") as f:
        f.write("import bpy, sys\n"
                "assert 'skinkit' not in bpy.context.preferences.addons\n"
                "other = next(o for o in bpy.data.objects if o.name.endswith('(SkinKit Compare)'))\n"
                "bpy.context.scene.frame_set(7)\n"
                "bpy.context.evaluated_depsgraph_get()\n"
                "print('COMPANION-VERTICES', len(other.data.attributes['skinkit_position'].data))\n")
    result = subprocess.run(harness.blender_command(inner, blend=path), capture_output=True,
                            text=True, timeout=300)
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-2000:]
    assert "COMPANION-VERTICES %d" % len(obj.data.vertices) in result.stdout
    assert "Traceback" not in result.stderr and "Traceback" not in result.stdout


def test_unbind_with_compare_on_removes_everything():
    obj = setup()
    harness.bind(obj)
    obj.skinkit.compare = True
    assert companion_count() == 1
    harness.select_only(obj)
    assert bpy.ops.skinkit.unbind() == {'FINISHED'}
    assert companion_count() == 0 and not obj.skinkit.compare
    assert compare.HEAT_ATTRIBUTE not in obj.data.color_attributes


harness.run(globals())
