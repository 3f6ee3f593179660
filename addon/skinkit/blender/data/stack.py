# SPDX-License-Identifier: GPL-3.0-or-later
"""SkinKit's place in the modifier stack: the Armature modifier it takes
over, its own Geometry Nodes modifier and node group, and the point
attribute that carries the deformed positions to it."""

import bpy

from .. import compat

NODE_GROUP = "SkinKit Deform"
ATTRIBUTE = "skinkit_position"
MODIFIER = "SkinKit"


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


def write_positions(mesh, positions):
    """Writes (V,3) float32 object-space positions into SkinKit's attribute."""
    attr = compat.float_vector_attribute(mesh, ATTRIBUTE)
    attr.data.foreach_set("vector", positions.reshape(-1))
    mesh.update_tag()
