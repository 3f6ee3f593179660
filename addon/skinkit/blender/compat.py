# SPDX-License-Identifier: GPL-3.0-or-later
"""Every difference between Blender versions that SkinKit meets, in one place.

Supported: Blender 3.4 (Debian's) up to 4.x/5.x (the official releases).
"""

import bpy
import numpy as np

VERSION = bpy.app.version


def new_geometry_group(name, object_inputs=()):
    """A Geometry Nodes group with one Geometry input (then one Object input
    per name in object_inputs) and one Geometry output."""
    group = bpy.data.node_groups.new(name, 'GeometryNodeTree')
    if hasattr(group, "interface"):  # 4.0+
        group.interface.new_socket("Geometry", in_out='INPUT', socket_type='NodeSocketGeometry')
        for socket in object_inputs:
            group.interface.new_socket(socket, in_out='INPUT', socket_type='NodeSocketObject')
        group.interface.new_socket("Geometry", in_out='OUTPUT', socket_type='NodeSocketGeometry')
    else:  # 3.x
        group.inputs.new('NodeSocketGeometry', "Geometry")
        for socket in object_inputs:
            group.inputs.new('NodeSocketObject', socket)
        group.outputs.new('NodeSocketGeometry', "Geometry")
    return group


def group_input_identifier(group, name):
    """The identifier under which a modifier stores its value for the group
    input `name` (modifier[identifier] = value), or None."""
    if hasattr(group, "interface"):  # 4.0+
        for item in group.interface.items_tree:
            if getattr(item, "in_out", None) == 'INPUT' and item.name == name:
                return item.identifier
        return None
    socket = group.inputs.get(name)
    return socket.identifier if socket is not None else None


def modifier_input(mod, identifier):
    """The value a Geometry Nodes modifier gives its group input identifier
    (5.1+: mod.properties.inputs.<identifier>.value; before: mod[identifier])."""
    inputs = getattr(getattr(mod, "properties", None), "inputs", None)
    if inputs is not None:
        socket = getattr(inputs, identifier, None)
        return getattr(socket, "value", None)
    return mod.get(identifier)


def set_modifier_input(mod, identifier, value):
    inputs = getattr(getattr(mod, "properties", None), "inputs", None)
    if inputs is not None:
        getattr(inputs, identifier).value = value
    else:
        mod[identifier] = value


def socket_of_type(sockets, name, socket_type):
    """The socket called name of socket_type among a node's inputs or
    outputs: 3.x keeps one socket per data type (all but one disabled), 4.x
    one socket that changes type."""
    candidates = [s for s in sockets if s.name == name]
    for socket in candidates:
        if socket.type == socket_type and socket.enabled:
            return socket
    for socket in candidates:
        if socket.type == socket_type:
            return socket
    for socket in candidates:
        if socket.enabled:
            return socket
    raise RuntimeError("node has no %s socket '%s'" % (socket_type, name))


def named_attribute_output(node, data_type):
    """The output socket of a Named Attribute node for data_type."""
    socket_type = {'FLOAT_VECTOR': 'VECTOR', 'FLOAT': 'VALUE', 'BOOLEAN': 'BOOLEAN'}[data_type]
    for socket in node.outputs:
        if socket.type == socket_type and socket.enabled:
            return socket
    for socket in node.outputs:  # 3.x keeps every type's socket; pick by type
        if socket.type == socket_type:
            return socket
    raise RuntimeError("Named Attribute node has no %s output" % socket_type)


def store_value_input(node):
    """The Value input of a Store Named Attribute node for its data_type (3.x
    has one socket per type, 4.x one socket that changes type)."""
    candidates = [s for s in node.inputs if s.name == "Value"]
    for socket in candidates:
        if socket.enabled and socket.type == 'VALUE':
            return socket
    for socket in candidates:
        if socket.enabled:
            return socket
    raise RuntimeError("Store Named Attribute node has no Value input")


def move_modifier(obj, name, index):
    """Moves modifier `name` of obj to stack position `index`."""
    modifiers = obj.modifiers
    current = modifiers.find(name)
    if current < 0 or current == index:
        return
    if hasattr(modifiers, "move"):  # 3.5+
        modifiers.move(current, index)
        return
    with_override(obj, lambda: bpy.ops.object.modifier_move_to_index(modifier=name, index=index))


def with_override(obj, fn):
    """Runs an operator callable with obj as the context object."""
    override = {"object": obj, "active_object": obj}
    if hasattr(bpy.context, "temp_override"):  # 3.2+
        with bpy.context.temp_override(**override):
            return fn()
    return fn(override)  # pragma: no cover (pre-3.2)


def float_vector_attribute(mesh, name):
    """The point-domain FLOAT_VECTOR attribute `name` of mesh, created if missing
    (replaced if it exists with another type or domain)."""
    attr = mesh.attributes.get(name)
    if attr is not None and (attr.data_type != 'FLOAT_VECTOR' or attr.domain != 'POINT'):
        mesh.attributes.remove(attr)
        attr = None
    if attr is None:
        attr = mesh.attributes.new(name, 'FLOAT_VECTOR', 'POINT')
    return attr


def remove_attribute(mesh, name):
    attr = mesh.attributes.get(name)
    if attr is not None:
        mesh.attributes.remove(attr)


def is_editable(id_block):
    """Whether Blender lets id_block's data be written (linked library data
    is read-only; writes to it are silently dropped). ID.is_editable is 4.x+;
    before it, linked is the read-only case."""
    if hasattr(id_block, "is_editable"):
        return id_block.is_editable
    return id_block.library is None


def has_alembic():
    """Whether this Blender build can export Alembic (the official builds
    can; Debian's 3.4 is built without it)."""
    return bool(getattr(bpy.app.build_options, "alembic", False)) and \
        hasattr(bpy.ops.wm, "alembic_export")


def preserve_volume_scale_mode():
    """How this Blender's Armature modifier (Preserve Volume) treats bone
    scale: 'two_phase' up to 3.x, 'pivot' (scale about the vertex) from 4.0."""
    return "pivot" if VERSION >= (4, 0, 0) else "two_phase"


def new_color_attribute(mesh, name):
    """A point-domain float colour attribute (a colour attribute in 3.2+)."""
    if hasattr(mesh, "color_attributes"):
        return mesh.color_attributes.new(name, 'FLOAT_COLOR', 'POINT')
    return mesh.attributes.new(name, 'FLOAT_COLOR', 'POINT')  # pragma: no cover


def set_active_color(mesh, attr):
    """Makes attr the colour attribute Solid mode's Attribute colour shows."""
    colors = getattr(mesh, "color_attributes", None)
    if colors is None:
        return
    if hasattr(colors, "active_color_name"):  # 4.x
        colors.active_color_name = attr.name
    else:
        colors.active_color = attr
    if hasattr(colors, "render_color_index"):
        index = next((i for i, a in enumerate(colors) if a.name == attr.name), None)
        if index is not None:
            colors.render_color_index = index


def show_attribute_colors(screen):
    """Every 3D view of screen in Solid mode, coloured by the active colour
    attribute ('VERTEX' is the enum of Attribute colour in 3.x and 4.x), with
    wireframes in object colour. Returns how many views."""
    count = 0
    for area in screen.areas:
        if area.type != 'VIEW_3D':
            continue
        for space in area.spaces:
            if space.type == 'VIEW_3D':
                space.shading.type = 'SOLID'
                space.shading.color_type = 'VERTEX'
                # Wireframes in their object's colour; no specular highlights,
                # which wash the heat colours out to white.
                space.shading.wireframe_color_type = 'OBJECT'
                space.shading.show_specular_highlight = False
                count += 1
    return count


def uniform_color_shader(gpu):
    """The built-in flat-colour shader (renamed from 3D_UNIFORM_COLOR in 3.4+)."""
    try:
        return gpu.shader.from_builtin('UNIFORM_COLOR')
    except (ValueError, TypeError):  # pragma: no cover (older names)
        return gpu.shader.from_builtin('3D_UNIFORM_COLOR')


def bone_selected(arm, bone):
    """Whether a bone of armature object arm is selected (Bone.select up to
    4.x; the pose bone's select from 5.0)."""
    if hasattr(bone, "select"):
        return bone.select
    pose_bone = arm.pose.bones.get(bone.name) if arm.pose else None
    return bool(pose_bone is not None and pose_bone.select)


def select_bone(arm, bone, state):
    if hasattr(bone, "select"):
        bone.select = state
    else:
        arm.pose.bones[bone.name].select = state


def edge_creases(mesh):
    """(C,2) vertex pairs and (C,) weights of the mesh's creased edges (the
    'crease_edge' attribute from 4.0, Edge.crease before)."""
    n = len(mesh.edges)
    weights = np.zeros(n, dtype=np.float32)
    attr = mesh.attributes.get("crease_edge")
    if attr is not None and attr.domain == 'EDGE':
        attr.data.foreach_get("value", weights)
    elif n and hasattr(mesh.edges[0], "crease"):
        mesh.edges.foreach_get("crease", weights)
    edges = np.empty(n * 2, dtype=np.int32)
    mesh.edges.foreach_get("vertices", edges)
    keep = weights > 0
    return edges.reshape(-1, 2)[keep], weights[keep]


def action_fcurves(id_block):
    """The F-curves of id_block's action (Action.fcurves up to 4.x; the
    channel bags of a layered action from 5.0), or None when a layered
    action has several slots (which F-curves apply is then not simple)."""
    anim = id_block.animation_data
    if anim is None or anim.action is None:
        return []
    action = anim.action
    if hasattr(action, "fcurves"):
        return list(action.fcurves)
    if len(getattr(action, "slots", ())) > 1:
        return None
    return [fc for layer in action.layers for strip in layer.strips
            for bag in strip.channelbags for fc in bag.fcurves]


def ui_scale(context=None):
    """The factor Blender's UI draws at (resolution scale times the display's
    DPI, as `system.ui_scale` gives it in every version)."""
    prefs = (context or bpy.context).preferences
    return float(getattr(prefs.system, "ui_scale", 1.0) or 1.0)


def ui_text_width(text, context=None):
    """Width in pixels of text in the UI's widget font at the current scale
    (blf.size took a DPI argument before 4.0)."""
    import blf  # not at the top: loaded only where text is measured (a drawn panel)
    prefs = (context or bpy.context).preferences
    try:
        points = float(prefs.ui_styles[0].widget.points)
    except (AttributeError, IndexError):  # pragma: no cover (the factory size)
        points = 11.0
    if VERSION < (4, 0, 0):
        blf.size(0, points, int(round(72 * ui_scale(context))))
    else:
        blf.size(0, points * ui_scale(context))
    return blf.dimensions(0, text)[0]


def content_width(context):
    """The width a panel's layout gets in the Properties editor: its region's
    width less the margins of the region and the panel (17 and 18 pixels at
    scale 1, as 3.4's window draws them)."""
    region = getattr(context, "region", None)
    width = region.width if region is not None else 300
    return width - 34 * ui_scale(context)


def wrap(text, width, context):
    """text as lines that each fit `width` pixels in the UI font."""
    lines, line = [], ""
    for word in text.split():
        candidate = (line + " " + word).strip()
        if line and ui_text_width(candidate, context) > width:
            lines.append(line)
            line = word
        else:
            line = candidate
    if line:
        lines.append(line)
    return lines


def note(layout, context, text, icon, box=True, width=None):
    """A sentence in a panel (or a dialog `width` wide), wrapped to its width,
    in a box by default."""
    scale = ui_scale(context)
    width = content_width(context) if width is None else width * scale
    width -= (30 if box else 20) * scale + 20 * scale  # the box and text margins, the icon
    col = (layout.box() if box else layout).column(align=True)
    col.scale_y = 0.8
    for i, line in enumerate(wrap(text, width, context)):
        col.label(text=line, icon=icon if i == 0 else 'BLANK1')
