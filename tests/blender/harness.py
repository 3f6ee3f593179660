# SPDX-License-Identifier: GPL-3.0-or-later
"""Shared by the Blender test scripts: fixtures, evaluated positions, the
Armature modifier as ground truth, and a tiny runner that exits non-zero on
any failure (Blender's --python-exit-code turns an exception into exit 1)."""

import os
import sys
import tempfile
import traceback

import bpy
import numpy as np

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
FIXTURES = os.path.join(ROOT, "blend_fixtures")


BPY_RUNNER = os.path.join(os.path.dirname(os.path.abspath(__file__)), "bpy_runner.py")


def module_mode():
    """True under PyPI's bpy (Blender as a Python module), which has no binary."""
    return not bpy.app.binary_path


def blender_command(script, args=(), blend=None, addons=()):
    """argv that runs script in a new background Blender of the same version
    as this one: the binary, or this Python with bpy through bpy_runner.py."""
    if module_mode():
        cmd = [sys.executable, BPY_RUNNER]
        if addons:
            cmd += ["--addons", ",".join(addons)]
        if blend:
            cmd += ["--file", blend]
        return cmd + [script, "--"] + list(args)
    cmd = [bpy.app.binary_path, "-b", "--factory-startup", "-noaudio", "--python-exit-code", "1"]
    if blend:
        cmd.append(blend)
    if addons:
        cmd += ["--addons", ",".join(addons)]
    return cmd + ["--python", script, "--"] + list(args)


def factory_reset():
    """File > New with factory settings, SkinKit enabled again: the binary
    keeps add-ons from its command line only the first time, and Blender as
    a module never does."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    if "skinkit" not in bpy.context.preferences.addons:
        import addon_utils
        addon_utils.enable("skinkit", default_set=True)


def fixture_path(name):
    return os.path.join(FIXTURES, name + ".blend")


def open_fixture(name):
    bpy.ops.wm.open_mainfile(filepath=fixture_path(name))


def temp_blend(name):
    return os.path.join(tempfile.mkdtemp(prefix="skinkit_test_"), name + ".blend")


def evaluated_positions(obj):
    """(V,3) float64 positions of obj after its modifier stack, object space."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    mesh = obj.evaluated_get(depsgraph).data
    co = np.empty(len(mesh.vertices) * 3, dtype=np.float32)
    mesh.vertices.foreach_get("co", co)
    return co.reshape(-1, 3).astype(np.float64)


def rest_positions(obj):
    co = np.empty(len(obj.data.vertices) * 3, dtype=np.float32)
    obj.data.vertices.foreach_get("co", co)
    return co.reshape(-1, 3).astype(np.float64)


def bbox_diagonal(positions):
    return float(np.linalg.norm(positions.max(0) - positions.min(0)))


def frames(scene):
    return range(scene.frame_start, scene.frame_end + 1)


def armature_modifier_truth(obj, preserve_volume, frame_list):
    """Blender's own Armature modifier result per frame (obj must be unbound)."""
    mod = next(m for m in obj.modifiers if m.type == 'ARMATURE')
    saved = mod.use_deform_preserve_volume
    mod.use_deform_preserve_volume = preserve_volume
    out = {}
    for f in frame_list:
        bpy.context.scene.frame_set(f)
        out[f] = evaluated_positions(obj)
    mod.use_deform_preserve_volume = saved
    return out


def add_shape_key(obj, name, shape):
    """Adds a shape key (and a Basis first if there is none) whose (V,3)
    coordinates are shape(basis coordinates); returns (key block, coordinates)."""
    if obj.data.shape_keys is None:
        obj.shape_key_add(name="Basis")
    block = obj.shape_key_add(name=name, from_mix=False)
    co = np.empty(len(obj.data.vertices) * 3, dtype=np.float32)
    block.data.foreach_get("co", co)
    keyed = np.ascontiguousarray(shape(co.reshape(-1, 3).copy()), dtype=np.float32)
    block.data.foreach_set("co", keyed.reshape(-1))
    return block, keyed


def scale_axis(axis, factor):
    """A shape for add_shape_key: coordinates scaled along one axis."""
    def shape(co):
        co[:, axis] *= factor
        return co
    return shape


def link_into_new_file(names, library_name="library"):
    """Saves the open file as a library, starts afresh and links the named
    objects from it into the scene (read-only library data); returns them
    by name."""
    library = temp_blend(library_name)
    bpy.ops.wm.save_as_mainfile(filepath=library)
    factory_reset()
    with bpy.data.libraries.load(library, link=True) as (src, dst):
        dst.objects = list(names)
    for o in dst.objects:
        bpy.context.scene.collection.objects.link(o)
    return {o.name: o for o in dst.objects}


def edit_mesh(obj, change):
    """Applies change(bmesh) to obj's mesh outside Edit Mode, as a script would."""
    import bmesh
    bm = bmesh.new()
    bm.from_mesh(obj.data)
    bm.verts.ensure_lookup_table()
    change(bm)
    bm.to_mesh(obj.data)
    bm.free()
    obj.data.update()
    bpy.context.view_layer.update()


def select_only(obj):
    for o in bpy.context.view_layer.objects:
        o.select_set(o == obj)
    bpy.context.view_layer.objects.active = obj


def bind(obj):
    """Runs skinkit.bind on obj alone (active and only selection); returns the result."""
    select_only(obj)
    return bpy.ops.skinkit.bind()


def mesh_objects_with_armature():
    return [o for o in bpy.data.objects
            if o.type == 'MESH' and any(m.type == 'ARMATURE' for m in o.modifiers)]


def armature_modifier_now(obj):
    """Blender's own result for the current state of a bound obj: SkinKit's
    modifier off and the Armature modifier deforming (Vertex Groups on,
    Preserve Volume for DQS) for one evaluation, then back."""
    s = obj.skinkit
    deformer = obj.modifiers[s.deformer_modifier]
    arm_mod = obj.modifiers[s.armature_modifier]
    saved = (arm_mod.use_deform_preserve_volume, arm_mod.use_vertex_groups, arm_mod.show_viewport)
    deformer.show_viewport = False
    arm_mod.show_viewport = arm_mod.use_vertex_groups = True
    arm_mod.use_deform_preserve_volume = s.method == 'DQS'
    truth = evaluated_positions(obj)
    deformer.show_viewport = True
    arm_mod.use_deform_preserve_volume, arm_mod.use_vertex_groups, arm_mod.show_viewport = saved
    return truth


def max_errors(obj, frame_list):
    """Binds obj (unbound) and returns {method: the largest distance, over
    frame_list and vertices, between SkinKit and the Armature modifier, as a
    fraction of the bounding-box diagonal}."""
    truth = {m: armature_modifier_truth(obj, m == "DQS", frame_list) for m in ("LBS", "DQS")}
    diag = bbox_diagonal(rest_positions(obj))
    assert bind(obj) == {'FINISHED'}
    worst = {}
    for method in ("LBS", "DQS"):
        obj.skinkit.method = method
        for f in frame_list:
            bpy.context.scene.frame_set(f)
            err = np.linalg.norm(evaluated_positions(obj) - truth[method][f], axis=1).max()
            worst[method] = max(worst.get(method, 0.0), err / diag)
    return worst


def fcurves(id_block):
    """The F-curves of an ID's action (layered actions of 5.0 included)."""
    from skinkit.blender import compat
    return compat.action_fcurves(id_block) or []


def rna_dump(struct):
    """A property group's saved settings as plain Python values, nested
    groups and collections included (pointers by name), for exact equality."""
    out = {}
    for prop in struct.bl_rna.properties:
        key = prop.identifier
        if key == "rna_type":
            continue
        value = getattr(struct, key)
        if prop.type == 'POINTER':
            if isinstance(value, bpy.types.ID) or value is None:
                out[key] = None if value is None else value.name
            else:
                out[key] = rna_dump(value)
        elif prop.type == 'COLLECTION':
            out[key] = [rna_dump(item) for item in value]
        elif getattr(prop, "is_array", False):
            out[key] = tuple(value)
        else:
            out[key] = value
    return out


def vertex_weights(obj):
    """{group name: {vertex index: weight}} of every vertex group."""
    names = {g.index: g.name for g in obj.vertex_groups}
    out = {name: {} for name in names.values()}
    for v in obj.data.vertices:
        for g in v.groups:
            out[names[g.group]][v.index] = g.weight
    return out


def snapshot(obj):
    """Everything of obj that SkinKit must never lose or change by accident:
    the rest mesh, the weights, the modifier stack, SkinKit's saved settings,
    what the viewport shows and the status message."""
    from skinkit.blender.deformer import live as runtime
    return {
        "rest": rest_positions(obj),
        "weights": vertex_weights(obj),
        "stack": [(m.name, m.type, m.show_viewport, m.show_render) for m in obj.modifiers],
        "settings": rna_dump(obj.skinkit),
        "evaluated": evaluated_positions(obj),
        "status": runtime.status(obj),
    }


def assert_same_snapshot(got, expected, what=""):
    for key in expected:
        a, b = got[key], expected[key]
        if isinstance(b, np.ndarray):
            assert a.shape == b.shape and np.array_equal(a, b), \
                "%s: %s differs (largest change %s)" % (what, key,
                                                       np.abs(a - b).max() if a.shape == b.shape else a.shape)
        else:
            assert a == b, "%s: %s differs:\n  got      %r\n  expected %r" % (what, key, a, b)


def assert_exact_round_trip(obj, frame=None):
    """Saves, starts afresh, reopens: obj's snapshot must be the same, bit
    for bit. Returns the reopened object."""
    name = obj.name
    before = snapshot(obj)
    path = temp_blend("round_trip")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    factory_reset()
    bpy.ops.wm.open_mainfile(filepath=path)
    if frame is not None:
        bpy.context.scene.frame_set(frame)
    obj = bpy.data.objects[name]
    assert_same_snapshot(snapshot(obj), before, "after save and reload")
    return obj


def expect_error(fn, needle):
    """fn() must fail with an operator error (RuntimeError) mentioning needle."""
    try:
        fn()
    except RuntimeError as e:
        assert needle in str(e), "expected %r in %r" % (needle, str(e))
        return
    raise AssertionError("expected an error mentioning %r" % needle)


def run(namespace):
    """Runs every test_* function of the calling module; prints a summary."""
    tests = [(n, f) for n, f in sorted(namespace.items()) if n.startswith("test_") and callable(f)]
    failed = 0
    for name, fn in tests:
        try:
            fn()
            print("PASS %s" % name)
        except Exception:
            failed += 1
            print("FAIL %s" % name)
            traceback.print_exc()
    print("%d passed, %d failed" % (len(tests) - failed, failed))
    sys.stdout.flush()
    if failed:
        sys.exit(1)
