"""Shared helpers for the SkinKit .blend fixture scripts.

Every fixture script adds its own directory to ``sys.path`` and imports this
module.  Everything here is deterministic: no randomness, no dependence on the
current working directory, and no absolute paths are written anywhere.

Only stable bpy APIs are used (``Mesh.from_pydata``, edit bones, modifiers,
``keyframe_insert``) so the scripts also run on Blender 4.x / 5.x.
"""

import math
import os

import bpy
from mathutils import Matrix, Quaternion, Vector


# ---------------------------------------------------------------------------
# Scene / file handling
# ---------------------------------------------------------------------------

def reset_scene():
    """Start from a completely empty factory scene (no cube/camera/light)."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    return bpy.context.scene


def setup_scene_timing(scene, frame_start, frame_end, fps=24):
    scene.frame_start = frame_start
    scene.frame_end = frame_end
    scene.render.fps = fps
    scene.render.fps_base = 1.0
    scene.render.filepath = "//"  # relative; never a machine path
    scene.frame_set(frame_start)


def output_path(script_file, blend_name):
    """Path of ``blend_name`` next to the calling script."""
    return os.path.join(os.path.dirname(os.path.abspath(script_file)), blend_name)


def save_blend(filepath):
    scene = bpy.context.scene
    for obj in scene.objects:
        set_linear_interpolation(obj)
    scene.frame_set(scene.frame_start)
    # Remove orphan data-blocks so files stay small and free of leftovers.
    if hasattr(bpy.data, "orphans_purge"):
        bpy.data.orphans_purge(do_local_ids=True, do_linked_ids=True, do_recursive=True)
    # File browsers of the factory workspaces remember the user's home
    # directory; make them relative so no machine path lands in the file.
    for screen in bpy.data.screens:
        for area in screen.areas:
            for space in area.spaces:
                if space.type == 'FILE_BROWSER' and space.params is not None:
                    space.params.directory = b"//"
                    space.params.filename = ""
    # No "name.blend1" backup next to the fixture.
    bpy.context.preferences.filepaths.save_version = 0
    if os.path.exists(filepath):
        os.remove(filepath)
    bpy.ops.wm.save_as_mainfile(filepath=filepath, compress=True, relative_remap=False)
    print("SkinKit fixture written:", os.path.basename(filepath))


# ---------------------------------------------------------------------------
# Math helpers
# ---------------------------------------------------------------------------

def smoothstep(edge0, edge1, x):
    t = (x - edge0) / (edge1 - edge0)
    t = min(1.0, max(0.0, t))
    return t * t * (3.0 - 2.0 * t)


def linstep(edge0, edge1, x):
    t = (x - edge0) / (edge1 - edge0)
    return min(1.0, max(0.0, t))


def axis_angle_quat(axis, angle_deg):
    return Quaternion(Vector(axis).normalized(), math.radians(angle_deg))


def armature_axis_to_bone_local(bone, axis):
    """Express an armature-space (rest) direction in the bone's rest frame.

    A pose-bone rotation ``q`` about local axis ``a_local`` rotates about the
    armature-space axis ``R_rest @ a_local`` (for the bone's rest orientation
    ``R_rest``), so ``a_local = R_rest^-1 @ a``.
    """
    rest = bone.matrix_local.to_3x3()
    return (rest.inverted() @ Vector(axis)).normalized()


def armature_quat_to_bone_local(bone, quat):
    """Rotation given in armature (rest) space, expressed as a pose-bone
    rotation in the bone's rest frame: ``R_rest^-1 @ q @ R_rest``."""
    rest = bone.matrix_local.to_quaternion()
    return (rest.inverted() @ Quaternion(quat) @ rest).normalized()


def armature_vec_to_bone_local(bone, vec):
    """Armature-space (rest) translation expressed in the bone's rest frame
    (what ``pose_bone.location`` of a root bone means)."""
    rest = bone.matrix_local.to_3x3()
    return rest.inverted() @ Vector(vec)


# ---------------------------------------------------------------------------
# Mesh construction
# ---------------------------------------------------------------------------

# Rotations (proper, det = +1) that map the +Z construction axis onto the
# requested tube axis, so the outward orientation of faces is preserved.
_AXIS_FROM_Z = {
    'Z': Matrix.Identity(3),
    'Y': Matrix(((1.0, 0.0, 0.0), (0.0, 0.0, 1.0), (0.0, -1.0, 0.0))),  # (x,y,z)->(x,z,-y)
    'X': Matrix(((0.0, 0.0, 1.0), (0.0, 1.0, 0.0), (-1.0, 0.0, 0.0))),  # (x,y,z)->(z,y,-x)
}


def capped_tube_geometry(length, radius, segments, rings, axis='Z'):
    """Closed, outward-oriented capped cylinder.

    ``rings`` vertex rings are evenly spaced from 0 to ``length`` along
    ``axis``; each cap is a triangle fan around one centre vertex.

    Vertex order: ring 0 (segments verts), ring 1, ..., ring rings-1, then the
    bottom centre vertex, then the top centre vertex.

    Returns (verts, faces, axial) where ``axial[i]`` is the coordinate of
    vertex i along the tube axis.
    """
    rot = _AXIS_FROM_Z[axis]
    verts = []
    axial = []
    for i in range(rings):
        z = length * i / (rings - 1)
        for j in range(segments):
            t = 2.0 * math.pi * j / segments
            p = Vector((radius * math.cos(t), radius * math.sin(t), z))
            verts.append(tuple(rot @ p))
            axial.append(z)
    bottom = len(verts)
    verts.append(tuple(rot @ Vector((0.0, 0.0, 0.0))))
    axial.append(0.0)
    top = len(verts)
    verts.append(tuple(rot @ Vector((0.0, 0.0, length))))
    axial.append(length)

    def vid(i, j):
        return i * segments + (j % segments)

    faces = []
    # Side quads, counter-clockwise seen from outside -> outward normals.
    for i in range(rings - 1):
        for j in range(segments):
            faces.append((vid(i, j), vid(i, j + 1), vid(i + 1, j + 1), vid(i + 1, j)))
    # Bottom cap (normal -axis) and top cap (normal +axis) as triangle fans.
    for j in range(segments):
        faces.append((bottom, vid(0, j + 1), vid(0, j)))
    for j in range(segments):
        faces.append((top, vid(rings - 1, j), vid(rings - 1, j + 1)))
    return verts, faces, axial


def mesh_from_geometry(name, verts, faces, smooth=True):
    me = bpy.data.meshes.new(name)
    me.from_pydata(verts, [], faces)
    if smooth:
        me.polygons.foreach_set("use_smooth", [True] * len(me.polygons))
    me.validate(verbose=True)
    me.update()
    return me


def new_object(name, data, scene=None):
    scene = scene or bpy.context.scene
    obj = bpy.data.objects.new(name, data)
    scene.collection.objects.link(obj)
    return obj


def signed_volume(mesh, matrix=None):
    """Signed volume of a closed mesh (positive when outward oriented)."""
    m = matrix if matrix is not None else Matrix.Identity(4)
    co = [m @ v.co for v in mesh.vertices]
    vol = 0.0
    for p in mesh.polygons:
        idx = list(p.vertices)
        a = co[idx[0]]
        for k in range(1, len(idx) - 1):
            vol += a.dot(co[idx[k]].cross(co[idx[k + 1]])) / 6.0
    return vol


def boundary_edge_count(mesh):
    counts = {}
    for p in mesh.polygons:
        for ek in p.edge_keys:
            counts[ek] = counts.get(ek, 0) + 1
    return sum(1 for c in counts.values() if c != 2)


# ---------------------------------------------------------------------------
# Weights
# ---------------------------------------------------------------------------

def assign_weights(obj, group_names, weight_fn):
    """Create vertex groups (in the given order) and write only non-zero
    weights.  ``weight_fn(vertex_index) -> {group_name: weight}``."""
    groups = {}
    for name in group_names:
        groups[name] = obj.vertex_groups.new(name=name)
    for vi in range(len(obj.data.vertices)):
        for name, w in weight_fn(vi).items():
            if w > 0.0:
                groups[name].add([vi], float(w), 'REPLACE')
    return groups


# ---------------------------------------------------------------------------
# Armature construction and animation
# ---------------------------------------------------------------------------

def set_active(obj):
    view_layer = bpy.context.view_layer
    view_layer.update()  # resync after objects were added / removed (4.x+)
    for o in view_layer.objects:
        if o is not None:
            o.select_set(False)
    view_layer.objects.active = obj
    obj.select_set(True)


def new_armature_object(scene=None, name="Armature"):
    arm = bpy.data.armatures.new(name)
    obj = new_object(name, arm, scene)
    return obj


def build_bones(arm_obj, specs):
    """Create edit bones.

    ``specs``: list of dicts with keys name, head, tail (armature space),
    optional parent, connected (bool), roll (radians), deform (bool).
    """
    set_active(arm_obj)
    bpy.ops.object.mode_set(mode='EDIT')
    ebones = arm_obj.data.edit_bones
    for s in specs:
        eb = ebones.new(s["name"])
        eb.head = Vector(s["head"])
        eb.tail = Vector(s["tail"])
        eb.roll = s.get("roll", 0.0)
        eb.use_deform = s.get("deform", True)
        parent = s.get("parent")
        if parent:
            eb.parent = ebones[parent]
            eb.use_connect = s.get("connected", False)
    bpy.ops.object.mode_set(mode='OBJECT')
    for pb in arm_obj.pose.bones:
        pb.rotation_mode = 'QUATERNION'
        pb.rotation_quaternion = (1.0, 0.0, 0.0, 0.0)
        pb.location = (0.0, 0.0, 0.0)
        pb.scale = (1.0, 1.0, 1.0)
    return arm_obj


def add_armature_modifier(mesh_obj, arm_obj):
    """Exactly one Armature modifier named "Armature" with the fixture
    conventions (vertex groups on, envelopes off, preserve volume off)."""
    for m in list(mesh_obj.modifiers):
        if m.type == 'ARMATURE':
            mesh_obj.modifiers.remove(m)
    mod = mesh_obj.modifiers.new(name="Armature", type='ARMATURE')
    configure_armature_modifier(mod, arm_obj)
    return mod


def configure_armature_modifier(mod, arm_obj):
    mod.name = "Armature"
    mod.object = arm_obj
    mod.use_vertex_groups = True
    mod.use_bone_envelopes = False
    mod.use_deform_preserve_volume = False
    mod.use_multi_modifier = False
    mod.invert_vertex_group = False
    mod.vertex_group = ""


def key_pose(arm_obj, frame, rotations=None, locations=None):
    """Keyframe pose bones at ``frame``.

    rotations: {bone: Quaternion in bone-local space}
    locations: {bone: Vector in bone-local space}
    """
    for name, q in (rotations or {}).items():
        pb = arm_obj.pose.bones[name]
        q = Quaternion(q).normalized()
        pb.rotation_quaternion = q
        pb.keyframe_insert(data_path="rotation_quaternion", frame=frame, group=name)
    for name, v in (locations or {}).items():
        pb = arm_obj.pose.bones[name]
        pb.location = Vector(v)
        pb.keyframe_insert(data_path="location", frame=frame, group=name)



def iter_fcurves(id_block):
    """F-curves of an ID's active action, for both the legacy action API
    (Blender < 4.4) and layered actions / channel bags (4.4+, 5.x)."""
    ad = id_block.animation_data
    if ad is None or ad.action is None:
        return
    act = ad.action
    layers = getattr(act, "layers", None)
    if layers is not None and len(layers) > 0:
        slot = getattr(ad, "action_slot", None)
        for layer in layers:
            for strip in layer.strips:
                bag = strip.channelbag(slot) if slot is not None else None
                if bag is not None:
                    yield from bag.fcurves
    else:
        yield from act.fcurves


def set_linear_interpolation(id_block):
    """Every frame is keyed; linear interpolation makes sub-frame evaluation
    well defined too (keyframe_insert from Python ignores the preference)."""
    for fc in iter_fcurves(id_block):
        for kp in fc.keyframe_points:
            kp.interpolation = 'LINEAR'
        fc.update()
