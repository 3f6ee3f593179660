# SPDX-License-Identifier: GPL-3.0-or-later
"""Bind time: reading the mesh, its vertex groups and the armature into the
arrays the native skin is built from, and editing the modifier stack.

All of this runs once per bind (or once after loading a file, undoing, or
leaving Edit/Weight Paint mode), never per frame.
"""

import collections

import bpy

from .. import compat
from ..data import stack
from ..data.geometry import geometry, prestack_signature
from ..data.rig import deform_bone_names
from ..errors import UserError
from . import hooks
from .mesh_skin import CENTERS_ATTRIBUTE, MeshSkin

def limitations(obj):
    """What makes SkinKit's result differ from the Armature modifier on this
    binding, as sentences for the panel and the bind report ([] if nothing)."""
    s = obj.skinkit
    notes = []
    if s.armature is not None:
        bones = s.armature.data.bones
        bound = [bones[b.name] for b in s.bones if b.name in bones]
        curved = [b.name for b in bound
                  if b.bbone_segments > 1 and getattr(b, "bbone_mapping_mode", 'STRAIGHT') != 'STRAIGHT']
        if curved:
            notes.append("%d B-Bone(s) use Curved vertex mapping (e.g. '%s'); SkinKit maps "
                         "vertices to segments straight along the bone" % (len(curved), curved[0]))
        enveloped = [b.name for b in bound if b.use_envelope_multiply]
        if enveloped:
            notes.append("%d bone(s) multiply their vertex group by the envelope (e.g. '%s'), "
                         "which SkinKit ignores" % (len(enveloped), enveloped[0]))
    keys = obj.data.shape_keys
    if keys is not None and not keys.use_relative:
        notes.append("the mesh has absolute shape keys, which SkinKit does not evaluate; it "
                     "skins the basis shape")
    return notes


class Plan(collections.namedtuple("Plan", "modifier bone_names skin")):
    """What plan() found: the Armature modifier to take over, the bones, and
    the mesh skin already built from them (a MeshSkin the caller owns:
    hand it on, or close it)."""


def plan(obj, rebinding=False):
    """Checks that obj can be bound and returns a Plan. Raises UserError with
    what to fix; changes nothing (but for evaluating the modifiers before
    the Armature modifier, and putting them back)."""
    if obj is None or obj.type != 'MESH':
        raise UserError("Select a mesh object to bind")
    s = obj.skinkit
    if s.bound and not rebinding:
        raise UserError("'%s' is already bound; Unbind or Rebind it" % obj.name)
    if obj.library is not None:
        raise UserError("'%s' is linked from a library file; bind it in its own file, or make "
                        "a library override of it here (Object > Library Override)" % obj.name)
    if obj.mode != 'OBJECT':
        raise UserError("Bind in Object Mode")
    mesh = obj.data
    if len(mesh.vertices) == 0:
        raise UserError("'%s' has no vertices to bind" % obj.name)
    mod = stack.bound_armature_modifier(obj) if rebinding else None
    if mod is None or mod.object is None:
        mod = stack.armature_modifier(obj)
    if mod is None:
        raise UserError("'%s' has no Armature modifier with an armature; add one first"
                        % obj.name)
    if mod.object.type != 'ARMATURE':
        raise UserError("Armature modifier '%s' points at '%s', which is not an armature"
                        % (mod.name, mod.object.name))
    others = [m.name for m in stack.armature_modifiers(obj) if m != mod
              and not (rebinding and m.object == mod.object and not m.use_vertex_groups
                       and not m.use_bone_envelopes)]
    if others:
        raise UserError("'%s' has more than one Armature modifier that deforms it ('%s' and "
                        "'%s'); SkinKit follows one armature per mesh: turn the others off or "
                        "remove them" % (obj.name, mod.name, others[0]))
    vertex_groups = mod.use_vertex_groups or (rebinding and s.saved_vertex_groups)
    envelopes = mod.use_bone_envelopes if not rebinding else s.saved_envelopes
    if envelopes:
        raise UserError("Armature modifier '%s' uses Bone Envelopes, which SkinKit does not "
                        "support; turn them off" % mod.name)
    if not vertex_groups:
        raise UserError("Armature modifier '%s' has Vertex Groups off; SkinKit binds with "
                        "vertex groups" % mod.name)
    if mod.vertex_group:
        raise UserError("Armature modifier '%s' uses a vertex group mask ('%s'), which SkinKit "
                        "does not support yet; clear it" % (mod.name, mod.vertex_group))
    if mod.use_multi_modifier:
        raise UserError("Armature modifier '%s' has Multi Modifier on, which SkinKit does not "
                        "support" % mod.name)
    names = deform_bone_names(obj, mod.object)
    if not names:
        raise UserError("No vertex group of '%s' matches a deform bone of '%s'"
                        % (obj.name, mod.object.name))
    # Reads and checks weights, bones and matrices before anything changes.
    skin = MeshSkin(obj, mod.object, names, s.max_influences,
                    bpy.context.evaluated_depsgraph_get(), fast_read=True,
                    smooth_pruning=s.smooth_pruning, geometry=geometry(obj, mod))
    return Plan(mod, names, skin)


def bind(obj, planned=None):
    """Binds obj to the armature of its Armature modifier: turns that
    modifier's Vertex Groups off (it stays, deforming nothing, for Blender's
    relation to the rig) and adds SkinKit's deformer after it, with a carrier
    of its own. Raises UserError, having changed nothing. planned: what
    plan() returned for obj just before. Returns the Plan, whose skin the
    caller now owns."""
    planned = planned or plan(obj)
    mod, names = planned.modifier, planned.bone_names
    s = obj.skinkit
    s.armature = mod.object
    s.bones.clear()
    for name in names:
        s.bones.add().name = name
    s.armature_modifier = mod.name
    s.saved_vertex_groups = mod.use_vertex_groups
    s.saved_envelopes = mod.use_bone_envelopes
    s.vertex_count = planned.skin.num_vertices
    s.topology = planned.skin.geometry.topology()
    s.prestack = prestack_signature(obj, mod)
    s.method = 'DQS' if mod.use_deform_preserve_volume else 'LBS'

    carrier = stack.new_carrier(obj)
    stack.write_positions(carrier, planned.skin.rest)  # the rest shape until the first deform
    deformer = obj.modifiers.new(stack.MODIFIER, 'NODES')
    deformer.node_group = stack.deformer_node_group()
    stack.set_carrier(deformer, carrier)
    # Off in Edit Mode whatever the Armature modifier had: SkinKit does not
    # deform while the mesh is edited, and stale positions would hide the edits.
    deformer.show_in_editmode = False
    deformer.show_on_cage = False
    deformer.show_viewport = mod.show_viewport
    deformer.show_render = mod.show_render
    s.deformer_modifier = deformer.name
    s.carrier = carrier
    compat.move_modifier(obj, deformer.name, obj.modifiers.find(mod.name) + 1)
    mod.use_vertex_groups = False
    mod.use_bone_envelopes = False
    planned.skin.cache = carrier.data
    s.bound = True
    return planned


def unbind(obj):
    """Restores what bind changed: the Armature modifier's settings, no
    SkinKit modifier, carrier or node group left. Safe on a half-broken
    binding, and on one made by an earlier SkinKit. Returns notes on what it
    had to repair (for the operator's report)."""
    s = obj.skinkit
    for fn in hooks.on_unbind:
        fn(obj)
    notes = []
    deformer = stack.deformer_modifier(obj)
    carrier = stack.carrier_of(deformer) or s.carrier
    slot = None
    if deformer is not None:
        slot = list(obj.modifiers).index(deformer)
        obj.modifiers.remove(deformer)
    if carrier is not None and stack.tagged(carrier, stack.TAG_CARRIER) and not any(
            o != obj and o.type == 'MESH' and o.skinkit.carrier == carrier
            for o in bpy.data.objects):
        stack.remove_carrier(carrier)
    mod = stack.bound_armature_modifier(obj)
    if mod is None and obj.type == 'MESH' and s.armature is not None \
            and s.armature.type == 'ARMATURE' \
            and not any(m.type == 'ARMATURE' and m.object == s.armature for m in obj.modifiers):
        # The Armature modifier was removed while SkinKit deformed (not just
        # renamed): put one back where SkinKit's was, so the mesh is skinned
        # as before binding.
        mod = obj.modifiers.new(s.armature_modifier or "Armature", 'ARMATURE')
        mod.object = s.armature
        mod.use_deform_preserve_volume = s.method == 'DQS'
        if slot is not None and slot < len(obj.modifiers) - 1:
            compat.move_modifier(obj, mod.name, slot)
        s.saved_vertex_groups, s.saved_envelopes = True, False
        s.saved_show_viewport = s.saved_show_render = True
        notes.append("its Armature modifier was gone and has been added again")
    if mod is not None:
        if s.carrier is None and not s.saved_vertex_groups and not mod.show_viewport:
            # Bound by an earlier SkinKit: it switched the modifier off instead.
            mod.show_viewport = s.saved_show_viewport
            mod.show_render = s.saved_show_render
        else:
            mod.use_vertex_groups = s.saved_vertex_groups
            mod.use_bone_envelopes = s.saved_envelopes
    if obj.type == 'MESH' and compat.is_editable(obj.data):
        # What an earlier SkinKit kept in the user's mesh.
        compat.remove_attribute(obj.data, stack.ATTRIBUTE)
        compat.remove_attribute(obj.data, CENTERS_ATTRIBUTE)
    stack.remove_unused_groups()
    s.bound = False  # first: the settings below then change nothing live
    s.bones.clear()
    s.armature = None
    s.carrier = None
    s.armature_modifier = ""
    s.deformer_modifier = ""
    s.vertex_count = 0
    s.topology = ""
    s.prestack = ""
    s.cor_key = ""
    s.cor_fallbacks = 0
    return notes
