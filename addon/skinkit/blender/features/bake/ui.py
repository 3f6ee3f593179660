# SPDX-License-Identifier: GPL-3.0-or-later
"""skinkit.bake, the operator: invoked from the SkinKit panel's Bake
sub-panel, File > Export > SkinKit Point Cache or F3, it opens Blender's file
browser with the options; in a window it bakes as many frames as fit in a
tenth of a second per timer tick (progress, Esc cancels, no partial file), in
background mode all at once. skinkit.play_point_cache plays a cache on the
active mesh at the frames it was baked on."""

import os
import time

import bpy

from ...errors import UserError
from ...subpanel import SkinKitSubPanel
from . import bake

class SKINKIT_OT_bake(bpy.types.Operator):
    """Bake the active and selected meshes to point caches (PC2 or MDD, for Blender's Mesh Cache modifier), evaluating only the armature per frame"""
    bl_idname = "skinkit.bake"
    bl_label = "Bake Point Cache"
    bl_options = {'REGISTER'}

    filepath: bpy.props.StringProperty(
        name="File", subtype='FILE_PATH', default="//{object}.pc2",
        description="Cache file; {object} is replaced by each object's name")
    filter_glob: bpy.props.StringProperty(default="*.pc2;*.mdd", options={'HIDDEN'},
                                          description="Which files the file browser shows")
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
    steps_seconds = 0.1  # frames per timer tick: as many as fit in this, at least
    longest_step = 5.0   # and never longer than this

    def invoke(self, context, event):
        """Blender's file browser with the options; the frames default to the scene's."""
        scene = context.scene
        if self.frame_start < 0:
            self.frame_start = scene.frame_start
        if self.frame_end < 0:
            self.frame_end = scene.frame_end
        if not self.filepath:
            self.filepath = "//{object}.pc2"
        context.window_manager.fileselect_add(self)
        return {'RUNNING_MODAL'}

    def check(self, context):
        """Keeps the file's extension in step with the format."""
        stem, ext = os.path.splitext(self.filepath)
        want = "." + self.format.lower()
        if ext.lower() in (".pc2", ".mdd") and ext.lower() != want:
            self.filepath = stem + want
            return True
        return False

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        col = layout.column(align=True)
        col.prop(self, "frame_start")
        col.prop(self, "frame_end")
        layout.prop(self, "format")
        layout.prop(self, "method")
        layout.prop(self, "subdivision_levels")
        row = layout.row()
        row.active = self.subdivision_levels > 0
        row.prop(self, "make_mesh")
        layout.label(text="{object}: each object's name", icon='INFO')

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
        if os.path.isdir(bpy.path.abspath(self.filepath)) or not os.path.basename(self.filepath):
            self.report({'ERROR'}, "Give the cache a file name, e.g. {object}.%s"
                        % self.format.lower())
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
        self._last_tick = None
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
            # One call per tick: the modifiers are muted and restored once per
            # call, not per frame (each restore costs Blender a full update).
            # The bake gets twice the time the window took since the last tick
            # (redraws, events), so it keeps two thirds of the wall time or
            # more however slowly the window draws (a software-rendered window
            # can take seconds per redraw), and Esc answers within a tick.
            now = time.perf_counter()
            outside = now - self._last_tick if self._last_tick is not None else 0.0
            budget = max(self.steps_seconds, min(2.0 * outside, self.longest_step))
            done = self._job.step(seconds=budget)
            self._last_tick = time.perf_counter()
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


class SKINKIT_OT_play_point_cache(bpy.types.Operator):
    """Play a point cache (PC2 or MDD) on the active mesh through a Mesh Cache modifier, its first sample on the first baked frame"""
    bl_idname = "skinkit.play_point_cache"
    bl_label = "Play Point Cache"
    bl_options = {'REGISTER', 'UNDO'}

    filepath: bpy.props.StringProperty(name="File", subtype='FILE_PATH',
                                       description="The PC2 or MDD cache to play")
    filter_glob: bpy.props.StringProperty(default="*.pc2;*.mdd", options={'HIDDEN'},
                                          description="Which files the file browser shows")
    frame_start: bpy.props.IntProperty(
        name="First Baked Frame", default=1,
        description="The scene frame the cache's first sample was baked on")

    @classmethod
    def poll(cls, context):
        return context.object is not None and context.object.type == 'MESH'

    def invoke(self, context, event):
        self.frame_start = context.scene.frame_start
        context.window_manager.fileselect_add(self)
        return {'RUNNING_MODAL'}

    def execute(self, context):
        ext = os.path.splitext(self.filepath)[1].lower()
        if ext not in (".pc2", ".mdd"):
            self.report({'ERROR'}, "Pick a .pc2 or .mdd file")
            return {'CANCELLED'}
        obj = context.object
        bake.play_cache(obj, self.filepath, ext[1:].upper(), self.frame_start)
        return {'FINISHED'}


class SKINKIT_PT_bake(SkinKitSubPanel, bpy.types.Panel):
    bl_label = "Bake"
    bl_idname = "SKINKIT_PT_bake"

    @classmethod
    def poll(cls, context):
        obj = context.object
        return obj is not None and obj.type == 'MESH'

    def draw(self, context):
        layout = self.layout
        scene = context.scene
        layout.label(text="Frames %d-%d of the scene" % (scene.frame_start, scene.frame_end))
        row = layout.row(align=True)
        row.operator_context = 'INVOKE_DEFAULT'
        row.operator("skinkit.bake", text="Bake Point Cache...", icon='EXPORT')
        row.operator("skinkit.play_point_cache", text="Play...", icon='PLAY')


def menu_export(self, context):
    self.layout.operator_context = 'INVOKE_DEFAULT'
    self.layout.operator(SKINKIT_OT_bake.bl_idname, text="SkinKit Point Cache (.pc2, .mdd)")


CLASSES = (SKINKIT_OT_bake, SKINKIT_OT_play_point_cache, SKINKIT_PT_bake)
_register, _unregister = bpy.utils.register_classes_factory(CLASSES)


def register():
    _register()
    bpy.types.TOPBAR_MT_file_export.append(menu_export)


def unregister():
    bpy.types.TOPBAR_MT_file_export.remove(menu_export)
    _unregister()
