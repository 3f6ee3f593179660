# SPDX-License-Identifier: GPL-3.0-or-later
"""The geometry SkinKit's modifier receives, as a binding reads it.

With nothing before the Armature modifier that is the mesh itself
(MeshGeometry). With modifiers before it (a Mirror that mirrors vertex
groups, an Array, a Solidify, a Weld...) it is their output, which has its
own vertices and weights: PrestackGeometry evaluates those modifiers once,
at bind time. They must be static (not animated, not following another
object), so that their output at rest is their output at every frame;
prestack_problem() says when one is not.
"""

import hashlib

import bpy
import numpy as np

from .. import compat
from ..errors import UserError
from . import stack
from .mesh import rest_positions, topology_signature, triangles
from .updates import live_updates_held
from .weights import Influences, dense_weights, read_influences

# Modifier types whose output changes over time or with other objects by
# their nature; SkinKit cannot bind through them.
_DYNAMIC_TYPES = {
    'CLOTH', 'SOFT_BODY', 'COLLISION', 'DYNAMIC_PAINT', 'EXPLODE', 'FLUID', 'OCEAN',
    'PARTICLE_SYSTEM', 'PARTICLE_INSTANCE', 'MESH_CACHE', 'MESH_SEQUENCE_CACHE', 'WAVE', 'HOOK',
    'MESH_DEFORM', 'SURFACE_DEFORM', 'LATTICE', 'CURVE', 'SHRINKWRAP', 'NODES', 'ARMATURE',
    'LAPLACIANDEFORM', 'CORRECTIVE_SMOOTH', 'SURFACE', 'DATA_TRANSFER', 'NORMAL_EDIT',
    'UV_PROJECT', 'WARP', 'VERTEX_WEIGHT_PROXIMITY'}


def _settings(mod):
    """The modifier's settings as a tuple (what its output depends on)."""
    values = [mod.type, mod.show_viewport, mod.show_render]
    for prop in mod.bl_rna.properties:
        if prop.identifier in {"rna_type", "name", "show_expanded", "is_active",
                               "show_on_cage", "show_in_editmode", "is_override_data"}:
            continue
        try:
            value = getattr(mod, prop.identifier)
        except AttributeError:
            continue
        if prop.type == 'POINTER':
            value = getattr(value, "name", None)
        elif prop.type == 'COLLECTION':
            continue
        elif hasattr(value, "__len__") and not isinstance(value, str):
            value = tuple(value)
        values.append((prop.identifier, value))
    return values


def prestack_signature(obj, arm_mod):
    """Hash of the modifiers before arm_mod and their settings ('' when none)."""
    before = stack.modifiers_before(obj, arm_mod) if arm_mod is not None else []
    if not before:
        return ""
    return hashlib.blake2b(repr([_settings(m) for m in before]).encode(),
                           digest_size=16).hexdigest()


def _animated(obj, mod):
    prefix = 'modifiers["%s"]' % mod.name
    anim = obj.animation_data
    if anim is None:
        return False
    curves = list(anim.drivers)
    action = anim.action
    if action is not None:
        curves += list(compat.action_fcurves(obj) or [])
    return any(fc.data_path.startswith(prefix) for fc in curves)


def prestack_problem(obj, arm_mod):
    """Why SkinKit cannot bind through the modifiers before arm_mod, or ''."""
    for mod in stack.modifiers_before(obj, arm_mod):
        if mod.type == 'ARMATURE':
            if mod.object is None:
                continue  # deforms nothing; Blender ignores it
            return ("'%s' has two Armature modifiers that deform it ('%s' and '%s'); SkinKit "
                    "follows one armature per mesh: turn one off or remove it"
                    % (obj.name, mod.name, arm_mod.name))
        if mod.type in _DYNAMIC_TYPES:
            return ("Modifier '%s' (%s) before Armature modifier '%s' can change from frame to "
                    "frame; SkinKit binds only through static modifiers there: move it after "
                    "SkinKit's modifier, or apply it" % (mod.name, mod.type.title(), arm_mod.name))
        if mod.show_viewport != mod.show_render:
            return ("Modifier '%s' before Armature modifier '%s' is on in %s only, so viewport "
                    "and render would differ; turn it on or off in both"
                    % (mod.name, arm_mod.name, "the viewport" if mod.show_viewport else "renders"))
        if _animated(obj, mod):
            return ("Modifier '%s' before Armature modifier '%s' is animated; SkinKit binds only "
                    "through static modifiers there" % (mod.name, arm_mod.name))
        for prop in mod.bl_rna.properties:
            if prop.type == 'POINTER' and getattr(prop, "fixed_type", None) is not None \
                    and prop.fixed_type.identifier == 'Object':
                other = getattr(mod, prop.identifier, None)
                if other is not None:
                    return ("Modifier '%s' before Armature modifier '%s' follows object '%s', "
                            "which may move; SkinKit binds only through static modifiers there"
                            % (mod.name, arm_mod.name, other.name))
    if stack.modifiers_before(obj, arm_mod):
        keys = obj.data.shape_keys
        if keys is not None and len(keys.key_blocks) > 1:
            return ("'%s' has shape keys and modifiers before its Armature modifier; SkinKit "
                    "does not bind that combination yet" % obj.name)
    return ""


class MeshGeometry:
    """The mesh itself (nothing before the Armature modifier)."""

    prestack = False

    def __init__(self, obj):
        self.obj = obj

    def rest(self):
        """(V,3) float32 rest positions, object space."""
        return rest_positions(self.obj.data)

    def influences(self, names, by_nodes=False):
        return read_influences(self.obj, names, by_nodes=by_nodes)

    def dense(self, names):
        return dense_weights(self.obj, names)

    def triangles(self):
        return triangles(self.obj.data)

    def topology(self):
        return topology_signature(self.obj.data)


class PrestackGeometry:
    """The output of the modifiers before arm_mod, evaluated now (never from
    inside a depsgraph handler: it re-evaluates the object)."""

    prestack = True

    def __init__(self, obj, arm_mod):
        self.obj = obj
        problem = prestack_problem(obj, arm_mod)
        if problem:
            raise UserError(problem)
        index = obj.modifiers.find(arm_mod.name)
        muted = [m for m in obj.modifiers[index:] if m.show_viewport]
        mesh = None
        with live_updates_held():
            try:
                for m in muted:
                    m.show_viewport = False
                depsgraph = bpy.context.evaluated_depsgraph_get()
                mesh = bpy.data.meshes.new_from_object(obj.evaluated_get(depsgraph),
                                                       preserve_all_data_layers=True,
                                                       depsgraph=depsgraph)
                self._read(mesh)
            finally:
                for m in muted:
                    m.show_viewport = True
                if mesh is not None:
                    bpy.data.meshes.remove(mesh)
                bpy.context.evaluated_depsgraph_get()

    def _read(self, mesh):
        self._rest = rest_positions(mesh)
        self._triangles = triangles(mesh)
        self._topology = topology_signature(mesh)
        names = [g.name for g in self.obj.vertex_groups]
        vertices, groups, weights = [], [], []
        for v in mesh.vertices:
            for g in v.groups:
                if g.weight != 0.0 and g.group < len(names):
                    vertices.append(v.index)
                    groups.append(g.group)
                    weights.append(g.weight)
        self._names = names
        self._entries = (np.asarray(vertices, np.int64), np.asarray(groups, np.int64),
                         np.asarray(weights, np.float32))

    def rest(self):
        return self._rest.copy()

    def influences(self, names, by_nodes=False):
        vertex, group, weight = self._entries
        column = {self._names.index(n): slot for slot, n in enumerate(names)
                  if n in self._names}
        missing = [n for n in names if n not in self._names]
        if missing:
            raise UserError("Vertex group '%s' is missing: its bone's group was renamed or "
                            "deleted. Press Rebind." % missing[0])
        slot = np.array([column.get(int(g), -1) for g in group], dtype=np.int64)
        keep = slot >= 0
        vertex, slot, weight = vertex[keep], slot[keep], weight[keep]
        bad = np.flatnonzero(~np.isfinite(weight) | (weight < 0))
        if bad.size:
            raise UserError("Vertex %d has an invalid weight (%r) in group '%s'; fix the weights "
                            "and press Rebind" % (int(vertex[bad[0]]), float(weight[bad[0]]),
                                                  names[int(slot[bad[0]])]))
        count = len(self._rest)
        order = np.lexsort((slot, vertex))
        offsets = np.zeros(count + 1, dtype=np.int32)
        np.cumsum(np.bincount(vertex, minlength=count), out=offsets[1:])
        return Influences(offsets, slot[order].astype(np.int32), weight[order])

    def dense(self, names):
        vertex, group, weight = self._entries
        out = {}
        for name in names:
            values = np.zeros(len(self._rest), dtype=np.float32)
            if name in self._names:
                rows = group == self._names.index(name)
                values[vertex[rows]] = weight[rows]
            out[name] = values
        return out

    def triangles(self):
        return self._triangles

    def topology(self):
        return self._topology


def geometry(obj, arm_mod):
    """The geometry a binding of obj through arm_mod reads."""
    if arm_mod is not None and stack.modifiers_before(obj, arm_mod):
        return PrestackGeometry(obj, arm_mod)
    return MeshGeometry(obj)
