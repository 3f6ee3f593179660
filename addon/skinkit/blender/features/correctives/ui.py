# SPDX-License-Identifier: GPL-3.0-or-later
"""Operators of the corrective workflow: pose the rig, Sculpt (a posed copy
to sculpt on), Apply (the copy becomes a corrective, inverted through the
skinning in use), Edit (back to a corrective's pose to sculpt it again),
Mirror, Remove; and skinkit.add_corrective for scripts."""

import bpy
import numpy as np

from ....core import psd
from ....core.mirror import mirror_name, mirror_partners
from ... import compat
from ...data import correctives
from ...data.mesh import rest_positions
from ...deformer import live
from ...deformer.mesh_skin import dqs_scale_mode
from ...errors import UserError
from ...subpanel import SkinKitSubPanel


def _bound_mesh(context):
    obj = context.object
    if obj is not None and obj.type == 'MESH' and obj.skinkit.bound:
        return obj
    # While sculpting the copy, the copy is active: its source mesh.
    for o in context.scene.objects:
        if o.type == 'MESH' and o.skinkit.bound and o.skinkit.corrective_sculpt == obj and obj:
            return o
    return None


def sculpt_source(context, obj):
    """The bound mesh whose corrective obj is the sculpt copy of, or None."""
    if obj is None or obj.type != 'MESH' or obj.skinkit.bound:
        return None
    scene = getattr(context, "scene", None)
    for o in (scene.objects if scene is not None else ()):
        if o.type == 'MESH' and o.skinkit.bound and o.skinkit.corrective_sculpt == obj:
            return o
    return None


def _object_mode(context):
    active = context.view_layer.objects.active
    if active is not None and active.mode != 'OBJECT':
        bpy.ops.object.mode_set(mode='OBJECT')


def _select_only(context, obj):
    """Selects obj alone and makes it active (after leaving any other mode;
    call before deleting an object the context may still name)."""
    _object_mode(context)
    for o in context.view_layer.objects:
        o.select_set(o == obj)
    context.view_layer.objects.active = obj


# The copy's positions when it was made: Apply compares against them.
_START = "skinkit_sculpt_start"


def _sculpted(copy):
    """Whether copy's vertices moved since Sculpt made it (True when that
    cannot be told: the start positions are missing or the count changed)."""
    attr = copy.data.attributes.get(_START)
    if attr is None or len(attr.data) != len(copy.data.vertices):
        return True
    start = np.empty(len(attr.data) * 3, dtype=np.float32)
    attr.data.foreach_get("vector", start)
    now = rest_positions(copy.data)
    start = start.reshape(-1, 3)
    size = float(np.linalg.norm(start.max(0) - start.min(0))) if len(start) else 0.0
    return bool(len(now) and np.abs(now - start).max() > 1e-6 * max(size, 1e-12))


def _remove_copy(obj):
    copy = obj.skinkit.corrective_sculpt
    obj.skinkit.corrective_sculpt = None
    obj.skinkit.corrective_editing = ""
    if copy is None:
        return
    mesh = copy.data
    bpy.data.objects.remove(copy)
    if mesh.users == 0:
        bpy.data.meshes.remove(mesh)


def _positions_in(obj, other):
    """other's vertex positions in obj's object space, float64."""
    co = rest_positions(other.data)
    m = np.linalg.inv(np.array(obj.matrix_world, dtype=np.float64)) @ \
        np.array(other.matrix_world, dtype=np.float64)
    return co @ m[:3, :3].T + m[:3, 3]


def add_corrective(obj, target, name, drivers=None):
    """Makes (or replaces) corrective `name` so that, at the current pose,
    obj deformed by its current method equals target's positions."""
    s = obj.skinkit
    arm = s.armature
    if arm is None:
        raise UserError("The armature of '%s' is missing" % obj.name)
    if target.type != 'MESH' or len(target.data.vertices) != len(obj.data.vertices):
        raise UserError("'%s' must be a mesh with the %d vertices of '%s'"
                        % (target.name, len(obj.data.vertices), obj.name))
    drivers = drivers or correctives.posed_bones(arm)
    if not drivers:
        raise UserError("The rig is at rest: pose the bones the corrective is for first")
    missing = [n for n in drivers if n not in arm.pose.bones]
    if missing:
        raise UserError("Driver bone '%s' is not in '%s'" % (missing[0], arm.name))
    goal = _positions_in(obj, target)
    if not np.isfinite(goal).all():
        raise UserError("'%s' has non-finite vertex positions" % target.name)
    # The entry and a zero delta first, so the weights include it.
    entry = s.correctives.get(name)
    if entry is None:
        entry = s.correctives.add()
        entry.name = name
    entry.drivers.clear()
    for bone in drivers:
        d = entry.drivers.add()
        d.name = bone
        d.rotation = correctives.local_rotation(arm.pose.bones[bone])
    mesh = obj.data
    if mesh.shape_keys is None:
        obj.shape_key_add(name="Basis", from_mix=False)
    key = mesh.shape_keys.key_blocks.get(correctives.key_name(name))
    if key is None:
        key = obj.shape_key_add(name=correctives.key_name(name), from_mix=False)
    key.mute = True  # SkinKit applies it, weighted, before skinning
    basis = rest_positions(mesh)
    key.data.foreach_set("co", basis.reshape(-1))
    correctives.changed(obj)
    mesh_skin = live.live_skin(obj)
    inputs = mesh_skin.frame_inputs(bpy.context.evaluated_depsgraph_get())
    index = mesh_skin.correctives.names.index(name)
    weight = float(mesh_skin.corrective_weights[index])
    if weight < 1e-3:
        raise UserError("Corrective '%s' has no weight at its own pose" % name)
    base = mesh_skin.frame_rest(inputs.shape_state, without={name})
    base = mesh_skin.rest if base is None else base
    mode = dqs_scale_mode(s)
    matrices = mesh_skin.vertex_matrices(s.method, inputs, mode)
    delta = psd.invert(matrices, goal, base)
    # Where the map depends on the vertex itself (DQS Pivot with scaled bones:
    # the translation follows the point), refine: p += A^-1 (goal - f(p)). The
    # linear part A does not depend on the point, so this converges at once.
    pose, to_armature = inputs.pose, inputs.object_to_armature
    from_armature = np.linalg.inv(to_armature)
    linear = matrices[:, :, :3].astype(np.float64)
    diag = float(np.linalg.norm(mesh_skin.rest.max(0) - mesh_skin.rest.min(0))) or 1.0
    for _ in range(8):
        moved = mesh_skin.skin.deform(s.method, pose, to_armature, from_armature,
                                   rest_positions=(base + delta).astype(np.float32),
                                   dqs_scale=mode)
        residual = goal - moved
        if np.abs(residual).max() < 1e-7 * diag:
            break
        delta = delta + np.linalg.solve(linear, residual[..., None])[..., 0].astype(np.float32)
    delta = delta / weight
    key.data.foreach_set("co", (basis + delta).reshape(-1))
    correctives.changed(obj)
    live.request_update(obj)
    return entry


def _unique_name(obj, base):
    names = {c.name for c in obj.skinkit.correctives}
    if base not in names:
        return base
    i = 2
    while "%s.%03d" % (base, i) in names:
        i += 1
    return "%s.%03d" % (base, i)


class SKINKIT_OT_add_corrective(bpy.types.Operator):
    """Make a corrective for the current pose from a mesh with the same vertices whose positions are the wanted posed shape"""
    bl_idname = "skinkit.add_corrective"
    bl_label = "Add Corrective"
    bl_options = {'REGISTER', 'UNDO'}

    target_object: bpy.props.StringProperty(name="Target", description="The sculpted posed shape")
    name: bpy.props.StringProperty(
        name="Name", default="",
        description="The corrective's name in the list (empty: 'Corrective', numbered); an "
                    "existing corrective of that name is replaced")
    drivers: bpy.props.StringProperty(
        name="Drivers", default="",
        description="Comma-separated driver bones (default: the bones posed away from rest)")

    @classmethod
    def poll(cls, context):
        return _bound_mesh(context) is not None

    def execute(self, context):
        obj = _bound_mesh(context)
        target = bpy.data.objects.get(self.target_object)
        if target is None:
            self.report({'ERROR'}, "No object named '%s'" % self.target_object)
            return {'CANCELLED'}
        drivers = [d.strip() for d in self.drivers.split(",") if d.strip()] or None
        name = self.name or _unique_name(obj, "Corrective")
        try:
            add_corrective(obj, target, name, drivers)
        except UserError as e:
            self.report({'ERROR'}, str(e))
            return {'CANCELLED'}
        self.report({'INFO'}, "Corrective '%s' made for this pose" % name)
        return {'FINISHED'}


class SKINKIT_OT_corrective_sculpt(bpy.types.Operator):
    """Make a posed copy of the mesh to sculpt the correction on (then press Apply)"""
    bl_idname = "skinkit.corrective_sculpt"
    bl_label = "Sculpt Corrective"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        obj = context.object
        return (obj is not None and obj.type == 'MESH' and obj.skinkit.bound
                and obj.skinkit.corrective_sculpt is None)

    def execute(self, context):
        obj = context.object
        depsgraph = context.evaluated_depsgraph_get()
        mesh = bpy.data.meshes.new_from_object(obj.evaluated_get(depsgraph))
        copy = bpy.data.objects.new(obj.name + " (Corrective Sculpt)", mesh)
        for collection in obj.users_collection:
            collection.objects.link(copy)
        copy.matrix_world = obj.matrix_world.copy()
        start = compat.float_vector_attribute(mesh, _START)
        start.data.foreach_set("vector", rest_positions(mesh).reshape(-1))
        obj.skinkit.corrective_sculpt = copy
        _select_only(context, copy)
        self.report({'INFO'}, "Sculpt '%s', then Apply (its SkinKit panel or the 3D view's "
                    "header)" % copy.name)
        return {'FINISHED'}

    def invoke(self, context, event):
        # From a click: straight into Sculpt Mode on the copy.
        result = self.execute(context)
        if result == {'FINISHED'} and context.object is not None:
            bpy.ops.object.mode_set(mode='SCULPT')
        return result


class SKINKIT_OT_corrective_apply(bpy.types.Operator):
    """Turn the sculpted copy into a corrective for the current pose and remove the copy"""
    bl_idname = "skinkit.corrective_apply"
    bl_label = "Apply Corrective"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        obj = _bound_mesh(context)
        return obj is not None and obj.skinkit.corrective_sculpt is not None

    def execute(self, context):
        obj = _bound_mesh(context)
        copy = obj.skinkit.corrective_sculpt
        if copy.mode != 'OBJECT':
            bpy.ops.object.mode_set(mode='OBJECT')
        if not _sculpted(copy):
            self.report({'ERROR'}, "Nothing is sculpted on '%s' yet: sculpt it first, or "
                        "Cancel" % copy.name)
            return {'CANCELLED'}
        name = obj.skinkit.corrective_editing or _unique_name(obj, "Corrective")
        editing = obj.skinkit.corrective_editing
        drivers = ([d.name for d in obj.skinkit.correctives[editing].drivers]
                   if editing and editing in obj.skinkit.correctives else None)
        try:
            add_corrective(obj, copy, name, drivers)
        except UserError as e:
            self.report({'ERROR'}, str(e))
            return {'CANCELLED'}
        _object_mode(context)
        _remove_copy(obj)
        _select_only(context, obj)
        self.report({'INFO'}, "Corrective '%s' applied" % name)
        return {'FINISHED'}


class SKINKIT_OT_corrective_cancel(bpy.types.Operator):
    """Delete the sculpt copy without making a corrective, and select the mesh again"""
    bl_idname = "skinkit.corrective_cancel"
    bl_label = "Cancel"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        obj = _bound_mesh(context)
        return obj is not None and obj.skinkit.corrective_sculpt is not None

    def execute(self, context):
        obj = _bound_mesh(context)
        _object_mode(context)
        name = obj.skinkit.corrective_sculpt.name
        _remove_copy(obj)
        _select_only(context, obj)
        self.report({'INFO'}, "Sculpt '%s' deleted, no corrective made" % name)
        return {'FINISHED'}


class SKINKIT_OT_corrective_back(bpy.types.Operator):
    """Select the rigged mesh again, keeping the sculpt copy to come back to (Apply and Cancel are then in the mesh's SkinKit panel)"""
    bl_idname = "skinkit.corrective_back"
    bl_label = "Back to Rig"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        return sculpt_source(context, context.object) is not None

    def execute(self, context):
        _select_only(context, sculpt_source(context, context.object))
        return {'FINISHED'}


class SKINKIT_OT_corrective_resume(bpy.types.Operator):
    """Select the sculpt copy again and go on sculpting it"""
    bl_idname = "skinkit.corrective_resume"
    bl_label = "Sculpt"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        obj = context.object
        return (obj is not None and obj.type == 'MESH' and obj.skinkit.bound
                and obj.skinkit.corrective_sculpt is not None)

    def execute(self, context):
        _select_only(context, context.object.skinkit.corrective_sculpt)
        return {'FINISHED'}

    def invoke(self, context, event):
        self.execute(context)
        bpy.ops.object.mode_set(mode='SCULPT')
        return {'FINISHED'}


def _active(obj):
    s = obj.skinkit
    return s.correctives[s.corrective_active] if 0 <= s.corrective_active < len(s.correctives) \
        else None


def _has_active(context):
    obj = context.object
    return obj is not None and obj.type == 'MESH' and _active(obj) is not None


def _key_block(obj, entry):
    """The shape key holding entry's delta, or None."""
    keys = obj.data.shape_keys
    return keys.key_blocks.get(correctives.key_name(entry.name)) if keys else None


class SKINKIT_OT_corrective_edit(bpy.types.Operator):
    """Pose the rig as the corrective's sample pose and make a copy to sculpt it again"""
    bl_idname = "skinkit.corrective_edit"
    bl_label = "Edit Corrective"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        obj = context.object
        return (obj is not None and obj.type == 'MESH' and obj.skinkit.bound
                and _active(obj) is not None and obj.skinkit.corrective_sculpt is None)

    def execute(self, context):
        obj = context.object
        entry = _active(obj)
        arm = obj.skinkit.armature
        for d in entry.drivers:
            pb = arm.pose.bones.get(d.name)
            if pb is not None:
                pb.rotation_mode = 'QUATERNION'
                pb.rotation_quaternion = d.rotation
        context.view_layer.update()
        obj.skinkit.corrective_editing = entry.name
        return bpy.ops.skinkit.corrective_sculpt()


class SKINKIT_OT_corrective_remove(bpy.types.Operator):
    """Remove the selected corrective and its shape key"""
    bl_idname = "skinkit.corrective_remove"
    bl_label = "Remove Corrective"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        return _has_active(context)

    def execute(self, context):
        obj = context.object
        s = obj.skinkit
        block = _key_block(obj, _active(obj))
        if block is not None:
            obj.shape_key_remove(block)
        s.correctives.remove(s.corrective_active)
        s.corrective_active = max(0, s.corrective_active - 1)
        correctives.changed(obj)
        live.request_update(obj)
        return {'FINISHED'}


class SKINKIT_OT_corrective_mirror(bpy.types.Operator):
    """Make the left/right mirror of the selected corrective (mirrored drivers, pose and shape across local X)"""
    bl_idname = "skinkit.corrective_mirror"
    bl_label = "Mirror Corrective"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        return _has_active(context)

    def execute(self, context):
        obj = context.object
        s = obj.skinkit
        entry = _active(obj)
        mesh = obj.data
        block = _key_block(obj, entry)
        if block is None:
            self.report({'ERROR'}, "The shape key of '%s' is missing" % entry.name)
            return {'CANCELLED'}
        count = len(mesh.vertices)
        basis = rest_positions(mesh)
        co = np.empty(count * 3, dtype=np.float32)
        block.data.foreach_get("co", co)
        delta = co.reshape(-1, 3) - basis
        partner = mirror_partners(basis)
        if (partner < 0).mean() > 0.05:
            self.report({'ERROR'}, "'%s' is not symmetric across its local X (%d%% of the "
                        "vertices have no mirror)" % (obj.name, 100 * (partner < 0).mean()))
            return {'CANCELLED'}
        mirrored = np.zeros_like(delta)
        has = partner >= 0
        mirrored[partner[has]] = delta[has] * np.array([-1.0, 1.0, 1.0], dtype=np.float32)
        name = _unique_name(obj, mirror_name(entry.name) if mirror_name(entry.name) != entry.name
                            else entry.name + ".mirror")
        new = s.correctives.add()
        new.name = name
        new.kernel, new.radius, new.reader = entry.kernel, entry.radius, entry.reader
        for d in entry.drivers:
            m = new.drivers.add()
            m.name = mirror_name(d.name)
            w, x, y, z = d.rotation
            m.rotation = (w, x, -y, -z)  # reflected across the YZ plane of the bone
        k = obj.shape_key_add(name=correctives.key_name(name), from_mix=False)
        k.mute = True
        k.data.foreach_set("co", (basis + mirrored).reshape(-1))
        correctives.changed(obj)
        s.corrective_active = len(s.correctives) - 1
        live.request_update(obj)
        self.report({'INFO'}, "Mirrored '%s' to '%s'" % (entry.name, name))
        return {'FINISHED'}


class SKINKIT_UL_correctives(bpy.types.UIList):
    def draw_item(self, context, layout, data, item, icon, active_data, active_propname):
        row = layout.row(align=True)
        row.prop(item, "name", text="", emboss=False)
        row.prop(item, "mute", text="", icon='HIDE_ON' if item.mute else 'HIDE_OFF', emboss=False)


class SKINKIT_PT_correctives(SkinKitSubPanel, bpy.types.Panel):
    bl_label = "Correctives"
    bl_idname = "SKINKIT_PT_correctives"

    def draw(self, context):
        layout = self.layout
        obj = context.object
        s = obj.skinkit
        row = layout.row()
        row.template_list("SKINKIT_UL_correctives", "", s, "correctives", s, "corrective_active",
                          rows=3)
        col = row.column(align=True)
        col.operator("skinkit.corrective_remove", icon='REMOVE', text="")
        col.operator("skinkit.corrective_mirror", icon='MOD_MIRROR', text="")
        if s.corrective_sculpt is None:
            row = layout.row(align=True)
            row.operator("skinkit.corrective_sculpt", icon='SCULPTMODE_HLT', text="Sculpt Pose")
            row.operator("skinkit.corrective_edit", icon='GREASEPENCIL', text="Edit")
        if 0 <= s.corrective_active < len(s.correctives):
            c = s.correctives[s.corrective_active]
            col = layout.column()
            col.use_property_split = True
            col.use_property_decorate = False
            col.prop(c, "kernel")
            sub = col.column()
            sub.active = c.kernel != 'THIN_PLATE'
            sub.prop(c, "radius")
            if c.radius == 0 and c.kernel != 'THIN_PLATE':
                sub.label(text="0: from the sculpted poses")
            col.prop(c, "reader")
            compat.note(layout, context, "Drivers: " + (", ".join(d.name for d in c.drivers)
                                                        or "none"), 'BONE_DATA', box=False)


def draw_pending(layout, context, obj):
    """On the rigged mesh while its sculpt copy waits: what to do next."""
    copy = obj.skinkit.corrective_sculpt
    if copy is None:
        return
    compat.note(layout, context, "'%s' waits to become a corrective." % copy.name,
                'SCULPTMODE_HLT')
    row = layout.row(align=True)
    row.operator("skinkit.corrective_apply", icon='CHECKMARK', text="Apply")
    row.operator("skinkit.corrective_cancel", icon='X', text="Cancel")
    row.operator("skinkit.corrective_resume", icon='SCULPTMODE_HLT', text="Sculpt")


class SKINKIT_PT_corrective_sculpt(bpy.types.Panel):
    """The sculpt copy's own panel: Apply, Cancel, Back to Rig"""
    bl_label = "SkinKit Corrective"
    bl_idname = "SKINKIT_PT_corrective_sculpt"
    bl_space_type = 'PROPERTIES'
    bl_region_type = 'WINDOW'
    bl_context = "modifier"

    @classmethod
    def poll(cls, context):
        return sculpt_source(context, context.object) is not None

    def draw(self, context):
        layout = self.layout
        source = sculpt_source(context, context.object)
        editing = source.skinkit.corrective_editing
        compat.note(layout, context, "Sculpt this copy of '%s' as it should look in this pose, "
                    "then Apply: %s." % (source.name, "'%s' is replaced" % editing if editing
                                         else "a new corrective is made"), 'INFO')
        draw_sculpt_buttons(layout)


def draw_sculpt_buttons(layout):
    col = layout.column(align=True)
    col.operator("skinkit.corrective_apply", icon='CHECKMARK', text="Apply")
    row = col.row(align=True)
    row.operator("skinkit.corrective_cancel", icon='X', text="Cancel")
    row.operator("skinkit.corrective_back", icon='LOOP_BACK', text="Back to Rig")


def draw_view3d_header(self, context):
    """In the 3D view's header while the sculpt copy is active."""
    if sculpt_source(context, context.object) is None:
        return
    row = self.layout.row(align=True)
    row.operator("skinkit.corrective_apply", icon='CHECKMARK', text="Apply Corrective")
    row.operator("skinkit.corrective_cancel", icon='X', text="Cancel")
    row.operator("skinkit.corrective_back", icon='LOOP_BACK', text="Back to Rig")


CLASSES = (SKINKIT_UL_correctives, SKINKIT_PT_corrective_sculpt, SKINKIT_PT_correctives,
           SKINKIT_OT_add_corrective, SKINKIT_OT_corrective_sculpt, SKINKIT_OT_corrective_apply,
           SKINKIT_OT_corrective_cancel, SKINKIT_OT_corrective_back,
           SKINKIT_OT_corrective_resume, SKINKIT_OT_corrective_edit,
           SKINKIT_OT_corrective_remove, SKINKIT_OT_corrective_mirror)

_register_classes, _unregister_classes = bpy.utils.register_classes_factory(CLASSES)


def register():
    _register_classes()
    bpy.types.VIEW3D_MT_editor_menus.append(draw_view3d_header)


def unregister():
    bpy.types.VIEW3D_MT_editor_menus.remove(draw_view3d_header)
    _unregister_classes()
