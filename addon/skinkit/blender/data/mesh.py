# SPDX-License-Identifier: GPL-3.0-or-later
"""The mesh as SkinKit reads it: rest positions, triangles, topology, and
where it sits relative to its armature."""

import hashlib

import numpy as np


def rest_positions(mesh):
    """(V,3) float32 rest positions, mesh object space (never modified)."""
    co = np.empty(len(mesh.vertices) * 3, dtype=np.float32)
    mesh.vertices.foreach_get("co", co)
    return co.reshape(-1, 3)


def polygon_corners(mesh):
    """(loop_start (P,), loop_total (P,), corner vertex indices (L,)), int32:
    each polygon's corners and the vertex of every corner."""
    count = len(mesh.polygons)
    start = np.empty(count, dtype=np.int32)
    mesh.polygons.foreach_get("loop_start", start)
    corners = np.empty(len(mesh.loops), dtype=np.int32)
    corner_vert = mesh.attributes.get(".corner_vert")
    if corner_vert is not None and corner_vert.domain == 'CORNER' and corner_vert.data_type == 'INT':
        # Blender 4.0+: the corners' vertices are an attribute, copied at once
        # (loops' vertex_index goes through RNA one corner at a time: 24 ms
        # against 0.1 ms at 360k corners), and the polygons are offsets into
        # the corners, so each one's size is the next one's start minus its own.
        corner_vert.data.foreach_get("value", corners)
        total = np.diff(np.append(start, np.int32(len(mesh.loops)))).astype(np.int32)
    else:
        total = np.empty(count, dtype=np.int32)
        mesh.polygons.foreach_get("loop_total", total)
        mesh.loops.foreach_get("vertex_index", corners)
    return start, total, corners


def triangles(mesh):
    """(T,3) int32 vertex indices of the mesh's triangulation."""
    mesh.calc_loop_triangles()
    tris = np.empty(len(mesh.loop_triangles) * 3, dtype=np.int32)
    mesh.loop_triangles.foreach_get("vertices", tris)
    return tris.reshape(-1, 3)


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


def object_to_armature(obj_eval, arm_eval):
    """(4,4) float64 map from the mesh's object space to its armature's
    object space (Blender's premat): armature.matrix_world^-1 @ mesh.matrix_world."""
    return (np.array(arm_eval.matrix_world.inverted_safe(), dtype=np.float64)
            @ np.array(obj_eval.matrix_world, dtype=np.float64))
