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
