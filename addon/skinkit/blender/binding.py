# SPDX-License-Identifier: GPL-3.0-or-later
"""Bind time: reading the mesh, its vertex groups and the armature into the
arrays the native skin is built from, and editing the modifier stack.

All of this runs once per bind (or once after loading a file, undoing, or
leaving Edit/Weight Paint mode), never per frame.
"""

import collections
import hashlib

import bpy
import numpy as np

from . import compat
from .source import CENTERS_ATTRIBUTE, BindError, DeformSource

NODE_GROUP = "SkinKit Deform"
ATTRIBUTE = "skinkit_position"
MODIFIER = "SkinKit"


# --- reading ---------------------------------------------------------------

def topology_counts(mesh):
    return (len(mesh.vertices), len(mesh.edges), len(mesh.loops), len(mesh.polygons))


def topology_signature(mesh):
    """Hash of vertex count and connectivity (edges), not of positions or face
    winding: what bind-time per-vertex data depends on, and must not change
    after binding. Reordering vertices changes it; flipping normals does not."""
    h = hashlib.blake2b(digest_size=16)
    h.update(np.array(topology_counts(mesh), dtype=np.int64)[[0, 1, 3]].tobytes())
    edges = np.empty(len(mesh.edges) * 2, dtype=np.int32)
    mesh.edges.foreach_get("vertices", edges)
    h.update(edges.tobytes())
    return h.hexdigest()


def armature_modifier(obj):
    """The Armature modifier SkinKit takes over: the first one with an armature
    that is on (viewport or render), else the first one with an armature."""
    with_object = [m for m in obj.modifiers if m.type == 'ARMATURE' and m.object is not None]
    enabled = [m for m in with_object if m.show_viewport or m.show_render]
    return (enabled or with_object or [None])[0]


def bound_armature_modifier(obj):
    """The Armature modifier a binding took over (by name, or if it was renamed,
    the switched-off Armature modifier of the bound armature), or None."""
    s = obj.skinkit
    mod = obj.modifiers.get(s.armature_modifier) if s.armature_modifier else None
    if mod is not None and mod.type == 'ARMATURE':
        return mod
    for mod in obj.modifiers:
        if (mod.type == 'ARMATURE' and mod.object == s.armature and not mod.show_viewport
                and not mod.show_render):
            return mod
    return None


def deformer_modifier(obj):
    """SkinKit's own modifier on obj (by name, or by its node group if renamed), or None."""
    s = obj.skinkit
    mod = obj.modifiers.get(s.deformer_modifier) if s.deformer_modifier else None
    if mod is not None and mod.type == 'NODES' and mod.node_group is not None \
            and mod.node_group.name == NODE_GROUP:
        return mod
    for mod in obj.modifiers:
        if mod.type == 'NODES' and mod.node_group is not None and mod.node_group.name == NODE_GROUP:
            return mod
    return None


def armature_signature(arm_obj):
    """What the binding depends on in the armature's rest data: every bone's
    rest matrix, Deform flag and B-Bone segment count (not names), and the
    rest shape of every B-Bone's segments (curve, ease, handles)."""
    bones = arm_obj.data.bones
    matrices = np.empty(len(bones) * 16, dtype=np.float32)
    bones.foreach_get("matrix_local", matrices)
    deform = np.empty(len(bones), dtype=bool)
    bones.foreach_get("use_deform", deform)
    segments = np.empty(len(bones), dtype=np.int32)
    bones.foreach_get("bbone_segments", segments)
    parts = [matrices.tobytes(), deform.tobytes(), segments.tobytes()]
    for i in np.flatnonzero(segments > 1):
        pb = arm_obj.pose.bones.get(bones[int(i)].name)
        if pb is not None:
            parts.append(np.array([pb.bbone_segment_matrix(a, rest=True)
                                   for a in range(int(segments[i]) + 1)], dtype=np.float32).tobytes())
    return b"".join(parts)


def deform_bone_names(obj, arm_obj):
    """Deform bones that have a vertex group on obj, in the armature's bone order.
    Groups matching no bone, and bones with Deform off, are ignored, as the
    Armature modifier ignores them."""
    groups = {g.name for g in obj.vertex_groups}
    return [b.name for b in arm_obj.data.bones if b.use_deform and b.name in groups]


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


# --- the modifier stack ----------------------------------------------------

def deformer_node_group():
    """The shared node group: Set Position to the point attribute SkinKit
    writes, the deformed positions in object space. Absolute positions, not
    offsets from the modifier's input, so the result does not depend on how
    Blender evaluated that input (a render's depsgraph, for one). On an error
    SkinKit writes the rest shape there; opened without the add-on, the file
    shows the positions it was saved with."""
    group = bpy.data.node_groups.get(NODE_GROUP)
    if group is not None and group.bl_idname == 'GeometryNodeTree':
        return group
    group = compat.new_geometry_group(NODE_GROUP)
    nodes, links = group.nodes, group.links
    group_in = nodes.new('NodeGroupInput')
    group_out = nodes.new('NodeGroupOutput')
    positions = nodes.new('GeometryNodeInputNamedAttribute')
    positions.data_type = 'FLOAT_VECTOR'
    positions.inputs["Name"].default_value = ATTRIBUTE
    set_position = nodes.new('GeometryNodeSetPosition')
    group_in.location = (-400, 0)
    positions.location = (-400, -150)
    set_position.location = (-100, 0)
    group_out.location = (150, 0)
    links.new(group_in.outputs[0], set_position.inputs["Geometry"])
    links.new(compat.named_attribute_output(positions, 'FLOAT_VECTOR'),
              set_position.inputs["Position"])
    links.new(set_position.outputs[0], group_out.inputs[0])
    return group


class Plan(collections.namedtuple("Plan", "modifier bone_names source")):
    """What plan() found: the Armature modifier to take over, the bones, and
    the native skin already built from them (a DeformSource the caller owns:
    hand it on, or close it)."""


def plan(obj, rebinding=False):
    """Checks that obj can be bound and returns a Plan. Raises BindError with
    what to fix; changes nothing."""
    if obj is None or obj.type != 'MESH':
        raise BindError("Select a mesh object to bind")
    s = obj.skinkit
    if s.bound and not rebinding:
        raise BindError("'%s' is already bound; Unbind or Rebind it" % obj.name)
    if obj.library is not None or obj.data.library is not None:
        raise BindError("'%s' is linked from a library file; bind it in its own file (linked "
                        "data cannot keep a binding)" % obj.name)
    if getattr(obj, "override_library", None) is not None:
        raise BindError("'%s' is a library override, which SkinKit does not support yet; bind "
                        "it in its own file" % obj.name)
    if obj.mode != 'OBJECT':
        raise BindError("Bind in Object Mode")
    mesh = obj.data
    if len(mesh.vertices) == 0:
        raise BindError("'%s' has no vertices to bind" % obj.name)
    if mesh.users > 1:
        raise BindError("Mesh '%s' is shared by %d users; make it single-user first "
                        "(Object > Relations > Make Single User)" % (mesh.name, mesh.users))
    mod = bound_armature_modifier(obj) if rebinding else None
    if mod is None or mod.object is None:
        mod = armature_modifier(obj)
    if mod is None:
        raise BindError("'%s' has no Armature modifier with an armature; add one first"
                        % obj.name)
    others = [m.name for m in obj.modifiers if m.type == 'ARMATURE' and m != mod
              and (m.show_viewport or m.show_render)]
    if others:
        raise BindError("'%s' has more than one Armature modifier on ('%s' and '%s'); SkinKit "
                        "takes over one, so turn the others off or remove them"
                        % (obj.name, mod.name, others[0]))
    if mod.use_bone_envelopes:
        raise BindError("Armature modifier '%s' uses Bone Envelopes, which SkinKit does not "
                        "support; turn them off" % mod.name)
    if not mod.use_vertex_groups:
        raise BindError("Armature modifier '%s' has Vertex Groups off; SkinKit binds with "
                        "vertex groups" % mod.name)
    if mod.vertex_group:
        raise BindError("Armature modifier '%s' uses a vertex group mask ('%s'), which SkinKit "
                        "does not support yet; clear it" % (mod.name, mod.vertex_group))
    before = [m.name for m in obj.modifiers[:obj.modifiers.find(mod.name)]
              if m.show_viewport or m.show_render]
    if before:
        raise BindError("Modifier '%s' comes before Armature modifier '%s'; SkinKit skins the "
                        "mesh's own vertices, so move the Armature modifier first"
                        % (before[0], mod.name))
    if mod.use_multi_modifier:
        raise BindError("Armature modifier '%s' has Multi Modifier on, which SkinKit does not "
                        "support" % mod.name)
    names = deform_bone_names(obj, mod.object)
    if not names:
        raise BindError("No vertex group of '%s' matches a deform bone of '%s'"
                        % (obj.name, mod.object.name))
    # Reads and checks weights, bones and matrices before anything changes.
    source = DeformSource(obj, mod.object, names, s.max_influences,
                          bpy.context.evaluated_depsgraph_get(), fast_read=True,
                          smooth_pruning=s.smooth_pruning)
    return Plan(mod, names, source)


def bind(obj, planned=None):
    """Binds obj to the armature of its Armature modifier: disables (does not
    delete) that modifier and adds SkinKit's deformer after it. Raises
    BindError, having changed nothing. planned: what plan() returned for obj
    just before. Returns the Plan, whose source the caller now owns."""
    planned = planned or plan(obj)
    mod, names = planned.modifier, planned.bone_names
    s = obj.skinkit
    mesh = obj.data
    s.armature = mod.object
    s.bones.clear()
    for name in names:
        s.bones.add().name = name
    s.armature_modifier = mod.name
    s.saved_show_viewport = mod.show_viewport
    s.saved_show_render = mod.show_render
    s.vertex_count = len(mesh.vertices)
    s.topology = topology_signature(mesh)
    s.method = 'DQS' if mod.use_deform_preserve_volume else 'LBS'

    deformer = obj.modifiers.new(MODIFIER, 'NODES')
    deformer.node_group = deformer_node_group()
    # Off in Edit Mode whatever the Armature modifier had: SkinKit does not
    # deform while the mesh is edited, and stale positions would hide the edits.
    deformer.show_in_editmode = False
    deformer.show_on_cage = False
    s.deformer_modifier = deformer.name
    compat.move_modifier(obj, deformer.name, obj.modifiers.find(mod.name) + 1)
    mod.show_viewport = False
    mod.show_render = False
    write_positions(mesh, planned.source.rest)  # the rest shape until the first deform
    s.bound = True
    return planned


def write_positions(mesh, positions):
    """Writes (V,3) float32 object-space positions into SkinKit's attribute."""
    attr = compat.float_vector_attribute(mesh, ATTRIBUTE)
    attr.data.foreach_set("vector", positions.reshape(-1))
    mesh.update_tag()


def unbind(obj):
    """Restores what bind changed: the Armature modifier's state, no SkinKit
    modifier, no SkinKit attribute. Safe on a half-broken binding. Returns
    notes on what it had to repair (for the operator's report)."""
    s = obj.skinkit
    from . import compare
    compare.disable(obj)
    if s.compare:
        s.compare = False
    notes = []
    deformer = deformer_modifier(obj)
    if deformer is None and s.deformer_modifier:
        # Its node group was deleted: the emptied modifier is still SkinKit's.
        named = obj.modifiers.get(s.deformer_modifier)
        if named is not None and named.type == 'NODES' and named.node_group is None:
            deformer = named
    slot = None
    if deformer is not None:
        slot = list(obj.modifiers).index(deformer)
        obj.modifiers.remove(deformer)
    mod = bound_armature_modifier(obj)
    if mod is None and obj.type == 'MESH' and s.armature is not None \
            and s.armature.type == 'ARMATURE' \
            and not any(m.type == 'ARMATURE' and m.object == s.armature for m in obj.modifiers):
        # The Armature modifier was removed while SkinKit deformed (not just
        # renamed and switched on again): put one back where SkinKit's was,
        # so the mesh is skinned as before binding.
        mod = obj.modifiers.new(s.armature_modifier or "Armature", 'ARMATURE')
        mod.object = s.armature
        mod.use_deform_preserve_volume = s.method == 'DQS'
        if slot is not None and slot < len(obj.modifiers) - 1:
            compat.move_modifier(obj, mod.name, slot)
        s.saved_show_viewport = s.saved_show_render = True
        notes.append("its Armature modifier was gone and has been added again")
    if mod is not None:
        mod.show_viewport = s.saved_show_viewport
        mod.show_render = s.saved_show_render
    if obj.type == 'MESH':
        compat.remove_attribute(obj.data, ATTRIBUTE)
        compat.remove_attribute(obj.data, CENTERS_ATTRIBUTE)
    group = bpy.data.node_groups.get(NODE_GROUP)
    if group is not None and group.users == 0:
        bpy.data.node_groups.remove(group)
    s.bound = False  # first: the settings below then change nothing live
    s.bones.clear()
    s.armature = None
    s.armature_modifier = ""
    s.deformer_modifier = ""
    s.vertex_count = 0
    s.topology = ""
    s.cor_key = ""
    s.cor_fallbacks = 0
    return notes
