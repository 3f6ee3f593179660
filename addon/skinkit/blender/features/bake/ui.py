# SPDX-License-Identifier: GPL-3.0-or-later
"""skinkit.bake, the operator: in a window a few frames per timer tick
(progress, Esc cancels, no partial file), in background mode all at once."""

import time

import bpy

from ...errors import UserError
from . import bake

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
        except (UserError, ValueError, OSError) as e:
            self.report({'ERROR'}, str(e))
            return {'CANCELLED'}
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
        self._job.run(bake.Progress(len(self._job.frames)))

    def modal(self, context, event):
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
        try:
            if run is not None:
                run()
            subdividers = self._job.subdividers  # built once, for the bake and the mesh
            written = self._job.finish()
            if self.subdivision_levels and self.make_mesh:
                for obj in self._objects:
                    bake.subdivided_object(obj, subdividers[obj.name], written[obj.name],
                                           self.format, self._start)
        except (UserError, ValueError, OSError) as e:
            self.report({'ERROR'}, str(e))
            return {'CANCELLED'}
        seconds = time.perf_counter() - self._time0
        frames = len(self._job.frames)
        self.report({'INFO'}, "Baked %d frames of %s in %.2f s (%.1f frames/s)" % (
            frames, ", ".join(written.values()), seconds, frames / seconds if seconds else 0))
        return {'FINISHED'}


CLASSES = (SKINKIT_OT_bake,)

register, unregister = bpy.utils.register_classes_factory(CLASSES)
