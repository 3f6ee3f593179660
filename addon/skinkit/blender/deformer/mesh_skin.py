# SPDX-License-Identifier: GPL-3.0-or-later
"""MeshSkin: one mesh's native skin and everything that feeds it per frame,
shared by the live deformer (live.py) and the bake.

Built once (bind time: rest shape, vertex-group weights, bone slots, shape
key deltas); per frame it gathers the pose from the evaluated armature and
the mesh-to-armature transform (FrameInputs), and deforms.
"""

import collections
import hashlib

import numpy as np

from ... import core, native
from .. import compat
from ..data import correctives, shape_keys
from ..data.bone_slots import BoneSlots
from ..data.geometry import MeshGeometry
from ..data.mesh import object_to_armature
from ..data.shape_keys import ShapeKeyRest
from ..errors import UserError

# Attribute of the carrier's mesh caching the COR centers (rest object
# space), saved with the .blend; Object.skinkit.cor_key says which inputs
# they were computed from.
CENTERS_ATTRIBUTE = "skinkit_cor_center"


_LAST = object()  # frame_rest(): the correctives of the last frame_inputs()


class FrameInputs(collections.namedtuple(
        "FrameInputs", "pose object_to_armature shape_state corrective_weights correctives")):
    """Everything one frame's deformation depends on: pose, (S,4,4) float64
    skinning pose per bone slot in armature space; object_to_armature, (4,4)
    float64 from the mesh's object space to the armature's; shape_state, the
    shape keys' (values, relative keys) or None; corrective_weights, (C,) or
    None, with the Correctives they belong to. Self-contained, so a worker
    thread can deform a frame while the main thread evaluates the next."""


def dqs_scale_mode(settings):
    """'two_phase' or 'pivot' for Object.skinkit: AUTO follows this
    Blender's own Preserve Volume (pivot from 4.0)."""
    mode = settings.dqs_scale
    if mode == 'AUTO':
        return compat.preserve_volume_scale_mode()
    return {'TWO_PHASE': "two_phase", 'PIVOT': "pivot"}[mode]


class MeshSkin:
    """obj deformed by the bones bone_names of arm_obj. Raises UserError.
    fast_read: read weights through Geometry Nodes (operators and bakes only,
    not inside depsgraph handlers; see weights.py). geometry: what SkinKit's
    modifier receives (data/geometry.py; default: the mesh itself). cache: a
    mesh SkinKit owns (the carrier's) where COR centers are kept between
    sessions, or None."""

    def __init__(self, obj, arm_obj, bone_names, max_influences, depsgraph, fast_read=False,
                 smooth_pruning=False, geometry=None, cache=None):
        self.obj = obj
        self.geometry = geometry or MeshGeometry(obj)
        self.cache = cache
        self.armature = arm_obj
        self.bone_names = list(bone_names)
        self.max_influences = max_influences
        self.smooth_pruning = smooth_pruning
        self.blend_group = None      # the group the blend factors were read from
        self.blend_factors = None    # (V,) float32
        self.centers = None          # (V,3) float32
        self.center_fallbacks = 0
        self.correctives = None      # correctives.Correctives, refreshed per frame
        self.corrective_weights = None
        self.rest = self.geometry.rest()
        self.influences = self.geometry.influences(self.bone_names, by_nodes=fast_read)
        self.slots = BoneSlots(arm_obj, self.bone_names)
        # Vertices whose B-Bone split depends on where they are.
        offsets, bones = self.influences.offsets, self.influences.bones
        vertex = np.repeat(np.arange(len(offsets) - 1), np.diff(offsets))
        on_bbone = np.asarray(self.slots.segments, dtype=np.int64)[bones] > 0 if len(bones) else []
        self.bbone_vertices = np.unique(vertex[on_bbone]) if len(bones) else np.empty(0, np.int64)
        self.shape = None
        self.shape_signature = ()  # never a real signature: read on the first frame
        self._refresh_shape_keys()
        self.skin = None
        self._lookup_pose_bones()
        arm_eval = arm_obj.evaluated_get(depsgraph)
        obj_eval = obj.evaluated_get(depsgraph)
        rest = self.shape.rest(self.shape.state(obj, depsgraph)) if self.shape else self.rest
        self._bind(arm_eval, object_to_armature(obj_eval, arm_eval), rest)

    @property
    def num_vertices(self):
        return len(self.rest)

    def _refresh_shape_keys(self):
        """Re-reads the shape keys if keys were added, removed or re-related."""
        if self.geometry.prestack:
            return  # refused at bind: the modifiers before would see them first
        sig = shape_keys.signature(self.obj)
        if sig != self.shape_signature:
            shape = ShapeKeyRest(self.obj)
            self.shape = shape if shape.present and shape.supported else None
            self.shape_signature = sig

    def _bind(self, arm_eval, to_armature, positions):
        """(Re)creates the native skin. B-Bone splits depend on where the
        undeformed positions ((V,3), object space) lie in armature space."""
        positions_armature = positions @ to_armature[:3, :3].T + to_armature[:3, 3]
        offsets, bones, weights = self.slots.split_influences(
            self.armature, self.influences, positions_armature)
        try:
            skin = core.Skin(self.rest, self.slots.bind_matrices(arm_eval), offsets, bones,
                             weights, max_influences=self.max_influences,
                             smooth_pruning=self.smooth_pruning)
            # Per-vertex data survives a re-split of B-Bones (the centers keep
            # the split they were computed with).
            if self.blend_factors is not None:
                skin.set_blend_factors(self.blend_factors)
            if self.centers is not None:
                skin.set_centers(self.centers)
        except (ValueError, MemoryError, native.SkinKitError) as e:
            raise UserError("Cannot bind '%s': %s" % (self.obj.name, e)) from None
        self.close()
        self.skin = skin
        self.split_object_to_armature = to_armature
        self.split_positions = positions[self.bbone_vertices].copy()

    def _lookup_pose_bones(self):
        """Indices of the bound bones in the armature's pose bones."""
        pose_bones = self.armature.pose.bones
        index = {pb.name: i for i, pb in enumerate(pose_bones)}
        missing = [n for n in self.bone_names if n not in index]
        if missing:
            raise UserError("Bone '%s' is missing from armature '%s' (renamed or deleted). Press "
                            "Rebind to bind the current bones, or undo."
                            % (missing[0], self.armature.name))
        self.pose_index = np.array([index[n] for n in self.bone_names], dtype=np.intp)
        self.pose_buffer = np.empty(len(pose_bones) * 16, dtype=np.float32)

    def check_bones(self):
        """Raises UserError if a bound bone was renamed or deleted since binding
        (looked up again if only the order changed). B Python lookups."""
        pose_bones = self.armature.pose.bones
        if len(pose_bones) * 16 == len(self.pose_buffer) and all(
                pose_bones[int(i)].name == n for i, n in zip(self.pose_index, self.bone_names)):
            return
        self._lookup_pose_bones()

    def frame_inputs(self, depsgraph, solved=None):
        """This frame's FrameInputs. solved: {bone name: pose matrix} that
        replace the evaluated ones (IK just wrote them)."""
        arm_eval = self.armature.evaluated_get(depsgraph)
        arm_eval.pose.bones.foreach_get("matrix", self.pose_buffer)
        # foreach_get yields column-major matrices: transpose to row-major.
        bone_pose = self.pose_buffer.reshape(-1, 4, 4).transpose(0, 2, 1)[self.pose_index]
        if solved:
            bone_pose = bone_pose.copy()
            for slot, name in enumerate(self.bone_names):
                if name in solved:
                    bone_pose[slot] = np.array(solved[name], dtype=np.float32)
        pose = self.slots.pose_matrices(arm_eval, bone_pose.astype(np.float64))
        to_armature = object_to_armature(self.obj.evaluated_get(depsgraph), arm_eval)
        self._refresh_shape_keys()
        shape_state = self.shape.state(self.obj, depsgraph) if self.shape is not None else None
        self.correctives = correctives.current(self.obj, self.correctives)
        self.corrective_weights = (None if self.correctives is None or self.correctives.empty
                                   else self.correctives.weights(arm_eval.pose.bones))
        if self.slots.has_bbones:
            # The split follows the mesh: its place relative to the armature, and
            # its shape keys where they move B-Bone vertices.
            positions = self.shape.rest(shape_state) if shape_state is not None else self.rest
            if not (np.allclose(to_armature, self.split_object_to_armature, rtol=0.0, atol=1e-7)
                    and np.array_equal(positions[self.bbone_vertices], self.split_positions)):
                self._bind(arm_eval, to_armature, positions)
        return FrameInputs(pose, to_armature, shape_state, self.corrective_weights,
                           self.correctives)

    def prepare(self, method, blend_group=""):
        """Makes sure the per-vertex data of method is in the skin: BLEND's
        factors from blend_group (0.5 everywhere without one), COR's centers
        (from the mesh's cache attribute when its key matches, otherwise
        computed and cached there)."""
        if method == "BLEND" and (self.blend_factors is None or self.blend_group != blend_group):
            if blend_group:
                if blend_group not in self.obj.vertex_groups:
                    raise UserError("Vertex group '%s' for the LBS/DQS blend is missing from '%s'; "
                                    "pick another in the SkinKit panel" % (blend_group,
                                                                            self.obj.name))
                factors = self.geometry.dense([blend_group])[blend_group]
            else:
                factors = np.full(self.num_vertices, 0.5, dtype=np.float32)
            self.skin.set_blend_factors(factors)
            self.blend_factors, self.blend_group = factors, blend_group
        if method == "COR" and self.centers is None:
            self._load_or_compute_centers()

    def centers_key(self):
        """Hash of everything the COR centers depend on: rest shape, weights,
        bone slots, pruning, topology."""
        h = hashlib.blake2b(digest_size=16)
        for a in (self.rest, *self.influences, self.geometry.triangles(),
                  np.asarray(self.slots.segments, dtype=np.int32)):
            h.update(np.ascontiguousarray(a).tobytes())
        h.update(repr((self.max_influences, self.smooth_pruning)).encode())
        return h.hexdigest()

    def _load_or_compute_centers(self):
        mesh = self.cache
        key = self.centers_key()
        attr = mesh.attributes.get(CENTERS_ATTRIBUTE) if mesh is not None else None
        s = self.obj.skinkit
        if (attr is not None and s.cor_key == key and attr.data_type == 'FLOAT_VECTOR'
                and attr.domain == 'POINT' and len(attr.data) == self.num_vertices):
            centers = np.empty(self.num_vertices * 3, dtype=np.float32)
            attr.data.foreach_get("vector", centers)
            centers = centers.reshape(-1, 3)
            self.skin.set_centers(centers)
            self.center_fallbacks = s.cor_fallbacks
        else:
            centers, self.center_fallbacks = self.skin.compute_centers(self.geometry.triangles())
            if mesh is not None and len(mesh.vertices) == self.num_vertices:
                attr = compat.float_vector_attribute(mesh, CENTERS_ATTRIBUTE)
                attr.data.foreach_set("vector", centers.reshape(-1))
                s.cor_key = key
                s.cor_fallbacks = self.center_fallbacks
        self.centers = centers

    def deform(self, method, inputs, out, dqs_scale="two_phase"):
        """Deforms into out ((V,3) float32) from frame_inputs(); prepare()
        must have run for BLEND and COR."""
        to_armature = inputs.object_to_armature
        try:
            from_armature = np.linalg.inv(to_armature)
        except np.linalg.LinAlgError:
            raise UserError("'%s' or its armature has a zero scale" % self.obj.name) from None
        rest = self.frame_rest(inputs.shape_state, weights=inputs.corrective_weights,
                               evaluated=inputs.correctives)
        self.skin.deform(method, inputs.pose, to_armature, from_armature, out=out,
                         rest_positions=rest, dqs_scale=dqs_scale)
        return out

    def frame_rest(self, shape_state, without=(), weights=_LAST, evaluated=None):
        """This frame's undeformed shape: the rest positions after shape keys
        and correctives (leaving out the correctives named in `without`), or
        None when that is the bound rest shape. weights, evaluated: that
        frame's corrective weights (None: no correctives) and the Correctives
        they belong to (default: the last frame_inputs')."""
        rest = self.shape.rest(shape_state) if shape_state is not None else None
        if weights is _LAST:
            weights, evaluated = self.corrective_weights, self.correctives
        w = weights
        if w is not None and evaluated is not None:
            if without:
                w = np.array([0.0 if n in without else x for n, x in zip(evaluated.names, w)])
            rest = evaluated.apply(self.rest if rest is None else rest, w)
        return rest

    def vertex_matrices(self, method, inputs, dqs_scale="two_phase"):
        """(V,3,4): each vertex's skinning map at the pose of inputs."""
        to_armature = inputs.object_to_armature
        return self.skin.vertex_matrices(method, inputs.pose, to_armature,
                                         np.linalg.inv(to_armature),
                                         dqs_scale=dqs_scale)

    def close(self):
        if self.skin is not None:
            self.skin.close()
            self.skin = None
