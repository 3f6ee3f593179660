# SPDX-License-Identifier: GPL-3.0-or-later
"""Shared by the Blender test scripts: fixtures, evaluated positions, the
Armature modifier as ground truth, and a tiny runner that exits non-zero on
any failure (Blender's --python-exit-code turns an exception into exit 1).

SkinKit's handlers never raise into Blender: they print the traceback, and
the status says "SkinKit internal error". So the runner watches everything
written to sys.stdout and sys.stderr from the import of this module on: a
test during which a traceback or an internal error was printed fails, even
if its assertions held (one that provokes a traceback on purpose says so
with expect_traceback). A script that runs no test fails; a test that
cannot run on this Blender calls skip(), and the script exits with
SKIP_EXIT (ctest's SKIP_RETURN_CODE) so the skip is reported, not passed.
tests/blender/run_blender_test.sh checks the whole output once more."""

import contextlib
import os
import sys
import tempfile
import traceback

import bpy
import numpy as np

TRACEBACK = "Traceback (most recent call last)"
INTERNAL_ERROR = "SkinKit internal error"
SKIP_EXIT = 77  # ctest's SKIP_RETURN_CODE for the Blender tests (tests/CMakeLists.txt)


class _Recorder:
    """A stream that writes through to the real one and keeps a copy."""

    def __init__(self, stream, log):
        self._stream = stream
        self._log = log

    def write(self, text):
        self._log.append(text)
        return self._stream.write(text)

    def __getattr__(self, name):
        return getattr(self._stream, name)


_log = []            # every piece of text written to sys.stdout/sys.stderr
_declared = []       # (start, end) spans of _log a test said would hold a traceback
if not isinstance(sys.stdout, _Recorder):
    sys.stdout = _Recorder(sys.stdout, _log)
    sys.stderr = _Recorder(sys.stderr, _log)


def _undeclared_problems(start, end):
    """The tracebacks and internal errors printed in _log[start:end] outside
    the declared spans, as short excerpts."""
    pieces, pos = [], start
    for a, b in sorted(_declared):
        if b <= pos or a >= end:
            continue
        pieces.append("".join(_log[pos:max(pos, a)]))
        pos = max(pos, b)
    pieces.append("".join(_log[pos:end]))
    text = "".join(pieces)
    found = []
    for needle in (TRACEBACK, INTERNAL_ERROR):
        i = text.find(needle)
        if i >= 0:
            found.append(text[max(0, i - 200):i + 1200])
    return found


@contextlib.contextmanager
def expect_traceback(needle):
    """For a test that provokes a traceback on purpose (a handler that must
    survive an exception): the block must print one that mentions needle,
    and it does not fail the test."""
    for stream in (sys.stdout, sys.stderr):
        stream.flush()
    start = len(_log)
    yield
    for stream in (sys.stdout, sys.stderr):
        stream.flush()
    text = "".join(_log[start:])
    assert TRACEBACK in text and needle in text, \
        "expected a traceback mentioning %r, got:\n%s" % (needle, text[-2000:])
    _declared.append((start, len(_log)))


class Skipped(Exception):
    pass


def skip(reason):
    """Ends the calling test as skipped (the script then exits with SKIP_EXIT)."""
    raise Skipped(reason)


def assert_status(obj, expected):
    """obj's status is expected, word for word (a fragment such as 'Lower'
    would also be found in an internal error about a KeyError('Lower'))."""
    from skinkit.blender.deformer import live
    message = live.status(obj)
    assert message == expected, "status:\n  got      %r\n  expected %r" % (message, expected)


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
    from skinkit.blender.deformer import live
    return {
        "rest": rest_positions(obj),
        "weights": vertex_weights(obj),
        "stack": [(m.name, m.type, m.show_viewport, m.show_render) for m in obj.modifiers],
        "settings": rna_dump(obj.skinkit),
        "evaluated": evaluated_positions(obj),
        "status": live.status(obj),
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


def _internal_errors():
    live = sys.modules.get("skinkit.blender.deformer.live")  # absent: no status to read
    if live is None:
        return []
    return [m for m in live._messages.values() if INTERNAL_ERROR in m]


def run(namespace):
    """Runs every test_* function of the calling module; prints a summary
    and exits 1 on a failure, SKIP_EXIT if a test skipped and none failed.
    A test fails on an exception, and on a traceback or a SkinKit internal
    error printed during it (or a status that says so at its end)."""
    tests = [(n, f) for n, f in sorted(namespace.items()) if n.startswith("test_") and callable(f)]
    failed, skipped, passed = [], [], 0
    before = _undeclared_problems(0, len(_log))
    if before:
        failed.append("(before the first test)")
        print("FAIL before the first test: printed\n" + "\n---\n".join(before))
    for name, fn in tests:
        start = len(_log)
        skip_reason = None
        try:
            try:
                fn()
            except Skipped as e:
                skip_reason = str(e)
            finally:
                for stream in (sys.stdout, sys.stderr):
                    stream.flush()
                end = len(_log)
            problems = _undeclared_problems(start, end)
            problems += ["a status says: %s" % m for m in _internal_errors()]
            if problems:
                raise AssertionError("printed during the test (an error was swallowed):\n"
                                     + "\n---\n".join(problems))
            if skip_reason is not None:
                skipped.append(name)
                print("SKIP %s: %s" % (name, skip_reason))
            else:
                print("PASS %s" % name)
                passed += 1
        except Exception:
            failed.append(name)
            print("FAIL %s" % name)
            traceback.print_exc()
    for stream in (sys.stdout, sys.stderr):
        stream.flush()
    spans = ["".join(_log[a:b]) for a, b in _declared]
    declared = (sum(t.count(TRACEBACK) for t in spans), sum(t.count(INTERNAL_ERROR) for t in spans))
    if not tests:
        failed.append("(no test)")
        print("FAIL this script defines no test_* function")
    print("%d passed, %d failed, %d skipped" % (passed, len(failed), len(skipped)))
    # For run_blender_test.sh, which counts the tracebacks in the whole output.
    print("harness: %d tests ran, %d expected tracebacks, %d expected internal errors"
          % ((len(tests),) + declared))
    sys.stdout.flush()
    if failed:
        sys.exit(1)
    if skipped:
        sys.exit(SKIP_EXIT)

