# SPDX-License-Identifier: GPL-3.0-or-later
"""The bake path: armature-only evaluation per frame gives the same positions
as the live deformer, and its PC2 caches load in Blender's Mesh Cache modifier."""

import os
import subprocess
import sys

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import harness  # noqa: E402

from skinkit.blender.errors import UserError  # noqa: E402
from skinkit.blender.features.bake import bake  # noqa: E402
from skinkit.core import point_cache  # noqa: E402


def test_bake_matches_armature_modifier_and_restores_modifiers():
    harness.open_fixture("04_messy_rig")
    obj = bpy.data.objects["Messy"]
    frames = [1, 9, 17, 30]
    truth = harness.armature_modifier_truth(obj, True, frames)
    shown = [m.show_viewport for m in obj.modifiers]
    src = bake.bake_source(obj)
    got = {f: out[(obj.name, "DQS")].copy() for f, out in bake.deform_frames([src], frames, ["DQS"])}
    bake.release(src)
    assert [m.show_viewport for m in obj.modifiers] == shown
    diag = harness.bbox_diagonal(harness.rest_positions(obj))
    for f in frames:
        assert np.linalg.norm(got[f] - truth[f], axis=1).max() / diag < 1e-4, f


def test_pc2_loads_in_mesh_cache_modifier():
    harness.open_fixture("01_bend_tube")
    obj = bpy.data.objects["Tube"]
    frames = list(range(1, 25))
    path = os.path.join(os.path.dirname(harness.temp_blend("x")), "tube.pc2")
    src = bake.bake_source(obj)
    baked = {}
    with point_cache.PC2Writer(path, src.num_vertices, frames[0]) as w:
        for f, out in bake.deform_frames([src], frames, ["LBS"]):
            w.write(out[(obj.name, "LBS")])
            baked[f] = out[(obj.name, "LBS")].copy()
    bake.release(src)
    for m in list(obj.modifiers):
        obj.modifiers.remove(m)
    obj.parent = None
    cache = obj.modifiers.new("Cache", 'MESH_CACHE')
    cache.cache_format = 'PC2'
    cache.filepath = path
    cache.frame_start = frames[0]  # Mesh Cache maps scene frame F to sample F - frame_start
    for f in (1, 12, 24):
        bpy.context.scene.frame_set(f)
        np.testing.assert_allclose(harness.evaluated_positions(obj), baked[f], atol=1e-6)


def world_positions(obj):
    co = harness.evaluated_positions(obj)
    m = np.array(obj.matrix_world)
    return co @ m[:3, :3].T + m[:3, 3]


def test_alembic_export_matches_the_live_deformer():
    from skinkit.blender import compat
    harness.open_fixture("02_twist_forearm")
    obj = bpy.data.objects["Forearm"]
    assert compat.has_alembic() == bool(bpy.app.build_options.alembic)
    if not bpy.app.build_options.alembic:
        try:
            bake.export_alembic([obj], "/nonexistent.abc", 1, 2)
        except UserError as e:
            assert "without Alembic" in str(e)
            harness.skip("this Blender (%s) is built without Alembic: checked the message only"
                         % bpy.app.version_string)
        raise AssertionError("export_alembic without Alembic support must fail clearly")
    harness.bind(obj)
    obj.skinkit.method = 'DQS'
    scene = bpy.context.scene
    frames = (1, 12, 24)
    live = {}
    for f in frames:
        scene.frame_set(f)
        live[f] = world_positions(obj)
    assert np.abs(live[24] - live[1]).max() > 0.1, "the fixture must move"
    path = os.path.join(os.path.dirname(harness.temp_blend("x")), "forearm.abc")
    bake.export_alembic([obj], path, 1, 24)
    for o in list(bpy.data.objects):
        bpy.data.objects.remove(o)
    assert bpy.ops.wm.alembic_import(filepath=path, as_background_job=False) == {'FINISHED'}
    imported = next(o for o in bpy.data.objects if o.type == 'MESH')
    for f in frames:
        scene.frame_set(f)
        np.testing.assert_allclose(world_positions(imported), live[f], atol=1e-5)


def test_main_job_script_runs_and_reports_agreement():
    build = os.environ["BLENDER_USER_SCRIPTS"]
    out = os.path.dirname(harness.temp_blend("x"))
    env = dict(os.environ)
    result = subprocess.run(
        harness.blender_command(os.path.join(harness.ROOT, "scripts", "bake_compare.py"),
                                ["--frames", "1-24", "--out", out],
                                blend=harness.fixture_path("02_twist_forearm"), addons=["skinkit"]),
        capture_output=True, text=True, env=env, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    text = result.stdout
    line = next(l for l in text.splitlines() if l.startswith("agreement"))
    lbs, dqs = (float(x.strip().split()[-1]) for x in line.split(":")[1].split(","))
    assert lbs < 1e-5 and dqs < 1e-4, line
    # The candy wrapper: LBS loses volume at the twisted end, DQS keeps it.
    rows = [l.split() for l in text.splitlines() if l.strip().startswith("24 ")]
    lbs_vol, dqs_vol = float(rows[0][1]), float(rows[0][2])
    assert lbs_vol < -5.0 and abs(dqs_vol) < abs(lbs_vol) / 3, rows[0]
    for m in ("LBS", "DQS"):
        frames, _ = point_cache.read_pc2(os.path.join(out, "Forearm_%s.pc2" % m))
        assert frames.shape[0] == 24
    # It ran with the built add-on: the child finds skinkit where this process
    # did, in BLENDER_USER_SCRIPTS (env is this environment).
    import skinkit
    addons = os.path.realpath(os.path.join(build, "addons"))
    assert os.path.commonpath([os.path.realpath(skinkit.__file__), addons]) == addons, \
        (skinkit.__file__, build)
    assert env["BLENDER_USER_SCRIPTS"] == build



def test_the_bake_is_in_the_panel_and_in_file_export():
    from skinkit.blender.features.bake import ui
    panel = bpy.types.SKINKIT_PT_bake
    assert panel.bl_parent_id == "SKINKIT_PT_skinning" and 'DEFAULT_CLOSED' in panel.bl_options
    assert ui.menu_export in bpy.types.TOPBAR_MT_file_export._dyn_ui_initialize()
    props = bpy.ops.skinkit.bake.get_rna_type().properties.keys()
    for name in ("filepath", "frame_start", "frame_end", "format", "method", "subdivision_levels"):
        assert name in props, name
    assert hasattr(bpy.types, "SKINKIT_OT_play_point_cache")


harness.run(globals())
