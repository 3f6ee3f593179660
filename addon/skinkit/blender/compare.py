# SPDX-License-Identifier: GPL-3.0-or-later
"""Compare: a second skinning method shown beside the first, live.

When Object.skinkit.compare is on, every frame the bound mesh is also
deformed with compare_method and
- a companion object (its own copy of the mesh, parented to the bound object,
  drawn as a wireframe or translucent overlay in the chosen colour, or moved
  aside by an offset) shows that second result;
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

from . import binding, compat
from ..core import measure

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
    for name in (binding.ATTRIBUTE, HEAT_ATTRIBUTE):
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
    mod.node_group = binding.deformer_node_group()
    binding.write_positions(mesh, _rest(obj))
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
    material = bpy.data.materials.get(MATERIAL)
    if material is not None and material.users == 0:
        bpy.data.materials.remove(material)
    if obj.type == 'MESH':
        compat.remove_attribute(obj.data, HEAT_ATTRIBUTE)
    figures.pop(obj.name, None)


def _rest(obj):
    co = np.empty(len(obj.data.vertices) * 3, dtype=np.float32)
    obj.data.vertices.foreach_get("co", co)
    return co.reshape(-1, 3)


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
    """Applies the overlay settings to the companion."""
    s = obj.skinkit
    other = companion(obj)
    if other is None:
        return
    other.location = tuple(s.compare_offset) if s.compare_side_by_side else (0.0, 0.0, 0.0)
    other.hide_viewport = False
    other.show_in_front = s.compare_style == 'WIRE' and not s.compare_side_by_side
    other.display_type = 'WIRE' if s.compare_style == 'WIRE' else 'SOLID'
    other.show_wire = s.compare_style == 'WIRE'
    other.color = tuple(s.compare_color)
    material = bpy.data.materials.get(MATERIAL) or bpy.data.materials.new(MATERIAL)
    material.diffuse_color = tuple(s.compare_color)  # Solid mode uses its alpha
    if other.data.materials:
        other.data.materials.clear()
    other.data.materials.append(material)


def style_changed(obj):
    _style(obj)


# --- per frame ----------------------------------------------------------------

class State:
    """Per-object buffers of the live comparison (kept by the runtime cache)."""

    def __init__(self, obj):
        mesh = obj.data
        self.rest = _rest(obj).astype(np.float64)
        self.triangles = _triangles(mesh)
        self.closed = measure.is_closed(self.triangles) if len(self.triangles) else False
        self.rest_volume = measure.volume(self.rest, self.triangles) if self.closed else None
        self.rest_area = _vertex_areas(self.rest, self.triangles, len(self.rest))
        self.diagonal = float(np.linalg.norm(self.rest.max(0) - self.rest.min(0))) \
            if len(self.rest) else 1.0
        self.out = np.empty((len(self.rest), 3), dtype=np.float32)
        self.colors = np.ones((len(self.rest), 4), dtype=np.float32)


def _triangles(mesh):
    mesh.calc_loop_triangles()
    tris = np.empty(len(mesh.loop_triangles) * 3, dtype=np.int32)
    mesh.loop_triangles.foreach_get("vertices", tris)
    return tris.reshape(-1, 3)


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
    """Colours (V,4) for values scaled by scale: Difference maps 0..scale
    from dark blue through green and yellow to red; Stress (diverging) maps
    -scale..scale from blue through white to red."""
    t = values / scale if scale > 0 else np.zeros_like(values)
    if diverging:
        t = np.clip(t, -1.0, 1.0)
        pos, neg = np.maximum(t, 0.0), np.maximum(-t, 0.0)
        out[:, 0] = 1.0 - neg
        out[:, 1] = 1.0 - pos - neg
        out[:, 2] = 1.0 - pos
    else:
        t = np.clip(t, 0.0, 1.0)
        stops = np.array([[0.05, 0.05, 0.35], [0.0, 0.45, 0.9], [0.1, 0.8, 0.3],
                          [0.95, 0.85, 0.1], [0.9, 0.1, 0.05]])
        x = t * (len(stops) - 1)
        i = np.minimum(x.astype(np.int64), len(stops) - 2)
        f = (x - i)[:, None]
        out[:, :3] = stops[i] * (1.0 - f) + stops[i + 1] * f
    out[:, 3] = 1.0
    return out


def update(obj, state, source, inputs, positions, mode):
    """Deforms with the comparison method, writes the companion and the heat
    map, and computes the figures. positions: this frame's (V,3) result of
    the current method."""
    s = obj.skinkit
    other = companion(obj)
    method_b = s.compare_method
    source.prepare(method_b, s.blend_group)
    source.deform(method_b, inputs, state.out, dqs_scale=mode)
    if other is not None and len(other.data.vertices) == len(state.out):
        binding.write_positions(other.data, state.out)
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
