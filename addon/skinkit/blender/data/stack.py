# SPDX-License-Identifier: GPL-3.0-or-later
"""SkinKit's place in the modifier stack, and what it owns there.

A bound object keeps its Armature modifier, on as the user had it but with
Vertex Groups and Bone Envelopes off: it deforms nothing, and it keeps
Blender's own relation to the armature, so the rig is evaluated whenever
the mesh is (rig hidden from viewports or renders, its collection excluded,
final renders, motion-blur sub-frames). Right after it sits SkinKit's
Geometry Nodes modifier: Set Position to the positions SkinKit writes into
a carrier, a point cloud mesh that SkinKit owns (one per bound object), read
through Object Info and Sample Index by vertex index. The user's mesh data
is never written; a mesh shared by several objects, or linked from a
library, deforms per object.

SkinKit finds what it owns by an ID-property tag, not by name, so append,
link, copy-paste and duplicates keep working ('SkinKit Deform.001' is still
SkinKit's). When the carrier's point count differs from the geometry the
modifier receives (topology edited, or SkinKit showing the rest shape on an
error), the node group passes its input through unchanged.
"""

import bpy

from .. import compat

TAG = "skinkit_tag"              # ID property on what SkinKit made (not "skinkit": Object.skinkit)
TAG_DEFORMER = "deformer-2"      # the node group (version 2: carrier input)
TAG_POSITIONS = "positions"      # node group of SkinKit's own meshes (Compare)
TAG_CARRIER = "carrier"          # the carrier object and its mesh
OWNER = "skinkit_owner"          # on a carrier: the name of the object it serves
ATTRIBUTE = "skinkit_position"   # (V,3) positions in the carrier, mesh object space
MODIFIER = "SkinKit"
NODE_GROUP = "SkinKit Deform"
POSITIONS_GROUP = "SkinKit Positions"
CARRIER_SOCKET = "Carrier"
LEGACY_GROUP = "SkinKit Deform"  # version 1 (no tag): positions in the user's mesh


def tagged(id_block, value):
    return id_block is not None and id_block.get(TAG) == value


# --- the Armature modifier -------------------------------------------------------

def armature_modifiers(obj):
    """The Armature modifiers that deform obj as Blender evaluates it: on in
    the viewport or in renders, with an armature set. (One without an
    armature deforms nothing, and Blender ignores it.)"""
    return [m for m in obj.modifiers if m.type == 'ARMATURE' and m.object is not None
            and (m.show_viewport or m.show_render)]


def armature_modifier(obj):
    """The Armature modifier a bind takes over: the first that deforms, else
    the first with an armature (switched off), or None."""
    on = armature_modifiers(obj)
    if on:
        return on[0]
    return next((m for m in obj.modifiers if m.type == 'ARMATURE' and m.object is not None), None)


def bound_armature_modifier(obj):
    """The Armature modifier a binding took over (by name; if it was renamed,
    the one of the bound armature right before SkinKit's modifier), or None."""
    s = obj.skinkit
    mod = obj.modifiers.get(s.armature_modifier) if s.armature_modifier else None
    if mod is not None and mod.type == 'ARMATURE':
        return mod
    deformer = deformer_modifier(obj)
    index = obj.modifiers.find(deformer.name) if deformer is not None else len(obj.modifiers)
    for mod in reversed(obj.modifiers[:index]):
        if mod.type == 'ARMATURE' and mod.object == s.armature:
            return mod
    return None


def modifiers_before(obj, mod):
    """The modifiers before mod that Blender evaluates (viewport or render);
    an Armature modifier without an armature deforms nothing and is left out."""
    index = obj.modifiers.find(mod.name)
    return [m for m in obj.modifiers[:index] if (m.show_viewport or m.show_render)
            and not (m.type == 'ARMATURE' and m.object is None)]


# --- SkinKit's modifier and node groups ------------------------------------------

def is_deformer_group(group):
    return tagged(group, TAG_DEFORMER)


def is_legacy_group(group):
    return group is not None and TAG not in group and group.name.startswith(LEGACY_GROUP)


def deformer_modifier(obj):
    """SkinKit's own modifier on obj (whatever it is called), or None. A
    modifier of a binding made by an earlier SkinKit counts too."""
    for mod in obj.modifiers:
        if mod.type == 'NODES' and (is_deformer_group(mod.node_group)
                                    or is_legacy_group(mod.node_group)):
            return mod
    s = obj.skinkit
    if s.deformer_modifier:  # its node group was deleted: still SkinKit's
        mod = obj.modifiers.get(s.deformer_modifier)
        if mod is not None and mod.type == 'NODES' and mod.node_group is None:
            return mod
    return None


def _find_group(tag):
    for group in bpy.data.node_groups:
        if tagged(group, tag) and group.bl_idname == 'GeometryNodeTree' and group.library is None:
            return group
    return None


def deformer_node_group():
    """The shared node group of bound objects (made on first use): Set
    Position to the carrier's ATTRIBUTE, sampled by vertex index, where the
    carrier has as many points as the geometry coming in; that geometry
    unchanged where not."""
    group = _find_group(TAG_DEFORMER)
    if group is not None:
        return group
    group = compat.new_geometry_group(NODE_GROUP, object_inputs=(CARRIER_SOCKET,))
    group[TAG] = TAG_DEFORMER
    nodes, links = group.nodes, group.links
    group_in = nodes.new('NodeGroupInput')
    group_out = nodes.new('NodeGroupOutput')
    info = nodes.new('GeometryNodeObjectInfo')
    info.transform_space = 'ORIGINAL'
    positions = nodes.new('GeometryNodeInputNamedAttribute')
    positions.data_type = 'FLOAT_VECTOR'
    positions.inputs["Name"].default_value = ATTRIBUTE
    index = nodes.new('GeometryNodeInputIndex')
    sample = nodes.new('GeometryNodeSampleIndex')
    sample.data_type = 'FLOAT_VECTOR'
    sample.domain = 'POINT'
    size_in = nodes.new('GeometryNodeAttributeDomainSize')
    size_carrier = nodes.new('GeometryNodeAttributeDomainSize')
    for node in (size_in, size_carrier):
        node.component = 'MESH'
    same = nodes.new('FunctionNodeCompare')
    same.data_type = 'INT'
    same.operation = 'EQUAL'
    set_position = nodes.new('GeometryNodeSetPosition')
    for node, x, y in ((group_in, -900, 0), (info, -700, -200), (positions, -700, -450),
                       (index, -700, -550), (sample, -450, -250), (size_in, -450, 150),
                       (size_carrier, -450, 0), (same, -250, 100), (set_position, -50, 0),
                       (group_out, 150, 0)):
        node.location = (x, y)
    links.new(group_in.outputs[CARRIER_SOCKET], info.inputs["Object"])
    links.new(info.outputs["Geometry"], sample.inputs["Geometry"])
    links.new(compat.named_attribute_output(positions, 'FLOAT_VECTOR'),
              compat.socket_of_type(sample.inputs, "Value", 'VECTOR'))
    links.new(index.outputs[0], sample.inputs["Index"])
    links.new(group_in.outputs[0], size_in.inputs[0])
    links.new(info.outputs["Geometry"], size_carrier.inputs[0])
    links.new(size_in.outputs["Point Count"], compat.socket_of_type(same.inputs, "A", 'INT'))
    links.new(size_carrier.outputs["Point Count"], compat.socket_of_type(same.inputs, "B", 'INT'))
    links.new(group_in.outputs[0], set_position.inputs["Geometry"])
    links.new(compat.socket_of_type(same.outputs, "Result", 'BOOLEAN'),
              set_position.inputs["Selection"])
    links.new(compat.socket_of_type(sample.outputs, "Value", 'VECTOR'),
              set_position.inputs["Position"])
    links.new(set_position.outputs[0], group_out.inputs[0])
    return group


def positions_node_group():
    """Node group for meshes SkinKit owns itself (Compare's companion): Set
    Position to the mesh's own ATTRIBUTE."""
    group = _find_group(TAG_POSITIONS)
    if group is not None:
        return group
    group = compat.new_geometry_group(POSITIONS_GROUP)
    group[TAG] = TAG_POSITIONS
    nodes, links = group.nodes, group.links
    group_in = nodes.new('NodeGroupInput')
    group_out = nodes.new('NodeGroupOutput')
    positions = nodes.new('GeometryNodeInputNamedAttribute')
    positions.data_type = 'FLOAT_VECTOR'
    positions.inputs["Name"].default_value = ATTRIBUTE
    set_position = nodes.new('GeometryNodeSetPosition')
    links.new(group_in.outputs[0], set_position.inputs["Geometry"])
    links.new(compat.named_attribute_output(positions, 'FLOAT_VECTOR'),
              set_position.inputs["Position"])
    links.new(set_position.outputs[0], group_out.inputs[0])
    return group


def remove_unused_groups():
    for group in [g for g in bpy.data.node_groups if g.users == 0 and g.library is None
                  and (TAG in g or is_legacy_group(g))]:
        bpy.data.node_groups.remove(group)


# --- the carrier ----------------------------------------------------------------

def carrier_of(mod):
    """The carrier object mod's node group reads, or None."""
    if mod is None or not is_deformer_group(mod.node_group):
        return None
    key = compat.group_input_identifier(mod.node_group, CARRIER_SOCKET)
    carrier = compat.modifier_input(mod, key) if key else None
    return carrier if isinstance(carrier, bpy.types.Object) and tagged(carrier, TAG_CARRIER) \
        else None


def set_carrier(mod, carrier):
    compat.set_modifier_input(mod, compat.group_input_identifier(mod.node_group, CARRIER_SOCKET),
                              carrier)
    # Setting the input by its ID property runs no update: assigning the
    # node group again makes Blender rebuild the modifier's relations, so it
    # reads the new carrier from the next evaluation on.
    mod.node_group = mod.node_group


def new_carrier(owner):
    """A carrier for the object owner (no points yet: resize() gives them).
    Not linked to any scene: the modifier's reference brings it into the
    dependency graph."""
    mesh = bpy.data.meshes.new(".SkinKit " + owner.name)
    mesh[TAG] = TAG_CARRIER
    carrier = bpy.data.objects.new(".SkinKit " + owner.name, mesh)
    carrier[TAG] = TAG_CARRIER
    carrier[OWNER] = owner.name
    return carrier


def resize(carrier, count):
    """Gives the carrier count points (and the positions attribute)."""
    mesh = carrier.data
    if len(mesh.vertices) != count:
        mesh.clear_geometry()
        mesh.vertices.add(count)
    compat.float_vector_attribute(mesh, ATTRIBUTE)


def show_input(carrier):
    """Makes SkinKit's modifier pass its input through (the rest shape)."""
    if carrier is not None and len(carrier.data.vertices):
        carrier.data.clear_geometry()
        carrier.data.update_tag()


def write_positions(carrier, positions):
    """Writes (V,3) float32 object-space positions into the carrier."""
    mesh = carrier.data
    if len(mesh.vertices) != len(positions):
        resize(carrier, len(positions))
    attr = mesh.attributes.get(ATTRIBUTE) or compat.float_vector_attribute(mesh, ATTRIBUTE)
    attr.data.foreach_set("vector", positions.reshape(-1))
    mesh.update_tag()


def remove_carrier(carrier):
    if carrier is None or carrier.name not in bpy.data.objects:
        return
    mesh = carrier.data
    bpy.data.objects.remove(carrier)
    if mesh is not None and mesh.users == 0:
        bpy.data.meshes.remove(mesh)


def write_own_positions(mesh, positions):
    """Writes (V,3) float32 positions into ATTRIBUTE of a mesh SkinKit owns."""
    attr = compat.float_vector_attribute(mesh, ATTRIBUTE)
    attr.data.foreach_set("vector", positions.reshape(-1))
    mesh.update_tag()
