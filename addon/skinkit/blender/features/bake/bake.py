# SPDX-License-Identifier: GPL-3.0-or-later
"""Batch deformation over a frame range without the modifier stack: per frame
only transforms and armatures are evaluated (the mesh's modifiers are muted), bone
matrices are gathered, and the native skin deforms with each method asked for.
"""

import contextlib
import os
import queue
import re
import sys
import threading
import time

import bpy
import numpy as np

from ....core import point_cache
from ....core.subdivision import Subdivider
from ... import compat
from ...data.mesh import object_to_armature, rest_positions
from ...data.updates import live_updates_held
from ...deformer import binding
from ...deformer.mesh_skin import FrameInputs, MeshSkin, dqs_scale_mode
from ...errors import UserError


def bake_source(obj, depsgraph=None):
    """The MeshSkin to bake obj: from its binding if bound, otherwise from
    its Armature modifier as skinkit.bind would take it, changing nothing."""
    s = obj.skinkit
    if not s.bound:
        return binding.plan(obj).skin
    if s.armature is None:
        raise UserError("The armature of '%s' is missing" % obj.name)
    return MeshSkin(obj, s.armature, [b.name for b in s.bones], s.max_influences,
                        depsgraph or bpy.context.evaluated_depsgraph_get(), fast_read=True,
                        smooth_pruning=s.smooth_pruning)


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
                m.show_viewport = shown


def deform_frames(sources, frames, methods):
    """Yields (frame, {(object name, method): (V,3) float32 positions}) for each
    frame, evaluating only the armatures. The arrays are reused between frames:
    copy what must outlive the iteration."""
    scene = bpy.context.scene
    outputs = {(src.obj.name, m): np.empty((src.num_vertices, 3), dtype=np.float32)
               for src in sources for m in methods}
    for src in sources:
        for m in methods:
            src.prepare(m, src.obj.skinkit.blend_group)
    with modifiers_muted([src.obj for src in sources]):
        for frame in frames:
            scene.frame_set(frame)
            depsgraph = bpy.context.evaluated_depsgraph_get()
            for src in sources:
                inputs = src.frame_inputs(depsgraph)
                mode = dqs_scale_mode(src.obj.skinkit)
                for m in methods:
                    src.deform(m, inputs, outputs[(src.obj.name, m)], dqs_scale=mode)
            yield frame, outputs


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
    sizes = np.empty(len(mesh.polygons), dtype=np.int32)
    mesh.polygons.foreach_get("loop_total", sizes)
    indices = np.empty(len(mesh.loops), dtype=np.int32)
    mesh.loops.foreach_get("vertex_index", indices)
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
    cache = other.modifiers.new("Mesh Cache", 'MESH_CACHE')
    cache.cache_format = fmt
    cache.filepath = cache_path
    cache.frame_start = frame_start
    return other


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
        fps = fps or bpy.context.scene.render.fps / bpy.context.scene.render.fps_base
        self.frames = list(frames)
        self.sources, self.writers, self.paths = [], {}, {}
        self.subdividers = {}  # object name -> Subdivider, when subdividing
        self.done = 0
        self._muted = None
        try:
            for obj in objects:
                self.sources.append(bake_source(obj))
            self.own = {src.obj.name: method or _own_method(src.obj) for src in self.sources}
            for src in self.sources:
                final = path_for(src.obj)
                os.makedirs(os.path.dirname(os.path.abspath(final)), exist_ok=True)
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

    def run(self, report=None, direct=True):
        """Bakes every frame: straight from the actions when every rig is plain
        FK (no scene evaluation at all), else the pipelined armature-only path
        (serial where B-Bones rebind)."""
        try:
            poses = [direct_poses(src, self.frames) for src in self.sources] if direct else [None]
            if all(p is not None for p in poses):
                _direct(self.sources, self.frames, self.own, self.writers, report, poses)
            elif any(src.slots.has_bbones for src in self.sources):
                self.step(len(self.frames), report)  # B-Bone splits may rebind: no worker
            else:
                _pipelined(self.sources, self.frames, self.own, self.writers, report)
            self.done = len(self.frames)
        except BaseException:
            self.cancel()
            raise

    def step(self, count, report=None):
        """Bakes the next `count` frames; returns True when all are done.
        The modifiers are muted only inside the call, so between steps (a
        modal operator hands control back to Blender) a save, an undo push or
        a file load sees the scene as the user left it."""
        try:
            if not hasattr(self, "_outs"):
                for src in self.sources:
                    for m in set(self.own.values()):
                        src.prepare(m, src.obj.skinkit.blend_group)
                self._outs = {src.obj.name: np.empty((src.num_vertices, 3), dtype=np.float32)
                              for src in self.sources}
            scene = bpy.context.scene
            with modifiers_muted([src.obj for src in self.sources]):
                for frame in self.frames[self.done:self.done + count]:
                    scene.frame_set(frame)
                    depsgraph = bpy.context.evaluated_depsgraph_get()
                    for src in self.sources:
                        name = src.obj.name
                        src.deform(self.own[name], src.frame_inputs(depsgraph), self._outs[name],
                                   dqs_scale=dqs_scale_mode(src.obj.skinkit))
                        self.writers[name].write(self._outs[name])
                    self.done += 1
                    if report is not None:
                        report(self.done)
            return self.done >= len(self.frames)
        except BaseException:
            self.cancel()
            raise

    def _unmute(self):
        if self._muted is not None:
            self._muted.__exit__(None, None, None)
            self._muted = None

    def finish(self):
        """Closes and renames the caches; returns {object name: path}."""
        self._unmute()
        try:
            for w in self.writers.values():
                w.close()
            for temp, final in self.paths.values():
                os.replace(temp, final)
        except BaseException:
            self.cancel()
            raise
        finally:
            self._close_sources()
        return {name: final for name, (_, final) in self.paths.items()}

    def cancel(self):
        """Stops and removes the partial files."""
        self._unmute()
        for w in self.writers.values():
            try:
                w.close()
            except Exception:
                pass
        for temp, _ in self.paths.values():
            if os.path.exists(temp):
                os.remove(temp)
        self._close_sources()

    def _close_sources(self):
        for src in self.sources:
            src.close()
        self.sources = []


def bake_to_files(objects, frames, fmt, path_for, method=None, fps=None, progress=True,
                  subdivision_levels=0):
    """Bakes each object over frames to its own cache file, path_for(obj),
    written under a temporary name and renamed when complete (a failed bake
    leaves no file). method: 'LBS', 'DQS', 'BLEND', 'COR', or None for each
    object's own. subdivision_levels > 0: the skinned cage is refined with
    OpenSubdiv (Catmull-Clark) before writing. Returns ({object name: path},
    seconds)."""
    job = BakeJob(objects, frames, fmt, path_for, method, fps, subdivision_levels)
    report = Progress(len(job.frames)) if progress else None
    start = time.perf_counter()
    try:
        job.run(report)
    finally:
        if report is not None:
            report.end()
    seconds = time.perf_counter() - start
    return job.finish(), seconds


def _fcurves(id_block):
    return compat.action_fcurves(id_block)


def direct_poses(src, frames):
    """(F,S,4,4) slot pose matrices and the object-to-armature map, computed
    from the armature's action for a plain FK rig, without evaluating the
    scene; None when anything else could move the pose or the mesh
    (constraints, drivers, NLA, object animation, IK chains, B-Bones, shape
    keys, correctives, non-default inheritance or axis-angle rotations)."""
    arm, obj = src.armature, src.obj
    if src.slots.has_bbones or src.shape is not None or len(obj.skinkit.correctives):
        return None
    if any(c.enabled for c in arm.skinkit.ik_chains):
        return None
    if arm.constraints or obj.constraints or (arm.parent is not None) or \
            (obj.parent is not None and (obj.parent != arm or obj.parent_type != 'OBJECT')):
        return None
    for id_block in (arm, obj, arm.data, obj.data):
        anim = id_block.animation_data
        if anim is not None and (len(anim.drivers) or len(anim.nla_tracks)):
            return None
    if any(_fcurves(i) is None or _fcurves(i) for i in (obj, obj.data, arm.data)):
        return None
    if _fcurves(arm) is None:
        return None
    channel = re.compile(r'^pose\.bones\["(.+)"\]\.(location|rotation_quaternion|rotation_euler|scale)$')
    curves = {}
    for fc in _fcurves(arm):
        m = channel.match(fc.data_path)
        if m is None or fc.mute or not fc.is_valid or (fc.group is not None and fc.group.mute):
            return None  # the object itself, or anything else, is animated
        curves[(m.group(1), m.group(2), fc.array_index)] = fc
    for pb in arm.pose.bones:
        if pb.constraints or pb.rotation_mode == 'AXIS_ANGLE' or not pb.bone.use_inherit_rotation \
                or pb.bone.inherit_scale != 'FULL' or not pb.bone.use_local_location:
            return None
    count = len(frames)
    poses = {}
    for pb in arm.pose.bones:  # parents come first
        def values(prop, size, current):
            out = np.empty((count, size))
            for i in range(size):
                fc = curves.get((pb.name, prop, i))
                out[:, i] = [fc.evaluate(f) for f in frames] if fc is not None else current[i]
            return out
        loc = values("location", 3, pb.location)
        scale = values("scale", 3, pb.scale)
        if pb.rotation_mode == 'QUATERNION':
            rot = _quaternion_matrices(values("rotation_quaternion", 4, pb.rotation_quaternion))
        else:
            rot = _euler_matrices(values("rotation_euler", 3, pb.rotation_euler), pb.rotation_mode)
        basis = np.zeros((count, 4, 4))
        basis[:, :3, :3] = rot * scale[:, None, :]  # R @ diag(S)
        basis[:, :3, 3] = loc
        basis[:, 3, 3] = 1.0
        rest = np.array(pb.bone.matrix_local)
        if pb.parent is None:
            poses[pb.name] = rest @ basis
        else:
            offset = np.linalg.inv(np.array(pb.parent.bone.matrix_local)) @ rest
            poses[pb.name] = poses[pb.parent.name] @ offset @ basis
    depsgraph = bpy.context.evaluated_depsgraph_get()
    to_armature = object_to_armature(obj.evaluated_get(depsgraph), arm.evaluated_get(depsgraph))
    slot_pose = np.stack([poses[name] for name in src.bone_names], axis=1)
    return slot_pose, to_armature


def _quaternion_matrices(q):
    """(F,3,3) rotations of (F,4) quaternions (w, x, y, z), normalized first
    as Blender's pose evaluation does."""
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], 1)


def _euler_matrices(e, order):
    """(F,3,3) rotations of (F,3) Euler angles in Blender's order ('XYZ' means
    X first, then Y, then Z: R = Rz Ry Rx)."""
    c, s = np.cos(e), np.sin(e)
    one, zero = np.ones(len(e)), np.zeros(len(e))
    axes = {
        "X": np.stack([np.stack([one, zero, zero], -1), np.stack([zero, c[:, 0], -s[:, 0]], -1),
                       np.stack([zero, s[:, 0], c[:, 0]], -1)], 1),
        "Y": np.stack([np.stack([c[:, 1], zero, s[:, 1]], -1), np.stack([zero, one, zero], -1),
                       np.stack([-s[:, 1], zero, c[:, 1]], -1)], 1),
        "Z": np.stack([np.stack([c[:, 2], -s[:, 2], zero], -1),
                       np.stack([s[:, 2], c[:, 2], zero], -1), np.stack([zero, zero, one], -1)], 1),
    }
    out = axes[order[0]]
    for axis in order[1:]:
        out = axes[axis] @ out
    return out


def _direct(sources, frames, own, writers, report, poses):
    """Deforms every frame from precomputed poses (no scene evaluation at
    all) into one of two buffers while a writer thread writes the other."""
    buffers = [{src.obj.name: np.empty((src.num_vertices, 3), dtype=np.float32)
                for src in sources} for _ in range(2)]
    for src in sources:
        for m in set(own.values()):
            src.prepare(m, src.obj.skinkit.blend_group)
    work, free = queue.Queue(), queue.Queue()
    free.put(0)
    free.put(1)
    failure = []

    def write():
        try:
            while True:
                k = work.get()
                if k is None:
                    return
                for src in sources:
                    writers[src.obj.name].write(buffers[k][src.obj.name])
                free.put(k)
        except BaseException as e:
            failure.append(e)
            free.put(-1)

    writer = threading.Thread(target=write, name="SkinKit bake writer")
    writer.start()
    try:
        for i in range(len(frames)):
            k = free.get()
            if k < 0 or failure:
                break
            for src, (pose, to_armature) in zip(sources, poses):
                name = src.obj.name
                src.deform(own[name], FrameInputs(pose[i], to_armature, None, None, None),
                           buffers[k][name], dqs_scale=dqs_scale_mode(src.obj.skinkit))
            work.put(k)
            if report is not None:
                report(i + 1)
    finally:
        work.put(None)
        writer.join()
    if failure:
        raise failure[0]


def _pipelined(sources, frames, own, writers, report):
    """The fast path: Blender evaluates only the armatures, frame after frame,
    on this thread, while a worker thread deforms the previous frames
    natively and writes them (the native deform and file writes release the
    GIL, so the two overlap)."""
    work = queue.Queue(maxsize=8)
    failure = []

    def consume():
        try:
            while True:
                item = work.get()
                if item is None:
                    return
                for src, (name, mode, inputs) in zip(sources, item):
                    src.deform(own[name], inputs, outs[name], dqs_scale=mode)
                    writers[name].write(outs[name])
        except BaseException as e:  # reported on the main thread
            failure.append(e)
            while work.get() is not None:  # drain so the producer never blocks
                pass

    # Everything bpy the worker needs is read here, on the main thread.
    outs = {src.obj.name: np.empty((src.num_vertices, 3), dtype=np.float32) for src in sources}
    modes = {src.obj.name: dqs_scale_mode(src.obj.skinkit) for src in sources}
    worker = threading.Thread(target=consume, name="SkinKit bake")
    worker.start()
    scene = bpy.context.scene
    try:
        for src in sources:
            for m in set(own.values()):
                src.prepare(m, src.obj.skinkit.blend_group)
        with modifiers_muted([src.obj for src in sources]):
            for i, frame in enumerate(frames):
                if failure:
                    break
                scene.frame_set(frame)
                depsgraph = bpy.context.evaluated_depsgraph_get()
                item = []
                for src in sources:
                    inputs = src.frame_inputs(depsgraph)
                    # The worker needs this frame's inputs after the next frame_set.
                    shape = inputs.shape_state
                    if shape is not None:
                        shape = tuple(x.copy() if isinstance(x, np.ndarray) else x for x in shape)
                    name = src.obj.name
                    item.append((name, modes[name], inputs._replace(
                        pose=inputs.pose.copy(),
                        object_to_armature=inputs.object_to_armature.copy(),
                        shape_state=shape)))
                work.put(item)
                if report is not None:
                    report(i + 1)
    finally:
        work.put(None)
        worker.join()
    if failure:
        raise failure[0]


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
