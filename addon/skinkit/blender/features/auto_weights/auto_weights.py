# SPDX-License-Identifier: GPL-3.0-or-later
"""skinkit.auto_weights: robust automatic weights written as ordinary vertex
groups, for the deform bones of the mesh's armature (from its Armature
modifier, its armature parent, or a selected armature, as Ctrl+P > With
Automatic Weights finds it)."""

import time

import numpy as np

from .... import core
from ....core.mirror import mirror_name, mirror_partners
from ... import compat
from ...data.mesh import polygon_corners, rest_positions
from ...data.weights import dense_weights
from ...deformer import live
from ...errors import UserError

# Units the weights are written in: exact in float32, and each vertex's
# weights sum to exactly one (largest-remainder rounding). Blender's
# vertex-group API takes one weight per call (VertexGroup.add, ~4 us a call,
# ~0.4 us a new vertex, ~0.07 us an 'ADD' to a vertex already there), so one
# call per distinct weight is one call per weighted vertex at 60k vertices.
# Instead a weight of u < _QUANTUM units is written as its two base-128
# digits: a 'REPLACE' of the high digit, then an 'ADD' of the low one, each
# call for every vertex of the bone with that digit: at most 2 x 127 calls a
# bone. Both parts are multiples of 2^-14 below 1 (at most 14 significant
# bits), so their float32 sum is exact: the group holds exactly u / _QUANTUM.
_BITS = 14
_DIGIT = 7
_QUANTUM = 1 << _BITS


def find_armature(obj, context):
    """The armature to weight obj for, or raises UserError."""
    for mod in obj.modifiers:
        if mod.type == 'ARMATURE' and mod.object is not None:
            return mod.object
    if obj.parent is not None and obj.parent.type == 'ARMATURE':
        return obj.parent
    selected = [o for o in getattr(context, "selected_objects", []) if o.type == 'ARMATURE']
    if len(selected) == 1:
        return selected[0]
    raise UserError("No armature for '%s': give it an Armature modifier or an armature parent, "
                    "or select one armature with it" % obj.name)


def bone_segments(obj, arm, only_selected=False):
    """(names, heads (B,3), tails (B,3)) of the deform bones in obj's space."""
    # In float64, and exactly the identity when the armature and the mesh
    # share their transform (the usual rig): a rounded product would perturb
    # the bones and could flip grazing visibility rays, making the weights
    # depend on the object scale.
    m_obj = np.array(obj.matrix_world, dtype=np.float64)
    m_arm = np.array(arm.matrix_world, dtype=np.float64)
    to_mesh = np.eye(4) if np.array_equal(m_obj, m_arm) else np.linalg.pinv(m_obj) @ m_arm
    names, heads, tails = [], [], []
    for bone in arm.data.bones:
        if not bone.use_deform or (only_selected and not compat.bone_selected(arm, bone)):
            continue
        names.append(bone.name)
        heads.append(tuple(bone.head_local))
        tails.append(tuple(bone.tail_local))
    if not names:
        raise UserError("Armature '%s' has no %sdeform bones" % (
            arm.name, "selected " if only_selected else ""))
    h = np.array(heads, dtype=np.float64) @ to_mesh[:3, :3].T + to_mesh[:3, 3]
    t = np.array(tails, dtype=np.float64) @ to_mesh[:3, :3].T + to_mesh[:3, 3]
    return names, h, t


def deform_parents(arm, names):
    """(B,) int32: each named bone's nearest ancestor among names, -1 if none
    (the hierarchy the pruning to max_influences follows)."""
    index = {n: i for i, n in enumerate(names)}
    parents = np.full(len(names), -1, dtype=np.int32)
    for i, name in enumerate(names):
        up = arm.data.bones[name].parent
        while up is not None and up.name not in index:
            up = up.parent
        if up is not None:
            parents[i] = index[up.name]
    return parents


def _mirror(dense, positions, names):
    """X-mirror: each vertex averages its weights with its mirror vertex's
    (bones swapped left/right). Vertices without a mirror keep theirs."""
    partner = mirror_partners(positions)
    column = {n: i for i, n in enumerate(names)}
    swap = np.array([column.get(mirror_name(n), i) for i, n in enumerate(names)])
    has = partner >= 0
    out = dense.copy()
    out[has] = 0.5 * (dense[has] + dense[partner[has]][:, swap])
    return out, int(has.sum())


def quantize(weights, totals=None):
    """(V,K) weights -> integer units of 1/_QUANTUM summing exactly to
    round(totals * _QUANTUM) per vertex (totals (V,), default one; largest
    remainder)."""
    totals = np.ones(len(weights)) if totals is None else np.asarray(totals, dtype=np.float64)
    scaled = weights.astype(np.float64) * (totals * _QUANTUM)[:, None]
    units = np.floor(scaled).astype(np.int64)
    target = np.round(totals * _QUANTUM).astype(np.int64)
    missing = target - units.sum(1)
    remainder = scaled - units
    order = np.argsort(-remainder, axis=1, kind="stable")
    for j in range(weights.shape[1]):
        add = missing > j
        rows = np.flatnonzero(add)
        units[rows, order[rows, j]] += 1
    return units


def fan_triangles(mesh):
    """(T,3) int32 vertex indices: each polygon as a fan from its first corner.
    For the heat solve only (a cotangent Laplacian does not need Blender's
    beauty triangulation): 10x faster than calc_loop_triangles at 60k."""
    start, total, corners = polygon_corners(mesh)
    count = len(start)
    if count and total[0] >= 3 and (total == total[0]).all() \
            and (start == np.arange(count, dtype=np.int64) * total[0]).all():
        # Every polygon of one size (an imported character's triangles, a
        # subdivided mesh's quads): the fans as one strided copy.
        m = int(total[0])
        c = corners.reshape(count, m)
        j = np.arange(1, m - 1)
        return np.stack([np.repeat(c[:, :1], m - 2, 1), c[:, j], c[:, j + 1]],
                        axis=2).reshape(-1, 3)
    start, total = start.astype(np.int64), total.astype(np.int64)
    per = np.maximum(total - 2, 0)
    poly = np.repeat(np.arange(count), per)
    # i = 1 .. total-2 within each polygon
    i = np.arange(len(poly)) - np.repeat(np.cumsum(per) - per, per) + 1
    first = start[poly]
    return np.stack([corners[first], corners[first + i], corners[first + i + 1]], axis=1)


def write_groups(obj, names, indices, weights, keep_locked=True, totals=None):
    """Replaces the vertex groups of `names` with the weights (each vertex's
    summing to totals, default one); locked groups stay as they are when
    keep_locked. Returns the names skipped."""
    units = quantize(weights, totals)
    skipped = []
    count = len(obj.data.vertices)
    everyone = list(range(count))
    # Every (vertex, slot) with units, in row-major order, then for each
    # digit sorted stably by (bone, digit): one sort a digit for all bones,
    # the same calls, in the same order, as bone by bone.
    rows, slots = np.nonzero(units > 0)
    # uint16 keys while they fit (up to 255 bones): numpy sorts them stably by radix.
    key_type = np.uint16 if len(names) < 256 else np.int64
    bones = indices[rows, slots].astype(key_type)
    values = units[rows, slots].astype(key_type)
    passes = []
    for digits, shift, mode in ((values >> _DIGIT, _DIGIT, 'REPLACE'),
                                (values & ((1 << _DIGIT) - 1), 0, 'ADD')):
        key = bones * key_type(1 << (_BITS - _DIGIT + 1)) + digits
        order = np.argsort(key, kind="stable")
        sorted_key = key[order]
        cuts = np.r_[0, np.flatnonzero(np.diff(sorted_key)) + 1, len(order)]
        passes.append((rows[order].tolist(), sorted_key[cuts[:-1]].tolist(), cuts.tolist(),
                       shift, mode))
    # For each pass and bone, the range of its runs.
    per_bone = []
    for sorted_rows, run_keys, cuts, shift, mode in passes:
        run_bone = np.asarray(run_keys, dtype=np.int64) >> (_BITS - _DIGIT + 1)
        per_bone.append(np.searchsorted(run_bone, np.arange(len(names) + 1)).tolist())
    mask = (1 << (_BITS - _DIGIT + 1)) - 1
    for b, name in enumerate(names):
        group = obj.vertex_groups.get(name)
        if group is not None and group.lock_weight and keep_locked:
            skipped.append(name)
            continue
        if group is None:
            group = obj.vertex_groups.new(name=name)
        else:
            group.remove(everyone)
        # high is 128 for a weight of one; a vertex with high == 0 gets its
        # first entry from the low digit's 'ADD' (which adds a missing vertex).
        for (sorted_rows, run_keys, cuts, shift, mode), runs in zip(passes, per_bone):
            for j in range(runs[b], runs[b + 1]):
                digit = run_keys[j] & mask
                if digit:
                    group.add(sorted_rows[cuts[j]:cuts[j + 1]], float(digit << shift) / _QUANTUM,
                              mode)
    return skipped


def run(obj, context, max_influences=4, smoothing=0, only_selected=False, keep_locked=True,
        mirror_x=False):
    """Computes and writes the weights; returns a report dict."""
    if obj.type != 'MESH':
        raise UserError("'%s' is not a mesh" % obj.name)
    mesh = obj.data
    if len(mesh.vertices) == 0:
        raise UserError("'%s' has no vertices" % obj.name)
    if obj.library is not None or getattr(mesh, "library", None) is not None:
        raise UserError("'%s' is linked from a library: make it local first" % obj.name)
    arm = find_armature(obj, context)
    names, heads, tails = bone_segments(obj, arm, only_selected)
    # Locked groups keep their weights: the others share what they leave.
    locked = [n for n in names if keep_locked and n in obj.vertex_groups
              and obj.vertex_groups[n].lock_weight]
    keep = [i for i, n in enumerate(names) if n not in locked]
    if not keep:
        raise UserError("Every deform bone's vertex group of '%s' is locked" % obj.name)
    locked_total = None
    if locked:
        dense = dense_weights(obj, locked)
        locked_total = np.clip(sum(dense[n] for n in locked), 0.0, 1.0)
        names, heads, tails = [names[i] for i in keep], heads[keep], tails[keep]
    positions = rest_positions(mesh)
    tris = fan_triangles(mesh)
    lengths = np.linalg.norm(tails - heads, axis=1)
    if np.any(lengths <= 0):
        raise UserError("Bone '%s' has zero length" % names[int(np.argmin(lengths))])
    start = time.perf_counter()
    wm = getattr(context, "window_manager", None)
    if wm is not None and wm.windows:
        wm.progress_begin(0, 1)
    try:
        k = max(1, min(int(max_influences), len(names)))
        parents = deform_parents(arm, names)
        indices, weights, report = core.auto_weights(positions, tris, heads, tails,
                                                     max_influences=k, smoothing=smoothing,
                                                     bone_parents=parents)
    except ValueError as e:
        raise UserError("Automatic weights for '%s' failed: %s" % (obj.name, e)) from None
    finally:
        if wm is not None and wm.windows:
            wm.progress_end()
    mirrored = 0
    if mirror_x:
        dense = np.zeros((len(positions), len(names)))
        # Summed, not assigned: a vertex's unused slots repeat its heaviest
        # bone with weight 0 (assigned, they would erase that weight).
        np.add.at(dense, (np.arange(len(positions))[:, None], indices), weights)
        dense, mirrored = _mirror(dense, positions, names)
        # Back to k a vertex by the solver's rule (the hierarchy's).
        indices, weights = core.prune_weights(dense, k, positions, heads, parents)
    skipped = write_groups(obj, names, indices, weights, keep_locked,
                           None if locked_total is None else 1.0 - locked_total) + locked
    if not any(m.type == 'ARMATURE' and m.object == arm for m in obj.modifiers):
        mod = obj.modifiers.new("Armature", 'ARMATURE')
        mod.object = arm
    report.update(seconds=time.perf_counter() - start, bones=len(names), vertices=len(positions),
                  skipped_locked=skipped, mirrored=mirrored, armature=arm.name)
    if obj.skinkit.bound:  # the live deformer reads the new weights
        live.forget(obj)
        live.request_update(obj)
    return report


def describe(obj, report):
    parts = ["Weighted %d vertices of '%s' with %d bones of '%s' in %.2f s"
             % (report["vertices"], obj.name, report["bones"], report["armature"],
                report["seconds"])]
    if report["welded_vertices"]:
        parts.append("%d duplicate vertices welded" % report["welded_vertices"])
    if report["dropped_triangles"]:
        parts.append("%d degenerate triangles skipped" % report["dropped_triangles"])
    if report["hidden_components"]:
        parts.append("%d pieces that no bone reaches (%d vertices) took the weights of the "
                     "surface around them" % (report["hidden_components"],
                                              report["copied_vertices"]))
    if report["visibility_ignored"]:
        parts.append("no vertex sees a bone, so visibility was ignored")
    if report["skipped_locked"]:
        parts.append("locked groups kept: %s" % ", ".join(report["skipped_locked"]))
    if report["mirrored"]:
        parts.append("%d vertices mirrored" % report["mirrored"])
    return "; ".join(parts)
