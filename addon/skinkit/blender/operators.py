# SPDX-License-Identifier: GPL-3.0-or-later
"""skinkit.bind, skinkit.unbind, skinkit.rebind: on the active mesh and every
other selected mesh (a character is often several meshes on one armature)."""

import bpy

from . import binding, ik, runtime
from .binding import BindError


def _targets(context, bound):
    """The active mesh and the selected meshes whose binding state is `bound`,
    active first."""
    objects = []
    active = context.object
    if active is not None:
        objects.append(active)
    objects += [o for o in getattr(context, "selected_objects", []) if o != active]
    return [o for o in objects if o.type == 'MESH' and o.skinkit.bound == bound]


def _report_all(op, done, failed, verb):
    """One report for many objects: errors first, then a summary."""
    for obj, message in failed:
        op.report({'ERROR'}, message if len(failed) + len(done) == 1 else "%s: %s" % (obj.name, message))
    if done:
        notes = [n for obj in done for n in binding.limitations(obj)]
        messages = [runtime.status(obj) for obj in done if runtime.status(obj)]
        names = ", ".join("'%s'" % o.name for o in done)
        if messages or notes:
            op.report({'WARNING'}, "%s %s, but %s" % (verb, names, "; ".join(messages + notes)))
        else:
            op.report({'INFO'}, "%s %s" % (verb, names))
    return {'FINISHED'} if done else {'CANCELLED'}


class SKINKIT_OT_bind(bpy.types.Operator):
    """Bind the mesh (and the other selected meshes) to the armature of its Armature modifier, and deform it with SkinKit"""
    bl_idname = "skinkit.bind"
    bl_label = "Bind"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        return bool(_targets(context, bound=False))

    def execute(self, context):
        done, failed = [], []
        for obj in _targets(context, bound=False):
            try:
                planned = binding.bind(obj)
            except BindError as e:
                failed.append((obj, str(e)))
                continue
            runtime.adopt(obj, planned.source)
            done.append(obj)
        return _report_all(self, done, failed, "Bound")


class SKINKIT_OT_unbind(bpy.types.Operator):
    """Remove SkinKit's deformer and restore the Armature modifier as it was"""
    bl_idname = "skinkit.unbind"
    bl_label = "Unbind"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        return bool(_targets(context, bound=True))

    def execute(self, context):
        done = _targets(context, bound=True)
        for obj in done:
            runtime.forget(obj)
            for note in binding.unbind(obj):
                self.report({'WARNING'}, "'%s': %s" % (obj.name, note))
            obj.data.update_tag()
        return _report_all(self, done, [], "Unbound")


class SKINKIT_OT_rebind(bpy.types.Operator):
    """Bind again from the current mesh, vertex groups and bones (after editing them)"""
    bl_idname = "skinkit.rebind"
    bl_label = "Rebind"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        return bool(_targets(context, bound=True))

    def execute(self, context):
        done, failed = [], []
        for obj in _targets(context, bound=True):
            method, comparing = obj.skinkit.method, obj.skinkit.compare
            try:
                planned = binding.plan(obj, rebinding=True)
            except BindError as e:
                failed.append((obj, str(e)))  # the old binding stays as it was
                continue
            runtime.forget(obj)
            binding.unbind(obj)
            binding.bind(obj, planned)
            runtime.adopt(obj, planned.source)  # before the method: its update would build one
            obj.skinkit.method = method
            obj.skinkit.compare = comparing
            done.append(obj)
        return _report_all(self, done, failed, "Rebound")


class SKINKIT_OT_auto_weights(bpy.types.Operator):
    """Compute automatic weights (robust bone heat) for the deform bones and write them as vertex groups"""
    bl_idname = "skinkit.auto_weights"
    bl_label = "Automatic Weights"
    bl_options = {'REGISTER', 'UNDO'}

    max_influences: bpy.props.IntProperty(name="Max Influences", default=4, min=1, max=32,
                                          description="Bones per vertex at most")
    smoothing: bpy.props.IntProperty(name="Smoothing", default=0, min=0, max=50,
                                     description="Smoothing passes over the weights")
    only_selected: bpy.props.BoolProperty(name="Selected Bones Only", default=False,
                                          description="Weight only the selected deform bones")
    keep_locked: bpy.props.BoolProperty(name="Keep Locked Groups", default=True,
                                        description="Leave locked vertex groups as they are")
    mirror_x: bpy.props.BoolProperty(name="X Mirror", default=False,
                                     description="Make the weights symmetric across local X "
                                                 "(bones paired by .L/.R names)")

    @classmethod
    def poll(cls, context):
        obj = context.object
        return obj is not None and obj.type == 'MESH' and obj.mode in {'OBJECT', 'WEIGHT_PAINT'}

    def execute(self, context):
        from . import auto_weights
        objects = [context.object] + [o for o in getattr(context, "selected_objects", [])
                                      if o.type == 'MESH' and o != context.object]
        done, failed = [], []
        for obj in objects:
            try:
                report = auto_weights.run(obj, context, self.max_influences, self.smoothing,
                                          self.only_selected, self.keep_locked, self.mirror_x)
            except BindError as e:
                failed.append(str(e))
                continue
            done.append(auto_weights.describe(obj, report))
        for message in failed:
            self.report({'ERROR'}, message)
        for message in done:
            self.report({'INFO'}, message)
        return {'FINISHED'} if done else {'CANCELLED'}


def _armature(context):
    obj = context.object
    return obj if obj is not None and obj.type == 'ARMATURE' else None


class SKINKIT_OT_ik_chain_add(bpy.types.Operator):
    """Add a two-bone IK chain (in Pose Mode: from the active bone and its parent)"""
    bl_idname = "skinkit.ik_chain_add"
    bl_label = "Add IK Chain"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        return _armature(context) is not None

    def execute(self, context):
        arm = _armature(context)
        chains = arm.skinkit.ik_chains
        chain = chains.add()
        chain.name = "IK %d" % len(chains)
        active = getattr(context, "active_pose_bone", None)
        if active is not None and active.parent is not None:
            chain.upper, chain.lower = active.parent.name, active.name
        arm.skinkit.ik_active = len(chains) - 1
        return {'FINISHED'}


class SKINKIT_OT_ik_chain_remove(bpy.types.Operator):
    """Remove the selected IK chain (the bones keep their current pose)"""
    bl_idname = "skinkit.ik_chain_remove"
    bl_label = "Remove IK Chain"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        arm = _armature(context)
        return arm is not None and ik.active_chain(arm) is not None

    def execute(self, context):
        arm = _armature(context)
        arm.skinkit.ik_chains.remove(arm.skinkit.ik_active)
        arm.skinkit.ik_active = max(0, arm.skinkit.ik_active - 1)
        return {'FINISHED'}


class SKINKIT_OT_bake_ik(bpy.types.Operator):
    """Bake the selected IK chain over a frame range to FK keys on its two bones, keep only the keys needed within the error bound, and turn the chain off"""
    bl_idname = "skinkit.bake_ik"
    bl_label = "Bake IK"
    bl_options = {'REGISTER', 'UNDO'}

    frame_start: bpy.props.IntProperty(name="Start", default=1)
    frame_end: bpy.props.IntProperty(name="End", default=250)
    tolerance: bpy.props.FloatProperty(
        name="Error Bound", default=0.001, min=0.0, precision=5, unit='LENGTH',
        description="A key is dropped when interpolating its neighbours keeps every joint within "
                    "this distance (world space) of the baked pose")
    use_scene_range: bpy.props.BoolProperty(name="Scene Range", default=True)

    @classmethod
    def poll(cls, context):
        arm = _armature(context)
        return arm is not None and ik.active_chain(arm) is not None

    def execute(self, context):
        arm = _armature(context)
        chain = ik.active_chain(arm)
        message = ik.chain_error(chain, arm)
        if message:
            self.report({'ERROR'}, message)
            return {'CANCELLED'}
        scene = context.scene
        start, end = ((scene.frame_start, scene.frame_end) if self.use_scene_range
                      else (self.frame_start, self.frame_end))
        if end < start:
            self.report({'ERROR'}, "The frame range is empty (%d-%d)" % (start, end))
            return {'CANCELLED'}
        wm = context.window_manager
        try:
            frames, kept = ik.bake(arm, chain, start, end, self.tolerance,
                                   progress=wm if wm and wm.windows else None)
        except ValueError as e:
            self.report({'ERROR'}, str(e))
            return {'CANCELLED'}
        self.report({'INFO'}, "Baked '%s' over frames %d-%d: kept %d of %d keys per bone"
                    % (chain.name, start, end, len(kept), len(frames)))
        return {'FINISHED'}


class SKINKIT_OT_bake(bpy.types.Operator):
    """Bake the active and selected meshes to point caches (PC2 or MDD, for Blender's Mesh Cache modifier), evaluating only the armature per frame"""
    bl_idname = "skinkit.bake"
    bl_label = "Bake Point Cache"
    bl_options = {'REGISTER'}

    filepath: bpy.props.StringProperty(
        name="File", subtype='FILE_PATH', default="//{object}.pc2",
        description="Cache file; {object} is replaced by each object's name")
    frame_start: bpy.props.IntProperty(name="Start", default=-1,
                                       description="First frame (-1: the scene's)")
    frame_end: bpy.props.IntProperty(name="End", default=-1,
                                     description="Last frame (-1: the scene's)")
    format: bpy.props.EnumProperty(name="Format", items=[('PC2', "PC2", ""), ('MDD', "MDD", "")],
                                   default='PC2')
    method: bpy.props.EnumProperty(
        name="Method", default='OBJECT',
        items=[('OBJECT', "As Set", "Each object's own method")] +
              [(m, m, "") for m in ('LBS', 'DQS', 'BLEND', 'COR')])
    subdivision_levels: bpy.props.IntProperty(
        name="Subdivide", default=0, min=0, max=6,
        description="Refine the skinned cage with OpenSubdiv (Catmull-Clark) this many times "
                    "before writing; the cache then has the subdivided vertices")
    make_mesh: bpy.props.BoolProperty(
        name="Add Subdivided Mesh", default=True,
        description="With Subdivide: add an object with the subdivided topology playing the "
                    "cache through a Mesh Cache modifier")

    @classmethod
    def poll(cls, context):
        return any(o.type == 'MESH' for o in [context.object] + list(
            getattr(context, "selected_objects", [])) if o is not None)

    def execute(self, context):
        from . import bake
        scene = context.scene
        start = scene.frame_start if self.frame_start < 0 else self.frame_start
        end = scene.frame_end if self.frame_end < 0 else self.frame_end
        if end < start:
            self.report({'ERROR'}, "The frame range %d-%d is empty" % (start, end))
            return {'CANCELLED'}
        objects = [o for o in [context.object] + list(getattr(context, "selected_objects", []))
                   if o is not None and o.type == 'MESH']
        objects = list(dict.fromkeys(objects))
        if len(objects) > 1 and "{object}" not in self.filepath:
            self.report({'ERROR'}, "Several objects: put {object} in the file name")
            return {'CANCELLED'}

        def path_for(obj):
            return bpy.path.abspath(self.filepath.replace("{object}", bpy.path.clean_name(obj.name)))
        self._objects, self._start = objects, start
        try:
            self._job = bake.BakeJob(objects, list(range(start, end + 1)), self.format, path_for,
                                     None if self.method == 'OBJECT' else self.method,
                                     subdivision_levels=self.subdivision_levels)
        except (BindError, ValueError, OSError) as e:
            self.report({'ERROR'}, str(e))
            return {'CANCELLED'}
        import time
        self._time0 = time.perf_counter()
        wm = context.window_manager
        if context.window is None or bpy.app.background:
            return self._finish(context, self._run_all)
        # In a window: a few frames per timer tick, Esc cancels.
        self._timer = wm.event_timer_add(0.01, window=context.window)
        wm.progress_begin(0, len(self._job.frames))
        wm.modal_handler_add(self)
        return {'RUNNING_MODAL'}

    def _run_all(self):
        from . import bake
        self._job.run(bake.Progress(len(self._job.frames)))

    def modal(self, context, event):
        import time
        wm = context.window_manager
        if event.type == 'ESC':
            self.cancel(context)
            self.report({'WARNING'}, "Bake cancelled; no file was written")
            return {'CANCELLED'}
        if event.type != 'TIMER':
            # Editing, saving or loading files while the bake holds the
            # objects would bake something else: only viewing goes through.
            if event.type in {'MIDDLEMOUSE', 'WHEELUPMOUSE', 'WHEELDOWNMOUSE', 'MOUSEMOVE',
                              'TRACKPADPAN', 'TRACKPADZOOM'}:
                return {'PASS_THROUGH'}
            return {'RUNNING_MODAL'}
        try:
            tick = time.perf_counter()
            done = False
            while not done and time.perf_counter() - tick < 0.1:
                done = self._job.step(1)
        except Exception as e:  # the job has removed its partial files
            self._end_modal(context)
            self.report({'ERROR'}, str(e))
            return {'CANCELLED'}
        wm.progress_update(self._job.done)
        context.area.header_text_set("SkinKit bake: frame %d/%d (Esc to cancel)"
                                     % (self._job.done, len(self._job.frames))) \
            if context.area else None
        if not done:
            return {'RUNNING_MODAL'}
        self._end_modal(context)
        return self._finish(context, None)

    def cancel(self, context):
        """Blender calls this too when the operator is stopped (a file load,
        closing the window): no partial file, the scene as it was."""
        self._end_modal(context)
        self._job.cancel()

    def _end_modal(self, context):
        if getattr(self, "_timer", None) is None:
            return
        wm = context.window_manager
        wm.event_timer_remove(self._timer)
        self._timer = None
        wm.progress_end()
        if context.area:
            context.area.header_text_set(None)

    def _finish(self, context, run):
        import time
        from . import bake
        try:
            if run is not None:
                run()
            subdividers = self._job.subdividers  # built once, for the bake and the mesh
            written = self._job.finish()
            if self.subdivision_levels and self.make_mesh:
                for obj in self._objects:
                    bake.subdivided_object(obj, subdividers[obj.name], written[obj.name],
                                           self.format, self._start)
        except (BindError, ValueError, OSError) as e:
            self.report({'ERROR'}, str(e))
            return {'CANCELLED'}
        seconds = time.perf_counter() - self._time0
        frames = len(self._job.frames)
        self.report({'INFO'}, "Baked %d frames of %s in %.2f s (%.1f frames/s)" % (
            frames, ", ".join(written.values()), seconds, frames / seconds if seconds else 0))
        return {'FINISHED'}


class SKINKIT_OT_compare_select(bpy.types.Operator):
    """Select the vertices where the two compared methods differ most (see them in Edit Mode)"""
    bl_idname = "skinkit.compare_select"
    bl_label = "Select Most Affected"
    bl_options = {'REGISTER', 'UNDO'}

    fraction: bpy.props.FloatProperty(
        name="Fraction", default=0.5, min=0.0, max=1.0, subtype='FACTOR',
        description="Select vertices whose difference is at least this fraction of the largest")

    @classmethod
    def poll(cls, context):
        obj = context.object
        return obj is not None and obj.type == 'MESH' and obj.skinkit.bound and obj.skinkit.compare

    def execute(self, context):
        from . import compare
        obj = context.object
        if obj.mode == 'EDIT':
            self.report({'ERROR'}, "Leave Edit Mode first: the comparison is paused there")
            return {'CANCELLED'}
        count = compare.select_most_affected(obj, self.fraction)
        if count is None:
            self.report({'ERROR'}, "No compared frame yet: change frame or pose once")
            return {'CANCELLED'}
        self.report({'INFO'}, "Selected %d vertices of '%s' (Tab to see them in Edit Mode)"
                    % (count, obj.name))
        return {'FINISHED'}


class SKINKIT_OT_compare_show_heat(bpy.types.Operator):
    """Show the heat map: Solid mode with Attribute colour in this window's 3D views"""
    bl_idname = "skinkit.compare_show_heat"
    bl_label = "Show Heat in Viewport"
    bl_options = {'REGISTER'}

    @classmethod
    def poll(cls, context):
        obj = context.object
        return (obj is not None and obj.type == 'MESH' and obj.skinkit.compare
                and getattr(context, "screen", None) is not None)

    def execute(self, context):
        from . import compare, compat
        mesh = context.object.data
        attr = mesh.color_attributes.get(compare.HEAT_ATTRIBUTE)
        if attr is not None:
            compat.set_active_color(mesh, attr)
        if not compat.show_attribute_colors(context.screen):
            self.report({'ERROR'}, "No 3D viewport in this window")
            return {'CANCELLED'}
        return {'FINISHED'}


CLASSES = (SKINKIT_OT_bind, SKINKIT_OT_unbind, SKINKIT_OT_rebind, SKINKIT_OT_auto_weights,
           SKINKIT_OT_bake, SKINKIT_OT_ik_chain_add, SKINKIT_OT_ik_chain_remove, SKINKIT_OT_bake_ik,
           SKINKIT_OT_compare_select,
           SKINKIT_OT_compare_show_heat)

register, unregister = bpy.utils.register_classes_factory(CLASSES)
