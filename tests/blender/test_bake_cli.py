# SPDX-License-Identifier: GPL-3.0-or-later
"""Batch bakes: skinkit.bake writes PC2 and MDD that Blender's Mesh Cache
modifier plays back as the live deformer, a failed bake leaves no file, the
command line wrapper bakes with clear exit codes, and frame chunks baked by
parallel processes merge into exactly the file one process writes."""

import filecmp
import glob
import os
import subprocess
import sys
import tempfile

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import harness  # noqa: E402

from skinkit.blender.features.bake import bake  # noqa: E402

WRAPPER = os.path.join(harness.ROOT, "scripts", "skinkit-bake")


def wrapper_env():
    env = dict(os.environ)
    env["BLENDER"] = bpy.app.binary_path or "bpy:" + sys.executable
    return env


def test_operator_pc2_and_mdd_play_back_in_mesh_cache_as_the_live_deformer():
    for fmt in ("PC2", "MDD"):
        harness.open_fixture("03_humanoid")
        obj = bpy.data.objects["Body"]
        harness.bind(obj)
        obj.skinkit.method = 'DQS'
        live = {}
        for f in (3, 17, 40):
            bpy.context.scene.frame_set(f)
            live[f] = harness.evaluated_positions(obj)
        path = os.path.join(tempfile.mkdtemp(), "{object}." + fmt.lower())
        harness.select_only(obj)
        assert bpy.ops.skinkit.bake(filepath=path, format=fmt) == {'FINISHED'}
        written = path.replace("{object}", "Body")
        assert os.path.exists(written) and not glob.glob(written + ".part*")
        harness.select_only(obj)
        assert bpy.ops.skinkit.unbind() == {'FINISHED'}
        for m in list(obj.modifiers):
            obj.modifiers.remove(m)
        obj.parent = None
        cache = obj.modifiers.new("Cache", 'MESH_CACHE')
        cache.cache_format = fmt
        cache.filepath = written
        cache.frame_start = bpy.context.scene.frame_start
        for f in (3, 17, 40):
            bpy.context.scene.frame_set(f)
            np.testing.assert_allclose(harness.evaluated_positions(obj), live[f], atol=1e-5,
                                       err_msg="%s frame %d" % (fmt, f))


def test_bake_with_shape_keys_and_a_corrective_equals_the_live_deformer():
    from skinkit.core import point_cache
    harness.open_fixture("01_bend_tube")
    obj = bpy.data.objects["Tube"]
    block, _ = harness.add_shape_key(obj, "Wide", harness.scale_axis(0, 1.3))
    block.value = 0.6
    harness.bind(obj)
    bpy.context.scene.frame_set(24)
    target = bpy.data.objects.new("Sculpt", bpy.data.meshes.new("Sculpt"))
    target.data.vertices.add(len(obj.data.vertices))
    bpy.context.scene.collection.objects.link(target)
    target.matrix_world = obj.matrix_world.copy()
    goal = harness.evaluated_positions(obj) * np.array([1.0, 1.05, 1.0])
    target.data.vertices.foreach_set("co", goal.astype(np.float32).reshape(-1))
    harness.select_only(obj)
    assert bpy.ops.skinkit.add_corrective(target_object="Sculpt", name="Bend") == {'FINISHED'}
    frames = list(range(1, 25))
    live = {}
    for f in frames:
        bpy.context.scene.frame_set(f)
        live[f] = harness.evaluated_positions(obj)
    path = os.path.join(tempfile.mkdtemp(), "tube.pc2")
    bake.bake_to_files([obj], frames, "PC2", lambda o: path, progress=False)
    data, _ = point_cache.read_pc2(path)
    for i, f in enumerate(frames):
        np.testing.assert_allclose(data[i], live[f], atol=1e-5, err_msg="frame %d" % f)


def test_a_cancelled_bake_leaves_no_file_and_a_stepped_one_equals_the_fast_path():
    from skinkit.core import point_cache
    harness.open_fixture("02_twist_forearm")
    obj = bpy.data.objects["Forearm"]
    harness.bind(obj)
    folder = tempfile.mkdtemp()
    frames = list(range(1, 25))
    job = bake.BakeJob([obj], frames, "PC2", lambda o: os.path.join(folder, "a.pc2"))
    assert not job.step(5) and job.done == 5
    job.cancel()  # what Esc does in the window
    assert os.listdir(folder) == []
    job = bake.BakeJob([obj], frames, "PC2", lambda o: os.path.join(folder, "stepped.pc2"))
    while not job.step(7):
        pass
    job.finish()
    bake.bake_to_files([obj], frames, "PC2", lambda o: os.path.join(folder, "fast.pc2"),
                       progress=False)
    a, _ = point_cache.read_pc2(os.path.join(folder, "stepped.pc2"))
    b, _ = point_cache.read_pc2(os.path.join(folder, "fast.pc2"))
    np.testing.assert_allclose(a, b, atol=1e-6)
    assert sorted(os.listdir(folder)) == ["fast.pc2", "stepped.pc2"]


def test_direct_path_from_the_actions_equals_blenders_evaluation():
    from skinkit.core import point_cache
    for fixture, name, eligible in (("01_bend_tube", "Tube", True), ("03_humanoid", "Body", True),
                                    ("04_messy_rig", "Messy", False)):
        harness.open_fixture(fixture)
        obj = bpy.data.objects[name]
        scene = bpy.context.scene
        frames = list(range(scene.frame_start, scene.frame_end + 1))
        # The reference: Blender's own Armature modifier on every frame.
        truth = harness.armature_modifier_truth(obj, False, frames)
        diag = harness.bbox_diagonal(harness.rest_positions(obj))
        harness.bind(obj)
        assert obj.skinkit.method == 'LBS'
        src = bake.bake_source(obj)
        assert (bake.direct_poses(src, frames) is not None) == eligible, fixture
        bake.release(src)
        folder = tempfile.mkdtemp()
        out = {}
        for direct in (True, False):
            job = bake.BakeJob([obj], frames, "PC2",
                               lambda o: os.path.join(folder, "%s.pc2" % direct))
            job.run(direct=direct)
            out[direct] = point_cache.read_pc2(job.finish()[name])[0]
            for i, f in enumerate(frames):
                err = np.linalg.norm(out[direct][i] - truth[f], axis=1).max() / diag
                assert err < 1e-5, "%s, direct=%s, frame %d: %.3g of the diagonal from " \
                    "the Armature modifier" % (fixture, direct, f, err)


def test_bbone_bake_takes_the_serial_path_and_equals_the_live_deformer():
    from skinkit.core import point_cache
    harness.open_fixture("01_bend_tube")
    obj = bpy.data.objects["Tube"]
    bpy.data.objects["Armature"].data.bones["Lower"].bbone_segments = 4
    harness.bind(obj)
    frames = list(range(1, 25))
    live = {}
    for f in frames:
        bpy.context.scene.frame_set(f)
        live[f] = harness.evaluated_positions(obj)
    src = bake.bake_source(obj)
    assert src.slots.has_bbones and bake.direct_poses(src, frames) is None
    bake.release(src)
    path = os.path.join(tempfile.mkdtemp(), "tube.pc2")
    bake.bake_to_files([obj], frames, "PC2", lambda o: path, progress=False)
    data, _ = point_cache.read_pc2(path)
    for i, f in enumerate(frames):
        np.testing.assert_allclose(data[i], live[f], atol=1e-5, err_msg="frame %d" % f)


def test_a_failed_bake_leaves_no_file():
    harness.open_fixture("01_bend_tube")
    obj = bpy.data.objects["Tube"]
    obj.vertex_groups["Lower"].add([0], float("nan"), 'REPLACE')  # bad weight: bind fails
    folder = tempfile.mkdtemp()
    path = os.path.join(folder, "tube.pc2")
    try:
        bake.bake_to_files([obj], list(range(1, 25)), "PC2", lambda o: path)
    except Exception as e:
        assert "weight" in str(e).lower(), e
    else:
        raise AssertionError("the bake should have failed")
    assert os.listdir(folder) == []


def test_command_line_bakes_with_clear_exit_codes():
    folder = tempfile.mkdtemp()
    out = os.path.join(folder, "{blend}_{object}.{ext}")
    fixture = harness.fixture_path("02_twist_forearm")
    ok = subprocess.run([WRAPPER, fixture, "--frames", "1-24", "--format", "mdd", "--out", out],
                        capture_output=True, text=True, env=wrapper_env(), timeout=300)
    assert ok.returncode == 0, ok.stdout[-2000:] + ok.stderr[-2000:]
    from skinkit.core import point_cache
    data, times = point_cache.read_mdd(os.path.join(folder, "02_twist_forearm_Forearm.mdd"))
    assert data.shape[0] == 24 and np.isfinite(data).all()
    bad = subprocess.run([WRAPPER, fixture, "--frames", "x-y"], capture_output=True, text=True,
                         env=wrapper_env(), timeout=300)
    assert bad.returncode == 2 and "--frames" in bad.stderr, (bad.returncode, bad.stderr[-500:])
    abc = subprocess.run([WRAPPER, fixture, "--frames", "1-5", "--format", "abc", "--out", out],
                         capture_output=True, text=True, env=wrapper_env(), timeout=300)
    # Which outcome is right comes from Blender's build, not from SkinKit's check.
    if bpy.app.build_options.alembic:
        assert abc.returncode == 0 and os.path.exists(
            os.path.join(folder, "02_twist_forearm_all.abc")), abc.stderr[-1000:]
    else:
        assert abc.returncode == 3 and "Alembic" in abc.stderr, abc.stderr[-1000:]
    missing = subprocess.run([WRAPPER, fixture, "--object", "Nobody", "--out", out],
                             capture_output=True, text=True, env=wrapper_env(), timeout=300)
    assert missing.returncode == 2 and "Nobody" in missing.stderr, missing.stderr[-500:]


def run_wrapper(*args):
    return subprocess.run([WRAPPER] + list(args), capture_output=True, text=True,
                          env=wrapper_env(), timeout=300)


def test_help_needs_no_blend_file_and_bad_arguments_exit_2_writing_nothing():
    for args in (["--help"], ["-h"], [harness.fixture_path("01_bend_tube"), "--help"]):
        r = run_wrapper(*args)
        assert r.returncode == 0 and "usage: skinkit-bake" in r.stdout and "exit codes" in r.stdout, \
            (args, r.returncode, r.stdout[-300:], r.stderr[-300:])
    r = run_wrapper()
    assert r.returncode == 2 and "no .blend file" in r.stderr, r.stderr
    fixture = harness.fixture_path("01_bend_tube")
    folder = tempfile.mkdtemp()
    out = os.path.join(folder, "{object}.{ext}")
    for args, needle in ((["--chunk", "a/b"], "--chunk"), (["--chunk", "3"], "--chunk"),
                         (["--chunk", "4/3"], "1 <= i <= n"), (["--subdivide", "-1"], "--subdivide"),
                         (["--subdivide", "x"], "--subdivide"), (["--frames", "9-2"], "empty"),
                         (["--format", "abc", "--chunk", "1/2"], "--chunk"),
                         (["--out", os.path.join(folder, "{nope}.pc2")], "{nope}"),
                         (["--object", "Armature"], "not a mesh")):
        r = run_wrapper(fixture, "--out", out, *args)
        assert r.returncode == 2 and needle in r.stderr and "Traceback" not in r.stderr, \
            (args, r.returncode, r.stderr[-800:])
    assert os.listdir(folder) == []


def two_tubes_blend():
    """A saved file with two bound-able tubes on one armature."""
    harness.open_fixture("01_bend_tube")
    obj = bpy.data.objects["Tube"]
    other = obj.copy()
    other.data = obj.data.copy()
    other.name = "Tube2"
    bpy.context.scene.collection.objects.link(other)
    path = harness.temp_blend("two_tubes")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    return path


def test_several_meshes_to_one_file_is_refused_before_anything_is_written():
    blend = two_tubes_blend()
    folder = tempfile.mkdtemp()
    r = run_wrapper(blend, "--frames", "1-4", "--out", os.path.join(folder, "one.pc2"))
    assert r.returncode == 2 and "{object}" in r.stderr and "Traceback" not in r.stderr, \
        r.stderr[-800:]
    assert os.listdir(folder) == []
    r = run_wrapper(blend, "--frames", "1-4", "--out", os.path.join(folder, "{object}.pc2"))
    assert r.returncode == 0, r.stderr[-800:]
    assert sorted(os.listdir(folder)) == ["Tube.pc2", "Tube2.pc2"]
    from skinkit.core import point_cache
    for name in ("Tube", "Tube2"):
        data, _ = point_cache.read_pc2(os.path.join(folder, name + ".pc2"))
        assert data.shape == (4, len(bpy.data.objects[name].data.vertices), 3)


def test_alembic_makes_its_folder():
    from skinkit.blender import compat
    if not compat.has_alembic():
        return  # test_command_line_bakes_with_clear_exit_codes checks the message
    folder = os.path.join(tempfile.mkdtemp(), "not", "there")
    r = run_wrapper(harness.fixture_path("02_twist_forearm"), "--frames", "1-3", "--format", "abc",
                    "--out", os.path.join(folder, "{blend}.{ext}"))
    assert r.returncode == 0 and os.path.exists(os.path.join(folder, "02_twist_forearm.abc")), \
        r.stderr[-800:]


def test_a_subdivided_bake_writes_the_mesh_it_plays_on():
    from skinkit.core import point_cache
    folder = tempfile.mkdtemp()
    r = run_wrapper(harness.fixture_path("01_bend_tube"), "--frames", "3-12", "--subdivide", "1",
                    "--out", os.path.join(folder, "{object}.{ext}"))
    assert r.returncode == 0, r.stderr[-1500:]
    assert sorted(os.listdir(folder)) == ["Tube.pc2", "Tube.subdivided.blend"], os.listdir(folder)
    data, _ = point_cache.read_pc2(os.path.join(folder, "Tube.pc2"))
    harness.factory_reset()
    scene = bpy.context.scene
    with bpy.data.libraries.load(os.path.join(folder, "Tube.subdivided.blend")) as (src, dst):
        dst.objects = list(src.objects)
    (obj,) = dst.objects
    scene.collection.objects.link(obj)
    assert len(obj.data.vertices) == data.shape[1] > 514
    for i, f in enumerate(range(3, 13)):
        scene.frame_set(f)
        np.testing.assert_allclose(harness.evaluated_positions(obj), data[i], atol=1e-6,
                                   err_msg="frame %d" % f)


def test_chunks_from_parallel_processes_merge_into_the_single_process_file():
    folder = tempfile.mkdtemp()
    fixture = harness.fixture_path("03_humanoid")
    whole = os.path.join(folder, "whole.pc2")
    merged = os.path.join(folder, "merged.pc2")
    one = subprocess.run([WRAPPER, fixture, "--frames", "1-40", "--out", whole],
                         capture_output=True, text=True, env=wrapper_env(), timeout=300)
    assert one.returncode == 0, one.stderr[-2000:]
    jobs = [subprocess.Popen([WRAPPER, fixture, "--frames", "1-40", "--chunk", "%d/3" % i,
                              "--out", merged], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             env=wrapper_env()) for i in (1, 2, 3)]
    for j in jobs:
        _, err = j.communicate(timeout=300)
        assert j.returncode == 0, err[-2000:]
    assert len(glob.glob(merged + ".chunk-*")) == 3
    m = subprocess.run([WRAPPER, "--merge", merged], capture_output=True, text=True, timeout=300)
    assert m.returncode == 0, m.stderr
    assert filecmp.cmp(whole, merged, shallow=False)
    assert not glob.glob(merged + ".chunk-*")


harness.run(globals())
