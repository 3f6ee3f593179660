# SPDX-License-Identifier: GPL-3.0-or-later
"""Reading vertex-group weights into CSR influences, once per bind.

Blender has no bulk API for vertex-group weights, so there are two readers
with one result:
- by_nodes: a throw-away Geometry Nodes modifier on a temporary object that
  shares the mesh stores each group as a float point attribute, read back
  with foreach_get (about 10x faster than a Python loop on large meshes). It
  adds an object to the scene for a moment, so it is used only from
  operators and bakes, never inside depsgraph handlers;
- by_loop: a Python loop over the vertices and their groups, safe anywhere.
"""

import collections
import contextlib
import hashlib

import bpy
import numpy as np

from .. import compat
from ..errors import UserError
from .mesh import rest_positions, topology_signature
from .updates import live_updates_held

_CHUNK_FLOATS = 32 * 1024 * 1024  # bound on groups x vertices stored per evaluation (128 MB)


def _group_indices(obj, names):
    indices = []
    for name in names:
        group = obj.vertex_groups.get(name)
        if group is None:
            raise UserError("Vertex group '%s' is missing: its bone's group was renamed or "
                              "deleted. Press Rebind." % name)
        indices.append(group.index)
    return indices


@contextlib.contextmanager
def _progress(total):
    """The window manager's progress indicator (cursor counter) for long reads;
    a no-op without a window, as in background mode."""
    wm = getattr(bpy.context, "window_manager", None)
    if wm is None or not wm.windows or total < 100000:
        yield lambda done: None
        return
    wm.progress_begin(0, total)
    try:
        yield wm.progress_update
    finally:
        wm.progress_end()


def _by_loop(obj, names):
    """(vertex, slot, weight) entries with a Python loop."""
    slot_of_group = {g: slot for slot, g in enumerate(_group_indices(obj, names))}
    get = slot_of_group.get
    vertices, slots, values = [], [], []
    mesh = obj.data
    with _progress(len(mesh.vertices)) as step:
        for v in mesh.vertices:
            for g in v.groups:
                slot = get(g.group)
                if slot is not None and g.weight != 0.0:
                    vertices.append(v.index)
                    slots.append(slot)
                    values.append(g.weight)
            if not v.index & 0xFFFF:
                step(v.index)
    return (np.asarray(vertices, dtype=np.int64), np.asarray(slots, dtype=np.int64),
            np.asarray(values, dtype=np.float32))


def _reader_group(names):
    """A node group storing each named vertex group as attribute 'skinkit_w<i>'."""
    group = compat.new_geometry_group(".SkinKit Weight Reader")
    nodes, links = group.nodes, group.links
    geometry = nodes.new('NodeGroupInput').outputs[0]
    for i, name in enumerate(names):
        read = nodes.new('GeometryNodeInputNamedAttribute')
        read.data_type = 'FLOAT'
        read.inputs["Name"].default_value = name
        store = nodes.new('GeometryNodeStoreNamedAttribute')
        store.data_type = 'FLOAT'
        store.domain = 'POINT'
        store.inputs["Name"].default_value = "skinkit_w%d" % i
        links.new(geometry, store.inputs["Geometry"])
        links.new(compat.named_attribute_output(read, 'FLOAT'), compat.store_value_input(store))
        geometry = store.outputs["Geometry"]
    links.new(geometry, nodes.new('NodeGroupOutput').inputs[0])
    return group


def _nodes_can_read(mesh, names):
    """The Named Attribute node reads an attribute by name, so a group whose
    name an attribute or UV map also uses (or our own 'skinkit_w*' names)
    must go through the loop."""
    taken = {a.name for a in mesh.attributes} | {uv.name for uv in mesh.uv_layers}
    return not any(n in taken or n.startswith("skinkit_w") for n in names)


def _by_nodes(obj, names):
    """(vertex, slot, weight) entries through a temporary Geometry Nodes evaluation."""
    mesh = obj.data
    count = len(mesh.vertices)
    vertices, slots, values = [], [], []
    buffer = np.empty(count, dtype=np.float32)
    chunk_size = int(np.clip(_CHUNK_FLOATS // max(count, 1), 8, 64))
    reader = group = None
    # The temporary object shares the mesh: no live updates meanwhile.
    with live_updates_held():
        try:
            reader = bpy.data.objects.new(".SkinKit Weight Reader", mesh)
            bpy.context.scene.collection.objects.link(reader)
            modifier = reader.modifiers.new("read", 'NODES')
            for start in range(0, len(names), chunk_size):
                chunk = names[start:start + chunk_size]
                if group is not None:
                    modifier.node_group = None
                    bpy.data.node_groups.remove(group)
                    group = None
                group = _reader_group(chunk)
                modifier.node_group = group
                evaluated = reader.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
                if len(evaluated.vertices) != count:
                    raise RuntimeError("the weight reader saw %d vertices, the mesh has %d"
                                       % (len(evaluated.vertices), count))
                for i in range(len(chunk)):
                    evaluated.attributes["skinkit_w%d" % i].data.foreach_get("value", buffer)
                    nz = np.flatnonzero(buffer)  # NaN counts as non-zero: it is reported later
                    vertices.append(nz)
                    slots.append(np.full(len(nz), start + i, dtype=np.int64))
                    values.append(buffer[nz].copy())
        finally:
            if reader is not None:
                bpy.data.objects.remove(reader)
            if group is not None:
                bpy.data.node_groups.remove(group)
    if not vertices:
        return np.empty(0, np.int64), np.empty(0, np.int64), np.empty(0, np.float32)
    return np.concatenate(vertices), np.concatenate(slots), np.concatenate(values)


def _read(obj, names, by_nodes):
    _group_indices(obj, names)  # a missing group: the same error from either reader
    # The node reader evaluates the mesh once per 8-64 groups: for thousands
    # of groups (a huge rig) the loop, whose cost is the weights themselves,
    # is faster.
    if by_nodes and len(names) <= 4 * 64 and _nodes_can_read(obj.data, names):
        try:
            return _by_nodes(obj, names)
        except Exception as e:  # any surprise in the node path: the loop is always right
            print("SkinKit: reading weights through nodes failed (%s); using the slower loop" % e)
    return _by_loop(obj, names)


class Influences(collections.namedtuple("Influences", "offsets bones weights")):
    """Per-vertex bone weights in CSR form: vertex v's entries are
    [offsets[v], offsets[v+1]); offsets (V+1,) int32, bones (nnz,) int32,
    weights (nnz,) float32."""


def read_influences(obj, bone_names, by_nodes=False):
    """Influences (bones are slots into bone_names) from the vertex groups named in
    bone_names; other groups are skipped, and so are zero weights.
    Raises UserError for a missing group or a NaN or negative weight."""
    vertex, slot, weight = _read(obj, list(bone_names), by_nodes)
    bad = np.flatnonzero(~np.isfinite(weight) | (weight < 0))
    if bad.size:
        entry = int(bad[np.argmin(vertex[bad])])
        raise UserError("Vertex %d has an invalid weight (%r) in group '%s'; fix the weights "
                          "and press Rebind" % (int(vertex[entry]), float(weight[entry]),
                                                bone_names[int(slot[entry])]))
    count = len(obj.data.vertices)
    order = np.lexsort((slot, vertex))  # by vertex, then slot: the same for both readers
    offsets = np.zeros(count + 1, dtype=np.int32)
    np.cumsum(np.bincount(vertex, minlength=count), out=offsets[1:])
    return Influences(offsets, slot[order].astype(np.int32), weight[order])


def dense_weights(obj, names):
    """{group name: (V,) float32 weights} for the named groups (by the loop:
    safe inside handlers). Missing groups read as zero."""
    present = [n for n in names if n in obj.vertex_groups]
    vertex, slot, weight = _by_loop(obj, present)
    out = {n: np.zeros(len(obj.data.vertices), dtype=np.float32) for n in names}
    for i, name in enumerate(present):
        rows = slot == i
        out[name][vertex[rows]] = weight[rows]
    return out


def fingerprint(obj):
    """Hash of everything a binding reads from obj's mesh: rest positions,
    topology, every vertex group's weights (by the loop: safe inside
    handlers), shape keys. Equal fingerprints mean the same binding."""
    mesh = obj.data
    h = hashlib.blake2b(digest_size=16)
    h.update(rest_positions(mesh).tobytes())
    h.update(topology_signature(mesh).encode())
    names = [g.name for g in obj.vertex_groups]
    h.update(repr(names).encode())
    for array in _by_loop(obj, names):
        h.update(array.tobytes())
    keys = mesh.shape_keys
    if keys is not None:
        co = np.empty(len(mesh.vertices) * 3, dtype=np.float32)
        for block in keys.key_blocks:
            block.data.foreach_get("co", co)
            h.update(block.name.encode())
            h.update(co.tobytes())
    return h.hexdigest()
