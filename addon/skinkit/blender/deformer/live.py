# SPDX-License-Identifier: GPL-3.0-or-later
"""The live deformer: per bound object, a cache built once (native skin,
bone lookup, buffers) and an update that gathers the pose, deforms natively
and writes the positions SkinKit's Geometry Nodes modifier sets.

Nothing here is saved: after loading a file or undoing, caches are rebuilt
from Object.skinkit and the mesh. Errors never raise out of an update: the
mesh is put back at rest and the message is kept for the panel.
"""

import sys
import traceback

import bpy
import numpy as np

from .. import compat
from ..data import shape_keys, stack, updates
from ..data.mesh import rest_positions, topology_counts, topology_signature
from ..data.rig import armature_signature, deform_bone_names
from ..data.shape_keys import ShapeKeyRest
from ..errors import UserError
from . import hooks
from .mesh_skin import MeshSkin, dqs_scale_mode


def _topology_changed(obj, bound_vertices):
    now = len(obj.data.vertices)
    what = ("bound to %d vertices, it has %d now" % (bound_vertices, now) if now != bound_vertices
            else "vertices, edges or faces were added, removed or reordered")
    return ("The mesh topology of '%s' changed after binding (%s). Press Rebind to bind the new "
            "mesh, or undo the edit." % (obj.name, what))


def _effective_bones(obj):
    """The bound bones that deform now. Raises UserError if a bound bone is gone
    or a bone that was not bound deforms now (both need a Rebind)."""
    s = obj.skinkit
    bones = s.armature.data.bones
    bound = [b.name for b in s.bones]
    missing = [n for n in bound if n not in bones]
    if missing:
        raise UserError("Bone '%s' is missing from armature '%s' (renamed or deleted). Press "
                        "Rebind to bind the current bones, or undo." % (missing[0], s.armature.name))
    bound_set = set(bound)
    new = [n for n in deform_bone_names(obj, s.armature) if n not in bound_set]
    if new:
        raise UserError("Bone '%s' of '%s' deforms '%s' now but was not bound. Press Rebind."
                        % (new[0], s.armature.name, obj.name))
    return [n for n in bound if bones[n].use_deform]


class _Cache:
    """Bind-time data of one object; valid while its mesh, mode and binding stay."""

    def __init__(self, obj, depsgraph, skin=None, fast_read=False):
        """Builds the MeshSkin (weights, skin) with depsgraph, or takes skin."""
        s = obj.skinkit
        self.mode = obj.mode
        self.mesh = obj.data
        self.failure = None
        self.skin = None
        self.last_state = None
        self.needs_check = False  # check bones on every update until an error clears
        mesh = obj.data
        self.counts = topology_counts(mesh)
        if not compat.is_editable(mesh):
            self.failure = _read_only(obj)
            return
        if len(mesh.vertices) != s.vertex_count or topology_signature(mesh) != s.topology:
            self.failure = _topology_changed(obj, s.vertex_count)
            return
        if s.armature is None or s.armature.type != 'ARMATURE':
            self.failure = _armature_missing(obj)
            return
        self.armature_signature = armature_signature(s.armature)
        try:
            self.skin = skin or MeshSkin(obj, s.armature, _effective_bones(obj),
                                         s.max_influences, depsgraph, fast_read,
                                         smooth_pruning=s.smooth_pruning)
        except UserError as e:
            self.failure = str(e)
            return
        self.out = np.empty((self.skin.num_vertices, 3), dtype=np.float32)

    def close(self):
        if self.skin is not None:
            self.skin.close()
            self.skin = None


_caches = {}    # object name -> _Cache
_messages = {}  # object name -> last error text (absent when fine)
_rested = {}    # object name -> what _to_rest last showed, while an error lasts


def status(obj):
    """The current error message for obj, or '' when it deforms fine."""
    return _messages.get(obj.name, "")


def clear():
    """Forgets every cache (after load, undo, unregister)."""
    for name in set(_caches) | set(_messages) | set(_rested):
        _forget_name(name)


def adopt(obj, skin):
    """Makes a just-bound obj's live cache from the MeshSkin its bind built,
    so binding reads the weights once, then deforms it."""
    forget(obj)
    _caches[obj.name] = _Cache(obj, None, skin)  # no evaluation here: handlers would race it
    request_update(obj)


def forget(obj):
    _forget_name(obj.name)


def _forget_name(name):
    cache = _caches.pop(name, None)
    if cache is not None:
        cache.close()
    _messages.pop(name, None)
    _rested.pop(name, None)
    for observer in hooks.frame_observers:
        observer.forget(name)


def _armature_missing(obj):
    # One text whether the armature just went or the file was saved without it.
    arm = obj.skinkit.armature
    if arm is not None and arm.type != 'ARMATURE':
        return ("The armature of '%s' is set to '%s', which is not an armature. Unbind, or "
                "Rebind to an armature." % (obj.name, arm.name))
    return ("The armature of '%s' is missing from the scene (deleted?). Restore it, Unbind, or "
            "Rebind to another armature." % obj.name)


def _read_only(obj):
    where = "'%s'" % obj.data.library.name if obj.data.library is not None else "a library"
    return ("'%s' is linked from %s, which Blender keeps read-only, so SkinKit cannot deform "
            "it live here; it shows the shape it was saved with. Bake a point cache in the "
            "library file, or Unbind there to use Blender's Armature modifier." % (obj.name, where))


def _report(obj, message):
    if _messages.get(obj.name) != message:
        print("SkinKit: %s" % message, file=sys.stderr)
    _messages[obj.name] = message


def _to_rest(obj, cache, depsgraph):
    """Shows the mesh's undeformed shape (after its shape keys) through
    SkinKit's modifier. Writes only when what is shown would change (vertex
    count, shape-key values, attribute gone), so that an error that persists
    does not keep tagging the mesh for updates."""
    if cache is not None:
        cache.last_state = None
    mesh = obj.data
    if not compat.is_editable(mesh):
        return  # nothing can be shown differently: Blender drops the writes
    keys = shape_keys.state(obj, depsgraph)
    key = (len(mesh.vertices), None if keys is None else (keys[0].tobytes(), keys[1]))
    if _rested.get(obj.name) == key and mesh.attributes.get(stack.ATTRIBUTE) is not None:
        return
    positions = rest_positions(mesh)
    if keys is not None:
        shape = ShapeKeyRest(obj)
        if shape.supported:
            positions = shape.rest(keys)
    stack.write_positions(mesh, positions)
    _rested[obj.name] = key


def update_object(obj, depsgraph, scene=None, structure=True, fast_read=False, solved=None):
    """Deforms obj for the current pose if anything it depends on changed.
    structure: also check the armature's bones (names, rest matrices, Deform,
    B-Bone segments) against the binding; off on plain frame changes, which
    cannot change them. fast_read: a cache built now may read weights through
    Geometry Nodes (not from inside depsgraph handlers)."""
    s = obj.skinkit
    if not s.bound or obj.type != 'MESH':
        return
    cache = _caches.get(obj.name)
    if obj.mode == 'EDIT':
        if cache is not None:
            cache.mode = 'EDIT'  # rebuilt (rest shape, weights, topology check) on leaving
        return
    if cache is not None:
        structure = structure or cache.needs_check
        stale = cache.mode != obj.mode or cache.mesh != obj.data
        arm = obj.skinkit.armature
        if not stale and structure and arm is not None and arm.type == 'ARMATURE':
            # A failed binding is retried, and a changed rest pose rebuilds.
            stale = cache.failure is not None or (
                armature_signature(arm) != cache.armature_signature)
        if stale:
            forget(obj)  # rebuilt from the current mesh, weights and rest pose
            cache = None
    try:
        if cache is None:
            cache = _caches[obj.name] = _Cache(obj, depsgraph, fast_read=fast_read)
        if cache.failure:
            _report(obj, cache.failure)
            _to_rest(obj, cache, depsgraph)
            return
        _deform(obj, cache, depsgraph, scene or bpy.context.scene, structure, solved)
    except UserError as e:
        _report(obj, str(e))
        _to_rest(obj, cache, depsgraph)
        if cache is not None:
            cache.needs_check = True
    except ValueError as e:  # the native library refused this frame's input
        _report(obj, "Cannot deform '%s': %s" % (obj.name, e))
        _to_rest(obj, cache, depsgraph)
    except Exception as e:  # a handler must never raise into Blender
        if obj.name not in _messages:
            traceback.print_exc()
        _report(obj, "SkinKit internal error on '%s': %s" % (obj.name, e))
        try:
            _to_rest(obj, cache, depsgraph)
        except Exception:
            traceback.print_exc()


def _deform(obj, cache, depsgraph, scene, structure, solved=None):
    s = obj.skinkit
    mesh = obj.data
    if topology_counts(mesh) != cache.counts:
        raise UserError(_topology_changed(obj, cache.counts[0]))
    if mesh.users > 1:
        raise UserError("Mesh '%s' is now shared by %d objects; SkinKit deforms single-user "
                        "meshes. Make it single-user (Object > Relations > Make Single User)."
                        % (mesh.name, mesh.users))
    if stack.deformer_modifier(obj) is None:
        raise UserError("SkinKit's modifier on '%s' was removed or applied. Unbind to restore "
                        "the Armature modifier, or Rebind." % obj.name)
    arm_obj = s.armature
    if arm_obj is None or arm_obj.type != 'ARMATURE' or scene.objects.get(arm_obj.name) != arm_obj:
        raise UserError(_armature_missing(obj))
    skin = cache.skin
    if structure:
        skin.check_bones()
    inputs = skin.frame_inputs(depsgraph, (solved or {}).get(arm_obj.name))
    shape_state = inputs.shape_state
    mode = dqs_scale_mode(s)
    observed = tuple(o.key(obj) for o in hooks.frame_observers)
    weights = inputs.corrective_weights
    state = (s.method, s.blend_group, mode, observed, inputs.pose.tobytes(),
             inputs.object_to_armature.tobytes(),
             None if shape_state is None else (shape_state[0].tobytes(), shape_state[1]),
             s.corrective_revision, None if weights is None else weights.tobytes())
    attr = mesh.attributes.get(stack.ATTRIBUTE)
    if state == cache.last_state and attr is not None:
        return
    skin.prepare(s.method, s.blend_group)
    skin.deform(s.method, inputs, cache.out, dqs_scale=mode)
    for observer in hooks.frame_observers:
        observer.deformed(obj, skin, inputs, cache.out, mode)
    stack.write_positions(mesh, cache.out)
    _rested.pop(obj.name, None)
    cache.last_state = state
    cache.needs_check = False
    _messages.pop(obj.name, None)


# --- which objects ----------------------------------------------------------

def bound_objects(scene):
    return [o for o in scene.objects if o.type == 'MESH' and o.skinkit.bound]


def update_scene(scene, depsgraph, structure=True, fast_read=False, solved=None):
    """Deforms every bound object of scene. solved: {armature name: {bone:
    pose matrix}} just written by IK, which the depsgraph has not evaluated."""
    if updates.held():
        return
    seen = set()
    for obj in bound_objects(scene):
        seen.add(obj.name)
        update_object(obj, depsgraph, scene, structure, fast_read, solved)
    for name in [n for n in _caches if n not in seen]:  # renamed, unbound or deleted
        _forget_name(name)


def request_update(obj):
    """Deforms obj now (after a setting changed or an operator ran)."""
    context = bpy.context
    scene = getattr(context, "scene", None)
    if scene is None:
        return
    update_object(obj, context.evaluated_depsgraph_get(), scene)


def live_skin(obj):
    """The MeshSkin the live deformer uses for obj, built if needed;
    raises UserError when obj cannot be deformed now."""
    scene = bpy.context.scene
    update_object(obj, bpy.context.evaluated_depsgraph_get(), scene)
    cache = _caches.get(obj.name)
    if cache is None or cache.skin is None:
        raise UserError(status(obj) or "'%s' is not bound" % obj.name)
    if cache.failure:
        raise UserError(cache.failure)
    return cache.skin
