# SPDX-License-Identifier: GPL-3.0-or-later
"""The live deformer: per bound object, a cache built once (native skin,
bone lookup, buffers) and an update that gathers the pose, deforms natively
and writes the positions into the object's carrier, which SkinKit's
Geometry Nodes modifier reads (data/stack.py).

Nothing here is saved: after loading a file or undoing, caches are rebuilt
from Object.skinkit and the mesh. Whatever the binding depends on and
Blender's own modifier would follow (weights and rest positions edited by
any tool or script, vertex groups renamed or deleted, the modifiers before
the Armature modifier, its armature) is followed at once or shown as a
message, never skinned from stale data: see changed() and the checks of
_Cache and _deform. Errors never raise out of an update: the modifier shows
its input (the rest shape) and the message is kept for the panel.
"""

import sys
import traceback

import bpy
import numpy as np

from .. import compat
from ..data import stack, updates
from ..data.geometry import MeshGeometry, PrestackGeometry, prestack_signature
from ..data.mesh import topology_counts
from ..data.rig import armature_signature, deform_bone_names
from ..data.weights import fingerprint
from ..errors import UserError
from . import hooks
from .mesh_skin import MeshSkin, dqs_scale_mode


def _topology_changed(obj, bound_vertices, now):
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


def _stack_problem(obj):
    """What is wrong with the modifiers a binding relies on, or ''."""
    s = obj.skinkit
    deformer = stack.deformer_modifier(obj)
    if deformer is None or deformer.node_group is None:
        return ("SkinKit's modifier on '%s' was removed or applied. Unbind to restore the "
                "Armature modifier, or Rebind." % obj.name)
    mod = stack.bound_armature_modifier(obj)
    if mod is None:
        return ("The Armature modifier SkinKit took over on '%s' was removed (SkinKit keeps it, "
                "deforming nothing, so that Blender evaluates the rig). Unbind to add it back, "
                "or Rebind." % obj.name)
    if mod.object != s.armature:
        return ("Armature modifier '%s' of '%s' now uses '%s', not the bound armature '%s'. "
                "Press Rebind to follow it." % (mod.name, obj.name, getattr(mod.object, "name",
                                                                             "nothing"),
                                               getattr(s.armature, "name", "?")))
    if prestack_signature(obj, mod) != s.prestack:
        return ("The modifiers before the Armature modifier of '%s' changed after binding "
                "(added, removed, moved or edited). Press Rebind to bind what they make now."
                % obj.name)
    return ""


def _group_names(obj):
    return tuple(g.name for g in obj.vertex_groups)


class _Cache:
    """Bind-time data of one object; valid while its mesh, mode and binding stay."""

    def __init__(self, obj, depsgraph, skin=None, fast_read=False, may_evaluate=False):
        """Builds the MeshSkin (weights, skin) with depsgraph, or takes skin.
        may_evaluate: outside any depsgraph evaluation (the modifiers before the
        Armature modifier may be evaluated to read what they make)."""
        s = obj.skinkit
        self.mode = obj.mode
        self.mesh = obj.data
        self.failure = None
        self.skin = None
        self.carrier = None
        self.last_state = None
        self.needs_check = False  # check bones on every update until an error clears
        self.counts = topology_counts(obj.data)
        self.groups = _group_names(obj)
        self.fingerprint = fingerprint(obj)
        if s.armature is None or s.armature.type != 'ARMATURE':
            self.failure = _armature_missing(obj)
            return
        self.armature_signature = armature_signature(s.armature)
        self.failure = _stack_problem(obj) or None
        if self.failure:
            return
        self.carrier = _own_carrier(obj)
        if self.carrier is None:
            self.failure = ("'%s' was bound by an earlier SkinKit, which kept its positions in "
                            "the mesh. Press Rebind (or Unbind) to bind it anew." % obj.name)
            return
        if not compat.is_editable(self.carrier.data):
            self.failure = _read_only(obj)
            return
        try:
            if skin is None:
                mod = stack.bound_armature_modifier(obj)
                if stack.modifiers_before(obj, mod):
                    if not may_evaluate:
                        _pending_evaluation.add(obj.name)
                        raise UserError(
                            "'%s' changed under the modifiers before its Armature modifier; "
                            "SkinKit reads what they make when it can evaluate them: press "
                            "Rebind (it also happens on reopening the file)." % obj.name)
                    geometry = PrestackGeometry(obj, mod)
                else:
                    geometry = MeshGeometry(obj)
                if geometry.topology() != s.topology:
                    raise UserError(_topology_changed(obj, s.vertex_count,
                                                      len(geometry.rest())))
                skin = MeshSkin(obj, s.armature, _effective_bones(obj), s.max_influences,
                                depsgraph, fast_read, smooth_pruning=s.smooth_pruning,
                                geometry=geometry, cache=self.carrier.data)
            self.skin = skin
        except UserError as e:
            self.failure = str(e)
            return
        self.out = np.empty((self.skin.num_vertices, 3), dtype=np.float32)

    def close(self):
        if self.skin is not None:
            self.skin.close()
            self.skin = None


def _own_carrier(obj):
    """obj's carrier, made its own if a duplicate of obj shares it (Shift+D
    and copy-paste copy the modifier's reference), or None."""
    carrier = stack.carrier_of(stack.deformer_modifier(obj))
    if carrier is None:
        return None
    owner = carrier.get(stack.OWNER)
    if owner != obj.name:
        other = bpy.data.objects.get(owner) if owner else None
        if other is not None and other != obj and other.type == 'MESH' \
                and stack.carrier_of(stack.deformer_modifier(other)) == carrier:
            copy = stack.new_carrier(obj)
            stack.resize(copy, len(carrier.data.vertices))
            stack.set_carrier(stack.deformer_modifier(obj), copy)
            carrier = copy
        else:
            carrier[stack.OWNER] = obj.name  # obj was renamed, or Blender duplicated the carrier
    if carrier.data is not None and carrier.data.users > 1:
        carrier.data = carrier.data.copy()  # a duplicated carrier still shares its mesh
    if obj.skinkit.carrier != carrier:
        obj.skinkit.carrier = carrier
    return carrier


_caches = {}    # object name -> _Cache
_messages = {}  # object name -> last error text (absent when fine)
_rested = {}    # object name -> what _to_rest last wrote, while an error lasts
_pending_evaluation = set()  # objects whose cache needs an evaluation handlers cannot do


def take_pending_evaluation():
    """The names of objects to update again outside the depsgraph handlers
    (the modifiers before their Armature modifier need evaluating)."""
    names = sorted(_pending_evaluation)
    _pending_evaluation.clear()
    return names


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


def changed(obj, mesh_data):
    """Called for each update Blender reports of a bound object (mesh_data:
    its mesh's data was edited, by any tool or script: SkinKit never writes
    it). Forgets the cache when what it was built from may have changed, so
    the next update binds again from the current weights and rest shape."""
    cache = _caches.get(obj.name)
    if cache is None or obj.mode != 'OBJECT':
        return  # in Edit, Weight Paint, Sculpt Mode: rebuilt on leaving it (update_object)
    if cache.failure is not None or cache.needs_check or cache.groups != _group_names(obj) \
            or _stack_problem(obj) or (mesh_data and fingerprint(obj) != cache.fingerprint):
        forget(obj)  # a failure is retried too: the edit may have mended it


def _armature_missing(obj):
    # One text whether the armature just went or the file was saved without it.
    arm = obj.skinkit.armature
    if arm is not None and arm.type != 'ARMATURE':
        return ("The armature of '%s' is set to '%s', which is not an armature. Unbind, or "
                "Rebind to an armature." % (obj.name, arm.name))
    return ("The armature of '%s' is missing from the scene (deleted?). Restore it, Unbind, or "
            "Rebind to another armature." % obj.name)


def _read_only(obj):
    where = "'%s'" % obj.library.name if obj.library is not None else "a library"
    return ("'%s' is linked from %s, which Blender keeps read-only, so SkinKit cannot deform "
            "it live here; it shows the shape it was saved with. Bake a point cache in the "
            "library file, or Unbind there to use Blender's Armature modifier." % (obj.name, where))


def _report(obj, message):
    if _messages.get(obj.name) != message:
        print("SkinKit: %s" % message, file=sys.stderr)
    _messages[obj.name] = message


def _to_rest(obj, cache, depsgraph):
    """Shows obj undeformed: with a skin, its rest shape (after shape keys)
    written into the carrier, absolute (the Armature modifier SkinKit keeps
    still maps each vertex through the object transforms, which a zero scale
    breaks); without one, the geometry SkinKit's modifier receives, passed
    through. Writes only when what is shown would change, so that an error
    that persists does not keep tagging updates."""
    if cache is not None:
        cache.last_state = None
    carrier = cache.carrier if cache is not None else None
    carrier = carrier or stack.carrier_of(stack.deformer_modifier(obj))
    if carrier is None or not compat.is_editable(carrier.data):
        return  # (linked: Blender drops writes; it shows what was saved)
    skin = cache.skin if cache is not None else None
    if skin is None:
        _rested.pop(obj.name, None)
        stack.show_input(carrier)
        return
    keys = skin.shape.state(obj, depsgraph) if skin.shape is not None else None
    key = (carrier.as_pointer(), len(carrier.data.vertices),
           None if keys is None else (keys[0].tobytes(), keys[1]))
    if _rested.get(obj.name) == key:
        return
    rest = skin.shape.rest(keys) if keys is not None else skin.rest
    stack.write_positions(carrier, rest)
    _rested[obj.name] = (carrier.as_pointer(), len(carrier.data.vertices), key[2])


def update_object(obj, depsgraph, scene=None, structure=True, fast_read=False, solved=None,
                  may_evaluate=False):
    """Deforms obj for the current pose if anything it depends on changed.
    structure: also check the armature's bones (names, rest matrices, Deform,
    B-Bone segments) against the binding; off on plain frame changes, which
    cannot change them. fast_read: a cache built now may read weights through
    Geometry Nodes (not from inside depsgraph handlers). may_evaluate: it may
    evaluate the modifiers before the Armature modifier (not from inside
    depsgraph handlers either)."""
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
        if not stale and cache.failure is not None and may_evaluate:
            stale = True  # what needed an evaluation can be read now
        if stale:
            forget(obj)  # rebuilt from the current mesh, weights and rest pose
            cache = None
    try:
        if cache is None:
            cache = _caches[obj.name] = _Cache(obj, depsgraph, fast_read=fast_read,
                                               may_evaluate=may_evaluate or fast_read)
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
    if topology_counts(obj.data) != cache.counts:
        raise UserError(_topology_changed(obj, s.vertex_count, len(obj.data.vertices)))
    problem = _stack_problem(obj)
    if problem:
        raise UserError(problem)
    carrier = cache.carrier
    try:
        present = carrier is not None and carrier.name in bpy.data.objects
    except ReferenceError:  # deleted by a script since the last update
        present = False
    # Checked on frame changes too: Blender reports no depsgraph update for
    # an edit that a frame_set evaluates.
    if not present or stack.carrier_of(stack.deformer_modifier(obj)) != carrier:
        raise UserError("SkinKit's carrier of '%s' was deleted or replaced. Press Rebind."
                        % obj.name)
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
    if state == cache.last_state and len(carrier.data.vertices) == skin.num_vertices:
        return
    skin.prepare(s.method, s.blend_group)
    skin.deform(s.method, inputs, cache.out, dqs_scale=mode)
    for observer in hooks.frame_observers:
        observer.deformed(obj, skin, inputs, cache.out, mode)
    stack.write_positions(carrier, cache.out)
    _rested.pop(obj.name, None)
    cache.last_state = state
    cache.needs_check = False
    _messages.pop(obj.name, None)


# --- which objects ----------------------------------------------------------

def bound_objects(scene):
    return [o for o in scene.objects if o.type == 'MESH' and o.skinkit.bound]


def update_scene(scene, depsgraph, structure=True, fast_read=False, solved=None,
                 may_evaluate=False):
    """Deforms every bound object of scene. solved: {armature name: {bone:
    pose matrix}} just written by IK, which the depsgraph has not evaluated."""
    if updates.held():
        return
    seen = set()
    for obj in bound_objects(scene):
        seen.add(obj.name)
        update_object(obj, depsgraph, scene, structure, fast_read, solved, may_evaluate)
    for name in [n for n in _caches if n not in seen]:  # renamed, unbound or deleted
        _forget_name(name)


def request_update(obj):
    """Deforms obj now (after a setting changed or an operator ran)."""
    context = bpy.context
    scene = getattr(context, "scene", None)
    if scene is None or updates.held():
        return
    update_object(obj, context.evaluated_depsgraph_get(), scene, may_evaluate=True)


def live_skin(obj):
    """The MeshSkin the live deformer uses for obj, built if needed;
    raises UserError when obj cannot be deformed now."""
    scene = bpy.context.scene
    update_object(obj, bpy.context.evaluated_depsgraph_get(), scene, may_evaluate=True)
    cache = _caches.get(obj.name)
    if cache is None or cache.skin is None:
        raise UserError(status(obj) or "'%s' is not bound" % obj.name)
    if cache.failure:
        raise UserError(cache.failure)
    return cache.skin
