# SPDX-License-Identifier: GPL-3.0-or-later
"""Batch deformation over a frame range without the modifier stack.

One frame loop (frame_loop) gives every frame's inputs for each mesh, from
one of two places:

- straight from the armature's action (direct_poses), when SkinKit can prove
  that this equals Blender's own evaluation: an FK rig whose pose is only its
  F-curves, composed with Blender's parent rule (skinkit.core.pose), and a mesh
  that does not move relative to its armature. No scene evaluation at all;
- otherwise Blender evaluates the frame (frame_set) with the mesh's
  modifiers muted, so only transforms and armatures are computed, and the
  evaluated bone matrices are read.

The skin is the live deformer's own (a bound mesh's weights are not read
again); an unbound mesh is read from its Armature modifier as skinkit.bind
would, changing nothing. Files are written by a second thread, under a
temporary name until complete.
"""

import contextlib
import os
import queue
import re
import sys
import threading
import time
import weakref

import bpy
import numpy as np

from ....core import point_cache
from ....core import pose as core_pose
from ....core.subdivision import Subdivider
from ... import compat
from ...data.mesh import object_to_armature, polygon_corners, rest_positions
from ...data.updates import live_updates_held
from ...deformer import binding, live
from ...deformer.mesh_skin import FrameInputs, dqs_scale_mode
from ...errors import UserError

_owned = weakref.WeakSet()  # the MeshSkins bake_source built (the others are the live deformer's)


def bake_source(obj):
    """The MeshSkin to bake obj: the live deformer's own if obj is bound
    (its weights are not read again), otherwise a new one from its Armature
    modifier as skinkit.bind would take it, changing nothing. Hand it back
    with release()."""
    if obj.skinkit.bound:
        return live.live_skin(obj)
    src = binding.plan(obj).skin
    _owned.add(src)
    return src


def release(src):
    """Frees a bake_source() the bake built; leaves the live deformer's alone."""
    if src in _owned:
        _owned.discard(src)
        src.close()


@contextlib.contextmanager
def modifiers_muted(objects):
    """Turns off the viewport modifiers of objects (and SkinKit's live updates)
    so that frame_set evaluates transforms and armatures but no deformation;
    restores everything afterwards. (Hiding the objects instead would leave
    their matrix_world stale when a parent moves.)"""
    saved = [(m, m.show_viewport) for o in objects for m in o.modifiers]
    with live_updates_held():
        try:
            for m, _ in saved:
                m.show_viewport = False
            yield
        finally:
            for m, shown in saved:
                if m.show_viewport != shown:
                    m.show_viewport = shown


def frame_loop(sources, frames, poses, start=0, stop=None):
    """The bake's one frame loop: yields (index, frame, [FrameInputs per
    source]) for frames[start:stop]. poses: per source, direct_poses() (or
    None: Blender evaluates the frame). Blender is asked to evaluate only
    when some source needs it, with the meshes' modifiers muted inside the
    loop only (a modal bake hands control back between calls)."""
    stop = len(frames) if stop is None else stop
    evaluate = any(p is None for p in poses)
    scene = bpy.context.scene
    muted = modifiers_muted([src.obj for src in sources]) if evaluate else contextlib.nullcontext()
    with muted:
        depsgraph = None
        for i in range(start, stop):
            if evaluate:
                scene.frame_set(frames[i])
                depsgraph = bpy.context.evaluated_depsgraph_get()
            yield i, frames[i], [
                src.frame_inputs(depsgraph) if p is None else
                FrameInputs(p.pose[i], p.object_to_armature, None, None, None)
                for src, p in zip(sources, poses)]


def deform_frames(sources, frames, methods, direct=True):
    """Yields (frame, {(object name, method): (V,3) float32 positions}) for each
    frame. The arrays are reused between frames: copy what must outlive the
    iteration. direct: from the actions where direct_poses() allows."""
    outputs = {(src.obj.name, m): np.empty((src.num_vertices, 3), dtype=np.float32)
               for src in sources for m in methods}
    for src in sources:
        for m in methods:
            src.prepare(m, src.obj.skinkit.blend_group)
    poses = [direct_poses(src, frames) if direct else None for src in sources]
    modes = [dqs_scale_mode(src.obj.skinkit) for src in sources]
    with contextlib.closing(frame_loop(sources, frames, poses)) as loop:
        for _, frame, inputs in loop:
            for src, mode, x in zip(sources, modes, inputs):
                for m in methods:
                    src.deform(m, x, outputs[(src.obj.name, m)], dqs_scale=mode)
            yield frame, outputs


def evaluation_time(scene, frame):
    """The time Blender evaluates animation at on scene frame `frame`: the
    frame, stretched by Time Remapping (frame_map_old / frame_map_new)."""
    return frame * scene.render.frame_map_old / scene.render.frame_map_new


def play_cache(obj, filepath, fmt, first_frame, scene=None):
    """Makes obj play a SkinKit point cache (PC2 or MDD) through a Mesh Cache
    modifier at the frames it was baked on: the cache's first sample on scene
    frame first_frame (Mesh Cache's Frame Start; its default 0 plays a bake
    of 1-N one frame late), one sample per frame (Time Mode Frame, Play Mode
    Scene, Frame Scale undoing the scene's Time Remapping, which Mesh Cache
    applies to the scene frame). Returns the modifier."""
    scene = scene or bpy.context.scene
    cache = obj.modifiers.new("SkinKit Cache", 'MESH_CACHE')
    cache.cache_format = fmt.upper()
    cache.filepath = filepath
    cache.play_mode = 'SCENE'
    cache.time_mode = 'FRAME'
    cache.frame_start = first_frame
    cache.frame_scale = scene.render.frame_map_new / scene.render.frame_map_old
    cache.interpolation = 'LINEAR'
    cache.deform_mode = 'OVERWRITE'
    cache.forward_axis, cache.up_axis = 'POS_Y', 'POS_Z'
    return cache


def export_alembic(objects, filepath, frame_start, frame_end):
    """Exports objects over the frame range through Blender's Alembic exporter,
    which evaluates each frame with SkinKit's live deformer in the stack.
    Raises UserError when this Blender has no Alembic support."""
    if not compat.has_alembic():
        raise UserError("This Blender (%s) is built without Alembic; bake to PC2 instead"
                        % bpy.app.version_string)
    view_layer = bpy.context.view_layer
    saved_active = view_layer.objects.active
    saved_selection = [o for o in view_layer.objects if o.select_get()]
    try:
        for o in view_layer.objects:
            o.select_set(o in objects)
        if objects:
            view_layer.objects.active = objects[0]
        result = bpy.ops.wm.alembic_export(filepath=filepath, start=frame_start, end=frame_end,
                                           selected=True, as_background_job=False)
    finally:
        for o in view_layer.objects:
            o.select_set(o in saved_selection)
        view_layer.objects.active = saved_active
    if result != {'FINISHED'}:
        raise UserError("Alembic export to '%s' failed" % filepath)


class Progress:
    """Reports bake progress: Blender's progress indicator with a window, a
    terminal line with frames/s and ETA in background mode."""

    def __init__(self, total, label="SkinKit bake"):
        self.total, self.label = total, label
        self.start = time.perf_counter()
        self._last = 0.0
        self._time = time.perf_counter
        self._out = sys.stdout
        wm = getattr(bpy.context, "window_manager", None)
        self.wm = wm if wm is not None and wm.windows and not bpy.app.background else None
        if self.wm is not None:
            self.wm.progress_begin(0, total)

    def __call__(self, done):
        now = self._time()
        if self.wm is not None:
            self.wm.progress_update(done)
            return
        if done < self.total and now - self._last < 0.5:
            return
        self._last = now
        elapsed = now - self.start
        rate = done / elapsed if elapsed > 0 else 0.0
        eta = (self.total - done) / rate if rate > 0 else 0.0
        self._out.write("\r%s: frame %d/%d, %.1f frames/s, ETA %.1f s   "
                        % (self.label, done, self.total, rate, eta))
        if done >= self.total:
            self._out.write("\n")
        self._out.flush()

    def end(self):
        if self.wm is not None:
            self.wm.progress_end()
        return self._time() - self.start


def subdivider(obj, levels, boundary="ALL"):
    """The OpenSubdiv refiner of obj's cage (its faces and edge creases)."""
    mesh = obj.data
    _, sizes, indices = polygon_corners(mesh)
    edges, weights = compat.edge_creases(mesh)
    try:
        return Subdivider(len(mesh.vertices), sizes, indices, levels, edges, weights, boundary)
    except (ValueError, RuntimeError) as e:
        raise UserError("Cannot subdivide '%s': %s" % (obj.name, e)) from None


class _Refining:
    """A cache writer that writes the subdivided positions of each frame."""

    def __init__(self, writer, sub):
        self.writer, self.sub = writer, sub
        self.buffer = np.empty((sub.num_vertices, 3), dtype=np.float32)

    def write(self, positions):
        self.writer.write(self.sub.apply(positions, self.buffer))

    def close(self):
        self.writer.close()


def subdivided_object(obj, sub, cache_path, fmt, frame_start):
    """A new object with the refined topology (at the refined rest shape)
    playing cache_path through a Mesh Cache modifier."""
    co = sub.apply(rest_positions(obj.data))
    quads = sub.faces()
    mesh = bpy.data.meshes.new(obj.name + " (Subdivided)")
    mesh.vertices.add(len(co))
    mesh.vertices.foreach_set("co", co.reshape(-1))
    mesh.loops.add(quads.size)
    mesh.loops.foreach_set("vertex_index", quads.reshape(-1))
    mesh.polygons.add(len(quads))
    mesh.polygons.foreach_set("loop_start", np.arange(0, quads.size, 4, dtype=np.int32))
    mesh.polygons.foreach_set("loop_total", np.full(len(quads), 4, dtype=np.int32))
    mesh.update(calc_edges=True)
    other = bpy.data.objects.new(mesh.name, mesh)
    for collection in obj.users_collection:
        collection.objects.link(other)
    other.matrix_world = obj.matrix_world.copy()
    play_cache(other, cache_path, fmt, frame_start)
    return other


def write_topology(obj, sub, cache_path, fmt, frame_start, path):
    """Writes a .blend at path holding one object with obj's refined
    topology that plays cache_path (given relative to path's folder) at the
    frames it was baked on; removes that object from this file again."""
    other = subdivided_object(obj, sub, cache_path, fmt, frame_start)
    try:
        cache = other.modifiers[-1]
        cache.filepath = "//" + os.path.relpath(os.path.abspath(cache_path),
                                                os.path.dirname(os.path.abspath(path)))
        temp = path + ".part%d" % os.getpid()
        try:
            bpy.data.libraries.write(temp, {other}, fake_user=True)
            os.replace(temp, path)
        finally:
            if os.path.exists(temp):
                os.remove(temp)
    finally:
        mesh = other.data
        bpy.data.objects.remove(other)
        bpy.data.meshes.remove(mesh)


class DirectPoses:
    """A mesh's per-frame inputs computed from its armature's action: pose,
    (F,S,4,4) pose matrices of the bone slots; object_to_armature, (4,4),
    the same on every frame."""

    __slots__ = ("pose", "object_to_armature")

    def __init__(self, pose, object_to_armature):
        self.pose, self.object_to_armature = pose, object_to_armature


_BONE_CHANNEL = re.compile(
    r'^pose\.bones\["((?:[^"\\]|\\.)+)"\]\.(location|rotation_quaternion|rotation_euler|'
    r'rotation_axis_angle|scale)$')
_OBJECT_CHANNELS = {"location", "rotation_quaternion", "rotation_euler", "rotation_axis_angle",
                    "scale", "delta_location", "delta_rotation_quaternion",
                    "delta_rotation_euler", "delta_scale"}


def _animation(id_block):
    """(F-curves, why not) of id_block: the F-curves of its active action, or
    None with the reason when drivers, NLA or a non-replacing action blend
    could change what they say."""
    anim = id_block.animation_data
    if anim is None:
        return [], None
    if len(anim.drivers):
        return None, "drivers"
    if len(anim.nla_tracks):
        return None, "NLA tracks"
    if getattr(anim, "action_influence", 1.0) != 1.0 or \
            getattr(anim, "action_blend_type", 'REPLACE') != 'REPLACE':
        return None, "action blending"
    curves = compat.action_fcurves(id_block)
    if curves is None:
        return None, "a layered action with several slots"
    return curves, None


def _live_curves(curves):
    return [fc for fc in curves if not (fc.mute or (fc.group is not None and fc.group.mute))]


def direct_reason(src):
    """Why src's poses cannot come straight from its armature's action (a
    short text), or None when they can. Whatever else could move the pose or
    the mesh relative to its armature sends the bake through Blender's own
    evaluation: B-Bones, shape keys, correctives, enabled IK chains,
    constraints, drivers, NLA, animated mesh or armature data, a mesh that
    moves relative to its armature, Inherit Scale modes other than Full with
    Inherit Rotation (core.pose says which it reproduces)."""
    arm, obj = src.armature, src.obj
    if src.slots.has_bbones:
        return "B-Bones"
    if src.shape is not None:
        return "shape keys"
    if len(obj.skinkit.correctives):
        return "correctives"
    # The mesh must stay put relative to its armature.
    if obj.constraints:
        return "constraints on the mesh object"
    for id_block in (obj, obj.data, arm.data):
        curves, why = _animation(id_block)
        if why is not None or _live_curves(curves):
            return why or "animation of %s" % id_block.name
    arm_curves, why = _animation(arm)
    if why is not None:
        return why + " on the armature"
    object_curves = [fc for fc in _live_curves(arm_curves) if not fc.data_path.startswith("pose.")]
    child = obj.parent == arm and obj.parent_type == 'OBJECT'
    if not child:  # both must stay where they are
        if obj.parent is not None or arm.parent is not None or arm.constraints or object_curves:
            return "a mesh not parented to its armature that may move relative to it"
    if any(fc.data_path not in _OBJECT_CHANNELS for fc in object_curves):
        return "animated armature properties"
    if arm.data.pose_position == 'REST':
        return None  # Blender shows the rest pose: no pose channel, constraint or IK counts
    if any(c.enabled for c in arm.skinkit.ik_chains):
        return "IK chains"
    for fc in _live_curves(arm_curves):
        if fc.data_path.startswith("pose.") and (_BONE_CHANNEL.match(fc.data_path) is None
                                                  or not fc.is_valid):
            return "animated bone properties other than location, rotation and scale"
    for pb in arm.pose.bones:
        if pb.constraints:
            return "bone constraints"
        b = pb.bone
        if b.parent is not None and not core_pose.supported(b.use_inherit_rotation, b.inherit_scale):
            return "Inherit Scale %s" % b.inherit_scale
    return None


def _bone_order(pose_bones):
    """Indices of pose_bones with every parent before its children."""
    index = {pb.name: i for i, pb in enumerate(pose_bones)}
    order, placed = [], set()

    def place(i):
        if i in placed:
            return
        parent = pose_bones[i].parent
        if parent is not None:
            place(index[parent.name])
        placed.add(i)
        order.append(i)
    for i in range(len(pose_bones)):
        place(i)
    return order


def _constant_object_to_armature(obj, arm):
    """The mesh-to-armature map, the same on every frame (direct_reason
    checked): this frame's, from the evaluated scene (which evaluates only
    what changed since the last evaluation, if anything)."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    return object_to_armature(obj.evaluated_get(depsgraph), arm.evaluated_get(depsgraph))


def direct_poses(src, frames):
    """src's DirectPoses over frames, from its armature's action with
    Blender's parent rule (no scene evaluation), or None when direct_reason()
    finds something else that could move the pose or the mesh."""
    if direct_reason(src) is not None:
        return None
    arm, obj = src.armature, src.obj
    scene = bpy.context.scene
    # The evaluated armature: its action and channels are exactly what Blender
    # evaluates (a script's edit that was not tagged for an update included).
    arm_eval = arm.evaluated_get(bpy.context.evaluated_depsgraph_get())
    pose_bones = arm_eval.pose.bones
    count = len(frames)
    slots = [pose_bones.find(name) for name in src.bone_names]
    if arm_eval.data.pose_position == 'REST':
        rests = np.stack([np.array(pose_bones[i].bone.matrix_local, dtype=np.float64)
                          for i in slots])
        pose = np.broadcast_to(rests, (count,) + rests.shape)
        return DirectPoses(pose, _constant_object_to_armature(obj, arm))
    times = [evaluation_time(scene, f) for f in frames]
    curves = {}
    for fc in _live_curves(compat.action_fcurves(arm_eval) or []):
        m = _BONE_CHANNEL.match(fc.data_path)
        if m is not None:
            name = m.group(1).replace('\\"', '"').replace("\\\\", "\\")
            curves[(name, m.group(2), fc.array_index)] = fc
    order = _bone_order(pose_bones)
    position = {i: k for k, i in enumerate(order)}
    bones, bases = [], np.empty((count, len(order), 4, 4))
    for k, i in enumerate(order):
        pb = pose_bones[i]

        def values(prop, size, current):
            out = np.empty((count, size))
            for c in range(size):
                fc = curves.get((pb.name, prop, c))
                out[:, c] = [fc.evaluate(t) for t in times] if fc is not None else current[c]
            return out
        mode = pb.rotation_mode
        if mode == 'QUATERNION':
            q = values("rotation_quaternion", 4, pb.rotation_quaternion)
            if not np.all(np.linalg.norm(q, axis=1) > 1e-12):
                return None  # Blender's zero-quaternion rule is left to Blender
            rot = core_pose.quaternion_matrices(q)
        elif mode == 'AXIS_ANGLE':
            rot = core_pose.axis_angle_matrices(values("rotation_axis_angle", 4,
                                                       pb.rotation_axis_angle))
        else:
            rot = core_pose.euler_matrices(values("rotation_euler", 3, pb.rotation_euler), mode)
        b = pb.bone
        bases[:, k] = core_pose.basis_matrices(values("location", 3, pb.location), rot,
                                               values("scale", 3, pb.scale),
                                               connected=b.use_connect)
        bones.append(core_pose.Bone(
            np.array(b.matrix_local, dtype=np.float64),
            -1 if pb.parent is None else position[pose_bones.find(pb.parent.name)],
            b.use_inherit_rotation, b.inherit_scale, b.use_local_location))
    poses = core_pose.pose_matrices(bones, bases)
    pose = poses[:, [position[i] for i in slots]]
    return DirectPoses(pose, _constant_object_to_armature(obj, arm))


class _Writer:
    """The thread that writes the baked frames while the next ones are
    deformed: two buffers per mesh, one filled while the other is written."""

    def __init__(self, sources, writers):
        self.buffers = [{src.obj.name: np.empty((src.num_vertices, 3), dtype=np.float32)
                         for src in sources} for _ in range(2)]
        self.names = [src.obj.name for src in sources]
        self.writers = writers
        self.work, self.free = queue.Queue(), queue.Queue()
        self.free.put(0)
        self.free.put(1)
        self.failure = []
        self.thread = threading.Thread(target=self._run, name="SkinKit bake writer", daemon=True)
        self.thread.start()

    def _run(self):
        try:
            while True:
                k = self.work.get()
                if k is None:
                    return
                for name in self.names:
                    self.writers[name].write(self.buffers[k][name])
                self.free.put(k)
        except BaseException as e:  # raised on the main thread
            self.failure.append(e)
            self.free.put(-1)

    def buffer(self):
        """A free buffer set's index (waits for the writer); raises what the
        writer failed with."""
        k = self.free.get()
        if k < 0 or self.failure:
            self.stop()
        return k

    def stop(self):
        """Waits for what is queued to be written; raises the writer's failure."""
        if self.thread is not None:
            self.work.put(None)
            self.thread.join()
            self.thread = None
        if self.failure:
            raise self.failure[0]


class BakeJob:
    """One bake: caches opened under temporary names for each object; frames
    baked all at once (run) or a few at a time (step, for a modal operator
    that can be cancelled); finish() renames the complete files, cancel()
    (or any failure) removes them. Always end with finish() or cancel()."""

    def __init__(self, objects, frames, fmt, path_for, method=None, fps=None,
                 subdivision_levels=0):
        if not objects:
            raise UserError("Nothing to bake: select bound meshes (or meshes with an Armature "
                            "modifier)")
        if not frames:
            raise UserError("The frame range is empty")
        scene = bpy.context.scene
        fps = fps or scene.render.fps / scene.render.fps_base
        self.frames = list(frames)
        self.sources, self.writers, self.paths = [], {}, {}
        self.subdividers = {}  # object name -> Subdivider, when subdividing
        self.done = 0
        self.poses = None      # per source: DirectPoses or None (Blender evaluates)
        self._writer = None
        self._saved_frame = scene.frame_current
        finals = {}
        for obj in objects:
            final = os.path.abspath(path_for(obj))
            if final in finals:
                raise UserError("'%s' and '%s' would both be baked to %s: give each object its "
                                "own file ({object} in the file name)" % (finals[final], obj.name,
                                                                          final))
            finals[final] = obj.name
        try:
            for obj in objects:
                self.sources.append(bake_source(obj))
            self.own = {src.obj.name: method or _own_method(src.obj) for src in self.sources}
            for src in self.sources:
                final = os.path.abspath(path_for(src.obj))
                os.makedirs(os.path.dirname(final), exist_ok=True)
                temp = "%s.part%d" % (final, os.getpid())
                self.paths[src.obj.name] = (temp, final)
                if subdivision_levels > 0:
                    sub = self.subdividers[src.obj.name] = subdivider(src.obj, subdivision_levels)
                    self.writers[src.obj.name] = _Refining(
                        point_cache.writer(fmt, temp, sub.num_vertices, self.frames, fps), sub)
                else:
                    self.writers[src.obj.name] = point_cache.writer(
                        fmt, temp, src.num_vertices, self.frames, fps)
        except BaseException:
            self.cancel()
            raise

    @property
    def direct(self):
        """True when every mesh is baked straight from its action (known after
        the first step)."""
        return self.poses is not None and all(p is not None for p in self.poses)

    def _start(self, direct):
        for src in self.sources:
            for m in set(self.own.values()):
                src.prepare(m, src.obj.skinkit.blend_group)
        self.poses = [direct_poses(src, self.frames) if direct else None for src in self.sources]
        self.modes = {src.obj.name: dqs_scale_mode(src.obj.skinkit) for src in self.sources}
        self._writer = _Writer(self.sources, self.writers)

    def run(self, report=None, direct=True):
        """Bakes every frame. direct: straight from the actions where
        direct_poses() allows (else Blender evaluates every frame)."""
        self.step(len(self.frames), report, direct=direct)

    def step(self, count=None, report=None, seconds=None, direct=True):
        """Bakes the next `count` frames (all that are left: None), or as many
        as fit in `seconds`; returns True when all are done. Blender's scene
        is only touched inside the call (the meshes' modifiers muted while it
        evaluates frames), so between steps (a modal operator hands control
        back to Blender) a save, an undo push or a file load sees the scene
        as the user left it."""
        try:
            if self.poses is None:
                self._start(direct)
            stop = len(self.frames) if count is None else min(len(self.frames), self.done + count)
            deadline = None if seconds is None else time.perf_counter() + seconds
            writer = self._writer
            with contextlib.closing(frame_loop(self.sources, self.frames, self.poses,
                                               self.done, stop)) as loop:
                for i, _, inputs in loop:
                    k = writer.buffer()
                    for src, x in zip(self.sources, inputs):
                        name = src.obj.name
                        src.deform(self.own[name], x, writer.buffers[k][name],
                                   dqs_scale=self.modes[name])
                    writer.work.put(k)
                    self.done = i + 1
                    if report is not None:
                        report(self.done)
                    if deadline is not None and time.perf_counter() > deadline:
                        break
            return self.done >= len(self.frames)
        except BaseException:
            self.cancel()
            raise

    def _restore_frame(self):
        """Back to the frame the user was on, if the bake evaluated others."""
        if self.poses is not None and not self.direct and self.done:
            bpy.context.scene.frame_set(self._saved_frame)

    def finish(self):
        """Closes and renames the caches; returns {object name: path}."""
        try:
            if self.done < len(self.frames):
                raise UserError("The bake stopped at frame %d of %d" % (self.done, len(self.frames)))
            if self._writer is not None:
                self._writer.stop()
            for w in self.writers.values():
                w.close()
            for temp, final in self.paths.values():
                os.replace(temp, final)
        except BaseException:
            self.cancel()
            raise
        self._end()
        return {name: final for name, (_, final) in self.paths.items()}

    def cancel(self):
        """Stops and removes the partial files."""
        if self._writer is not None:
            try:
                self._writer.stop()
            except BaseException:
                pass
        for w in self.writers.values():
            try:
                w.close()
            except Exception:
                pass
        for temp, _ in self.paths.values():
            if os.path.exists(temp):
                os.remove(temp)
        self._end()

    def _end(self):
        self._writer = None
        try:
            self._restore_frame()
        finally:
            for src in self.sources:
                release(src)
            self.sources = []


def bake_to_files(objects, frames, fmt, path_for, method=None, fps=None, progress=True,
                  subdivision_levels=0):
    """Bakes each object over frames to its own cache file, path_for(obj),
    written under a temporary name and renamed when complete (a failed bake
    leaves no file). method: 'LBS', 'DQS', 'BLEND', 'COR', or None for each
    object's own. subdivision_levels > 0: the skinned cage is refined with
    OpenSubdiv (Catmull-Clark) before writing. Returns ({object name: path},
    seconds, from the call to the renamed files)."""
    start = time.perf_counter()
    job = BakeJob(objects, frames, fmt, path_for, method, fps, subdivision_levels)
    report = Progress(len(job.frames)) if progress else None
    try:
        job.run(report)
    finally:
        if report is not None:
            report.end()
    written = job.finish()
    return written, time.perf_counter() - start


def _own_method(obj):
    """A bound object's method; for an unbound one, its Armature modifier's."""
    if obj.skinkit.bound:
        return obj.skinkit.method
    preserve = any(m.type == 'ARMATURE' and m.use_deform_preserve_volume for m in obj.modifiers)
    return 'DQS' if preserve else 'LBS'


def chunk_frames(frames, index, count):
    """The index-th (1-based) of count contiguous, nearly equal chunks."""
    if not 1 <= index <= count:
        raise ValueError("chunk: expected 1 <= i <= n, got %d/%d" % (index, count))
    n = len(frames)
    return frames[(index - 1) * n // count:index * n // count]
