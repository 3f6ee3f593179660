# SPDX-License-Identifier: GPL-3.0-or-later
"""Compare: a second skinning method shown beside the first, live.

When Object.skinkit.compare is on, every frame the bound mesh is also
deformed with compare_method and
- the viewport draws that second result over the mesh as a wireframe or a
  translucent surface in the chosen colour (a draw handler: only in a window);
- a companion object (its own copy of the mesh, parented to the bound object)
  holds the second result too; it is shown, moved aside by an offset, for
  Side by Side, and hidden otherwise;
- a colour attribute on the bound mesh, HEAT_ATTRIBUTE, holds a heat map:
  |A - B| per vertex (Difference) or the change of the area around each
  vertex against rest for the current method (Stress), scaled by a user range
  or automatically; shown in Solid mode with Attribute colour;
- figures for the panel: volume change against rest of both methods,
  largest and mean distance between them, the heat scale.

Everything Compare creates is removed when it is turned off (or on unbind).
The companion uses the same Geometry Nodes deformer as the bound object, so a
file saved with Compare on opens cleanly without the add-on (it shows the
last saved pose).
"""

import bpy
import numpy as np

from ... import compat
from ....core import measure
from ...data import stack, updates
from ...data.mesh import rest_positions

HEAT_ATTRIBUTE = "skinkit_heat"
MATERIAL = "SkinKit Compare"
MODIFIER = "SkinKit"


class Figures:
    """This frame's numbers for the panel (per bound object, not saved)."""

    def __init__(self):
        self.volume = {}          # method -> % change against rest, or None (open mesh)
        self.max_distance = 0.0   # largest |A - B|, object space units
        self.mean_distance = 0.0
        self.diagonal = 1.0       # rest bounding-box diagonal
        self.heat_scale = 0.0     # the value shown as the hottest colour
        self.heat_mode = 'NONE'
        self.difference = None    # (V,) |A - B|, for selecting the most affected


figures = {}  # object name -> Figures


def companion_name(obj):
    return obj.name + " (SkinKit Compare)"


def companion(obj):
    """The companion object, or None."""
    other = obj.skinkit.compare_object
    return other if other is not None and other.name in bpy.data.objects else None


def enable(obj):
    """Creates the companion and the heat attribute. Call from an operator or
    a property update (it adds an object to the scene), never from a
    depsgraph handler."""
    if companion(obj) is not None:
        _style(obj)
        return
    mesh = obj.data.copy()
    mesh.name = companion_name(obj)
    for name in (stack.ATTRIBUTE, HEAT_ATTRIBUTE):
        compat.remove_attribute(mesh, name)
    other = bpy.data.objects.new(companion_name(obj), mesh)
    for collection in obj.users_collection:
        collection.objects.link(other)
    if not other.users_collection:
        bpy.context.scene.collection.objects.link(other)
    if mesh.shape_keys is not None:
        other.shape_key_clear()
    other.parent = obj
    other.matrix_parent_inverse.identity()
    other.hide_select = True
    other.hide_render = True
    mod = other.modifiers.new(MODIFIER, 'NODES')
    mod.node_group = stack.positions_node_group()
    stack.write_own_positions(mesh, rest_positions(obj.data))
    obj.skinkit.compare_object = other
    heat = _heat_attribute(obj.data)
    compat.set_active_color(obj.data, heat)
    _style(obj)


def disable(obj):
    """Removes the companion, its mesh and material, and the heat attribute."""
    other = companion(obj)
    if other is not None:
        mesh = other.data
        bpy.data.objects.remove(other)
        if mesh is not None and mesh.users == 0:
            bpy.data.meshes.remove(mesh)
    obj.skinkit.compare_object = None
    _overlays.pop(obj.name, None)
    material = bpy.data.materials.get(MATERIAL)
    if material is not None and material.users == 0:
        bpy.data.materials.remove(material)
    if obj.type == 'MESH':
        compat.remove_attribute(obj.data, HEAT_ATTRIBUTE)
    figures.pop(obj.name, None)


def _heat_attribute(mesh):
    attr = mesh.color_attributes.get(HEAT_ATTRIBUTE) if hasattr(mesh, "color_attributes") \
        else mesh.attributes.get(HEAT_ATTRIBUTE)
    if attr is not None and (attr.data_type != 'FLOAT_COLOR' or attr.domain != 'POINT'):
        compat.remove_attribute(mesh, HEAT_ATTRIBUTE)
        attr = None
    if attr is None:
        attr = compat.new_color_attribute(mesh, HEAT_ATTRIBUTE)
    return attr


def _style(obj):
    """Applies the settings to the companion: shown aside for Side by Side,
    hidden (the draw handler overlays it) otherwise."""
    s = obj.skinkit
    other = companion(obj)
    if other is None:
        return
    side = s.compare_side_by_side
    other.location = tuple(s.compare_offset) if side else (0.0, 0.0, 0.0)
    other.display_type = 'SOLID'
    other.color = tuple(s.compare_color)
    material = bpy.data.materials.get(MATERIAL) or bpy.data.materials.new(MATERIAL)
    material.diffuse_color = tuple(s.compare_color)
    if other.data.materials:
        other.data.materials.clear()
    other.data.materials.append(material)
    try:
        other.hide_set(not side)
    except RuntimeError:  # not in the current view layer
        pass


def style_changed(obj):
    _style(obj)


# --- per frame ----------------------------------------------------------------

class State:
    """Per-object buffers of the live comparison (made on the first compared
    frame, forgotten with the live deformer's cache)."""

    def __init__(self, skin):
        # The geometry SkinKit's modifier receives (after any modifiers
        # before the Armature modifier), not necessarily the mesh's own.
        self.rest = skin.rest.astype(np.float64)
        self.triangles = skin.geometry.triangles()
        mesh = skin.obj.data
        if not skin.geometry.prestack:
            self.edges = np.empty(len(mesh.edges) * 2, dtype=np.int32)
            mesh.edges.foreach_get("vertices", self.edges)
            self.edges = self.edges.reshape(-1, 2)
        else:  # the edges of what the modifiers before make
            pairs = np.sort(self.triangles[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
            self.edges = np.unique(pairs, axis=0).astype(np.int32)
        self.closed = measure.is_closed(self.triangles) if len(self.triangles) else False
        self.rest_volume = measure.volume(self.rest, self.triangles) if self.closed else None
        self.rest_area = _vertex_areas(self.rest, self.triangles, len(self.rest))
        self.diagonal = float(np.linalg.norm(self.rest.max(0) - self.rest.min(0))) \
            if len(self.rest) else 1.0
        self.out = np.empty((len(self.rest), 3), dtype=np.float32)
        self.colors = np.ones((len(self.rest), 4), dtype=np.float32)


def _vertex_areas(positions, tris, count):
    """A third of the area of the triangles around each vertex."""
    p = positions.astype(np.float64)
    a, b, c = p[tris[:, 0]], p[tris[:, 1]], p[tris[:, 2]]
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1) / 3.0
    out = np.zeros(count)
    for k in range(3):
        out += np.bincount(tris[:, k], weights=area, minlength=count)
    return out


def heat_colors(values, scale, diverging, out):
    """Colours (V,4), scene linear, for values scaled by scale: Difference
    maps 0..scale from dark blue through green and yellow to red; Stress
    (diverging) maps -scale..scale from blue through grey to red."""
    t = values / scale if scale > 0 else np.zeros_like(values)
    if diverging:
        t = np.clip(t, -1.0, 1.0)
        pos, neg = np.maximum(t, 0.0), np.maximum(-t, 0.0)
        out[:, 0] = 0.5 * (1.0 - neg)
        out[:, 1] = 0.5 * (1.0 - pos - neg)
        out[:, 2] = 0.5 * (1.0 - pos)
    else:
        t = np.clip(t, 0.0, 1.0)
        # Linear values kept moderate: the viewport's view transform (Filmic,
        # AgX) desaturates bright colours towards white.
        stops = np.array([[0.0, 0.005, 0.1], [0.0, 0.08, 0.5], [0.02, 0.35, 0.03],
                          [0.6, 0.45, 0.0], [0.6, 0.01, 0.0]])
        x = t * (len(stops) - 1)
        i = np.minimum(x.astype(np.int64), len(stops) - 2)
        f = (x - i)[:, None]
        out[:, :3] = stops[i] * (1.0 - f) + stops[i + 1] * f
    out[:, 3] = 1.0
    return out


def update(obj, state, skin, inputs, positions, mode):
    """Deforms with the comparison method, writes the companion and the heat
    map, and computes the figures. positions: this frame's (V,3) result of
    the current method."""
    s = obj.skinkit
    other = companion(obj)
    method_b = s.compare_method
    skin.prepare(method_b, s.blend_group)
    skin.deform(method_b, inputs, state.out, dqs_scale=mode)
    if other is not None and len(other.data.vertices) == len(state.out):
        stack.write_own_positions(other.data, state.out)
    _overlay(obj, state)
    a = positions.astype(np.float64)
    b = state.out.astype(np.float64)
    fig = figures.setdefault(obj.name, Figures())
    fig.diagonal = state.diagonal
    d = np.linalg.norm(a - b, axis=1)
    fig.difference = d
    fig.max_distance = float(d.max()) if len(d) else 0.0
    fig.mean_distance = float(d.mean()) if len(d) else 0.0
    for method, p in ((s.method, a), (method_b, b)):
        fig.volume[method] = (100.0 * (measure.volume(p, state.triangles) / state.rest_volume - 1.0)
                              if state.closed and state.rest_volume else None)
    fig.heat_mode = s.compare_heat
    if s.compare_heat == 'NONE':
        fig.heat_scale = 0.0
        return
    if s.compare_heat == 'DIFFERENCE':
        values = d
        diverging = False
    else:  # STRESS: area change around each vertex, current method
        area = _vertex_areas(a, state.triangles, len(a))
        with np.errstate(divide="ignore", invalid="ignore"):
            values = np.where(state.rest_area > 0, area / state.rest_area - 1.0, 0.0)
        diverging = True
    if s.compare_auto_range:
        scale = float(np.abs(values).max()) if len(values) else 0.0
    else:
        scale = float(s.compare_range)
    fig.heat_scale = scale
    heat_colors(values, scale, diverging, state.colors)
    attr = obj.data.color_attributes.get(HEAT_ATTRIBUTE) if hasattr(obj.data, "color_attributes") \
        else obj.data.attributes.get(HEAT_ATTRIBUTE)
    if attr is not None and len(attr.data) == len(state.colors):
        attr.data.foreach_set("color", state.colors.reshape(-1))
        # Blender copies the mesh again for the viewport only when told to; the
        # update this causes is SkinKit's own, not an edit to bind again from.
        updates.written_by_skinkit(obj.data)
        obj.data.update_tag()


def select_most_affected(obj, fraction):
    """Selects the vertices whose |A - B| is at least fraction of the largest;
    returns how many (None before the first compared frame)."""
    fig = figures.get(obj.name)
    if fig is None or fig.difference is None or len(fig.difference) != len(obj.data.vertices):
        return None
    d = fig.difference
    selected = d >= fraction * d.max() if d.max() > 0 else np.zeros(len(d), dtype=bool)
    obj.data.vertices.foreach_set("select", selected)
    obj.data.update()
    return int(selected.sum())


# --- the viewport overlay ---------------------------------------------------------

_overlays = {}  # object name -> (batch, shader, style)
_handler = None


def _overlay(obj, state):
    """Rebuilds obj's overlay batch from this frame's second result."""
    if bpy.app.background:
        return
    s = obj.skinkit
    if s.compare_side_by_side or s.compare_style == 'NONE':
        _overlays.pop(obj.name, None)
        return
    try:
        import gpu  # not at the top: background Blender has no GPU module
        from gpu_extras.batch import batch_for_shader  # (nor this)
    except ImportError:  # pragma: no cover (a build without the GPU module)
        return
    shader = compat.uniform_color_shader(gpu)
    if s.compare_style == 'WIRE':
        batch = batch_for_shader(shader, 'LINES', {"pos": state.out}, indices=state.edges)
    else:
        batch = batch_for_shader(shader, 'TRIS', {"pos": state.out}, indices=state.triangles)
    _overlays[obj.name] = (batch, shader, s.compare_style)
    for window in bpy.context.window_manager.windows if bpy.context.window_manager else ():
        for area in window.screen.areas:
            if area.type == 'VIEW_3D':
                area.tag_redraw()


def _draw():
    import gpu  # not at the top: background Blender has no GPU module
    for name, (batch, shader, style) in list(_overlays.items()):
        obj = bpy.data.objects.get(name)
        if obj is None or obj.type != 'MESH' or not obj.skinkit.compare or \
                obj.skinkit.compare_side_by_side or not obj.visible_get():
            continue
        color = tuple(obj.skinkit.compare_color)
        gpu.state.blend_set('ALPHA')
        if style == 'WIRE':
            gpu.state.depth_test_set('NONE')  # in front, like X-ray
            gpu.state.line_width_set(1.5)
        else:
            gpu.state.depth_test_set('LESS_EQUAL')
            gpu.state.depth_mask_set(False)
        gpu.matrix.push()
        gpu.matrix.multiply_matrix(obj.matrix_world)
        shader.bind()
        shader.uniform_float("color", color)
        batch.draw(shader)
        gpu.matrix.pop()
        gpu.state.depth_mask_set(True)
        gpu.state.depth_test_set('NONE')
        gpu.state.line_width_set(1.0)
        gpu.state.blend_set('NONE')


# --- the live deformer's hooks ------------------------------------------------------

_states = {}  # object name -> State


def _comparing(obj):
    s = obj.skinkit
    return s.compare and s.compare_object is not None


class FrameObserver:
    """Deforms the second method after each frame the live deformer deforms."""

    @staticmethod
    def key(obj):
        s = obj.skinkit
        return ((s.compare_method, s.compare_heat, s.compare_auto_range, s.compare_range,
                 s.compare_style, s.compare_side_by_side) if _comparing(obj) else None)

    @staticmethod
    def deformed(obj, skin, inputs, positions, dqs_scale):
        if not _comparing(obj):
            return
        state = _states.get(obj.name)
        if state is None:
            state = _states[obj.name] = State(skin)
        update(obj, state, skin, inputs, positions, dqs_scale)

    @staticmethod
    def forget(name):
        _states.pop(name, None)


def unbinding(obj):
    """Removes everything Compare made for obj, before its binding goes."""
    disable(obj)
    if obj.skinkit.compare:
        obj.skinkit.compare = False


def register():
    global _handler
    if _handler is None and not bpy.app.background:
        _handler = bpy.types.SpaceView3D.draw_handler_add(_draw, (), 'WINDOW', 'POST_VIEW')


def unregister():
    global _handler
    if _handler is not None:
        bpy.types.SpaceView3D.draw_handler_remove(_handler, 'WINDOW')
        _handler = None
    _overlays.clear()
    _states.clear()
