# SPDX-License-Identifier: GPL-3.0-or-later
"""Subdivided bakes: the skinned cage refined with OpenSubdiv stencils equals
Blender's Subdivision Surface modifier (Use Limit Surface off) on the same
deformed cage within 1e-4 of the bounding-box diagonal, creases included;
the added subdivided mesh plays the cache back."""

import os
import sys
import tempfile

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import harness  # noqa: E402

from skinkit.core import point_cache  # noqa: E402


def blender_subdivided(obj, cage, levels):
    """Blender's Subdivision Surface of a copy of obj's topology at cage."""
    mesh = obj.data.copy()
    other = bpy.data.objects.new("BlenderSubsurf", mesh)
    bpy.context.scene.collection.objects.link(other)
    mesh.vertices.foreach_set("co", cage.astype(np.float32).reshape(-1))
    mod = other.modifiers.new("Subsurf", 'SUBSURF')
    mod.levels = levels
    mod.render_levels = levels
    mod.use_limit_surface = False
    mod.boundary_smooth = 'ALL'
    out = harness.evaluated_positions(other)
    bpy.data.objects.remove(other)
    return out


def matched_error(a, b, diag):
    """Largest distance between matched points of a and b, as a fraction of
    diag, where the match must be one to one (vertex orders differ between
    OpenSubdiv's levels and Blender's mesh): sorted coordinates, or else each
    point of a to its nearest point of b, which must then use every point of
    b exactly once (a collapsed or missing vertex fails)."""
    assert a.shape == b.shape, (a.shape, b.shape)
    order_a = np.lexsort(np.round(a / (1e-6 * diag)).T[::-1])
    order_b = np.lexsort(np.round(b / (1e-6 * diag)).T[::-1])
    exact = np.linalg.norm(a[order_a] - b[order_b], axis=1).max()
    if exact / diag < 1e-4:
        return exact / diag
    # Rounding may order near-ties differently: nearest neighbour, in blocks.
    worst, nearest = 0.0, np.empty(len(a), dtype=np.int64)
    for start in range(0, len(a), 512):
        d = np.linalg.norm(a[start:start + 512, None] - b[None], axis=2)
        nearest[start:start + 512] = d.argmin(1)
        worst = max(worst, d.min(1).max())
    used = np.bincount(nearest, minlength=len(b))
    assert (used == 1).all(), "not one to one: %d points of b matched twice or more, %d never" % (
        int((used > 1).sum()), int((used == 0).sum()))
    return worst / diag


def test_subdivided_bake_equals_blenders_subdivision_surface_with_creases():
    harness.open_fixture("02_twist_forearm")
    obj = bpy.data.objects["Forearm"]
    # A few creased edges too (their rule is Blender's: OpenSubdiv sharpness 10 x crease).
    from skinkit.blender import compat
    n = len(obj.data.edges)
    creases = np.zeros(n, dtype=np.float32)
    creases[::17] = 0.6
    if hasattr(obj.data.edges[0], "crease") and bpy.app.version < (4, 0, 0):
        obj.data.edges.foreach_set("crease", creases)
    else:
        attr = obj.data.attributes.new("crease_edge", 'FLOAT', 'EDGE')
        attr.data.foreach_set("value", creases)
    assert len(compat.edge_creases(obj.data)[0]) == len(creases[::17])
    harness.bind(obj)
    obj.skinkit.method = 'DQS'
    frames = [1, 12, 24]
    cages = {}
    for f in frames:
        bpy.context.scene.frame_set(f)
        cages[f] = harness.evaluated_positions(obj)
    levels = 2
    folder = tempfile.mkdtemp()
    path = os.path.join(folder, "forearm.pc2")
    harness.select_only(obj)
    assert bpy.ops.skinkit.bake(filepath=path, frame_start=1, frame_end=24,
                                subdivision_levels=levels) == {'FINISHED'}
    data, _ = point_cache.read_pc2(path)
    diag = harness.bbox_diagonal(harness.rest_positions(obj))
    for f in frames:
        theirs = blender_subdivided(obj, cages[f], levels)
        err = matched_error(data[f - 1].astype(np.float64), theirs, diag)
        print("frame %d: subdivided bake vs Blender's Subdivision Surface: %.2e of the diagonal"
              % (f, err))
        assert err < 1e-4, (f, err)
    # The added mesh plays the cache.
    sub = bpy.data.objects[obj.name + " (Subdivided)"]
    bpy.context.scene.frame_set(12)
    np.testing.assert_allclose(harness.evaluated_positions(sub), data[11], atol=1e-5)


harness.run(globals())
