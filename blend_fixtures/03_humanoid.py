"""Fixture 03: small humanoid with Blender automatic (bone heat) weights.

Mesh "Body": ONE connected, closed, outward-oriented surface, made from
overlapping primitives (ellipsoids and capsules for pelvis, abdomen, chest,
neck, head, arms, hands, legs, feet; T-pose, facing -Y, Z up, ~1.8 units
tall) that are fused with a voxel Remesh modifier plus a light Smooth
modifier, both applied (via bpy.data.meshes.new_from_object).

Armature "Armature" (13 deform bones):
  Hips (root) -> Spine -> Chest -> Neck -> Head (connected chain),
  Chest -> UpperArm.L -> Forearm.L, Chest -> UpperArm.R -> Forearm.R,
  Hips -> Thigh.L -> Shin.L, Hips -> Thigh.R -> Shin.R
  (upper arms / thighs not connected to their parent, forearms / shins
  connected).
Weights come from bpy.ops.object.parent_set(type='ARMATURE_AUTO'); the script
fails if any vertex is left without a weight.

Animation, frames 1..40 (every frame keyed): one walk cycle: thighs swing
+-30 deg, knees flex 5..45 deg, arms lowered 50 deg and swinging +-25 deg,
elbows 10..30 deg, spine / chest twist +-5 deg, Hips walks 1.2 units towards
-Y (the character's forward) and bobs 3 cm.  All joint rotations < 60 deg.

Run:  blender -b --factory-startup -noaudio --python-exit-code 1 \
          --python blend_fixtures/03_humanoid.py
Writes 03_humanoid.blend next to this script.
"""

import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import bpy  # noqa: E402  (before bmesh: needed when bpy is a Python module)
import bmesh  # noqa: E402
from mathutils import Matrix, Quaternion, Vector  # noqa: E402

import fixture_util as fu  # noqa: E402

FRAME_START, FRAME_END = 1, 40
VOXEL_SIZE = 0.02
WALK_DISTANCE = 1.2
BOB = 0.03


# ---------------------------------------------------------------------------
# Body primitives
# ---------------------------------------------------------------------------

def add_ellipsoid(bm, centre, radii, u=24, v=12):
    mat = Matrix.Translation(centre) @ Matrix.Diagonal((*radii, 1.0))
    bmesh.ops.create_uvsphere(bm, u_segments=u, v_segments=v, radius=1.0, matrix=mat)


def add_capsule(bm, p0, p1, radius, segments=16):
    """Cylinder from p0 to p1 with spheres at both ends (all closed)."""
    p0, p1 = Vector(p0), Vector(p1)
    axis = p1 - p0
    rot = axis.to_track_quat('Z', 'Y').to_matrix().to_4x4()
    mat = Matrix.Translation((p0 + p1) * 0.5) @ rot
    bmesh.ops.create_cone(bm, cap_ends=True, cap_tris=False, segments=segments,
                          radius1=radius, radius2=radius, depth=axis.length, matrix=mat)
    for p in (p0, p1):
        add_ellipsoid(bm, p, (radius, radius, radius), u=segments, v=segments // 2)


def build_parts_mesh():
    bm = bmesh.new()
    # Trunk and head.
    add_ellipsoid(bm, (0.0, 0.0, 0.95), (0.17, 0.11, 0.13))   # pelvis
    add_ellipsoid(bm, (0.0, 0.0, 1.14), (0.15, 0.10, 0.16))   # abdomen
    add_ellipsoid(bm, (0.0, 0.0, 1.32), (0.19, 0.12, 0.16))   # chest
    add_capsule(bm, (0.0, 0.0, 1.42), (0.0, 0.0, 1.58), 0.05)  # neck
    add_ellipsoid(bm, (0.0, -0.01, 1.68), (0.095, 0.11, 0.12))  # head
    for side in (1.0, -1.0):
        # Arms (T-pose) and hands.
        add_capsule(bm, (side * 0.12, 0.0, 1.40), (side * 0.45, 0.0, 1.40), 0.05)
        add_capsule(bm, (side * 0.45, 0.0, 1.40), (side * 0.70, 0.0, 1.40), 0.042)
        add_ellipsoid(bm, (side * 0.77, 0.0, 1.40), (0.06, 0.025, 0.04))
        # Legs and feet.
        add_capsule(bm, (side * 0.10, 0.0, 0.92), (side * 0.10, 0.0, 0.50), 0.07)
        add_capsule(bm, (side * 0.10, 0.0, 0.50), (side * 0.10, 0.0, 0.08), 0.052)
        add_ellipsoid(bm, (side * 0.10, -0.05, 0.04), (0.045, 0.11, 0.04))
    bmesh.ops.recalc_face_normals(bm, faces=bm.faces)
    me = bpy.data.meshes.new("BodyParts")
    bm.to_mesh(me)
    bm.free()
    return me


def build_body(scene):
    parts = fu.new_object("BodyParts", build_parts_mesh(), scene)
    rm = parts.modifiers.new(name="Remesh", type='REMESH')
    rm.mode = 'VOXEL'
    rm.voxel_size = VOXEL_SIZE
    rm.adaptivity = 0.0
    rm.use_smooth_shade = True
    sm = parts.modifiers.new(name="Smooth", type='SMOOTH')
    sm.factor = 0.5
    sm.iterations = 4
    bpy.context.view_layer.update()
    depsgraph = bpy.context.evaluated_depsgraph_get()
    me = bpy.data.meshes.new_from_object(parts.evaluated_get(depsgraph),
                                         preserve_all_data_layers=False, depsgraph=depsgraph)
    me.name = "Body"
    old = parts.data
    bpy.data.objects.remove(parts)
    bpy.data.meshes.remove(old)
    bpy.context.view_layer.update()
    me.validate(verbose=True)
    me.update()
    body = fu.new_object("Body", me, scene)
    if fu.boundary_edge_count(me) != 0:
        raise RuntimeError("Body mesh is not closed")
    if fu.signed_volume(me) <= 0.0:
        raise RuntimeError("Body mesh is not outward oriented")
    return body


# ---------------------------------------------------------------------------
# Armature
# ---------------------------------------------------------------------------

BONES = [
    dict(name="Hips", head=(0, 0, 0.92), tail=(0, 0, 1.05)),
    dict(name="Spine", head=(0, 0, 1.05), tail=(0, 0, 1.22), parent="Hips", connected=True),
    dict(name="Chest", head=(0, 0, 1.22), tail=(0, 0, 1.42), parent="Spine", connected=True),
    dict(name="Neck", head=(0, 0, 1.42), tail=(0, 0, 1.56), parent="Chest", connected=True),
    dict(name="Head", head=(0, 0, 1.56), tail=(0, 0, 1.78), parent="Neck", connected=True),
    dict(name="UpperArm.L", head=(0.15, 0, 1.40), tail=(0.45, 0, 1.40), parent="Chest"),
    dict(name="Forearm.L", head=(0.45, 0, 1.40), tail=(0.74, 0, 1.40), parent="UpperArm.L",
         connected=True),
    dict(name="UpperArm.R", head=(-0.15, 0, 1.40), tail=(-0.45, 0, 1.40), parent="Chest"),
    dict(name="Forearm.R", head=(-0.45, 0, 1.40), tail=(-0.74, 0, 1.40), parent="UpperArm.R",
         connected=True),
    dict(name="Thigh.L", head=(0.10, 0, 0.92), tail=(0.10, 0, 0.50), parent="Hips"),
    dict(name="Shin.L", head=(0.10, 0, 0.50), tail=(0.10, 0, 0.08), parent="Thigh.L",
         connected=True),
    dict(name="Thigh.R", head=(-0.10, 0, 0.92), tail=(-0.10, 0, 0.50), parent="Hips"),
    dict(name="Shin.R", head=(-0.10, 0, 0.50), tail=(-0.10, 0, 0.08), parent="Thigh.R",
         connected=True),
]


def auto_weights(body, arm_obj):
    fu.set_active(arm_obj)
    body.select_set(True)
    result = bpy.ops.object.parent_set(type='ARMATURE_AUTO')
    if 'FINISHED' not in result:
        raise RuntimeError("parent_set(ARMATURE_AUTO) failed: %r" % (result,))
    unweighted = [v.index for v in body.data.vertices
                  if not any(g.weight > 0.0 for g in v.groups)]
    if unweighted:
        raise RuntimeError("bone heat left %d vertices without weights" % len(unweighted))
    used = {body.vertex_groups[g.group].name
            for v in body.data.vertices for g in v.groups if g.weight > 0.0}
    missing = [b["name"] for b in BONES if b["name"] not in used]
    if missing:
        raise RuntimeError("bones without any weight: %s" % missing)
    fu.add_armature_modifier(body, arm_obj)


# ---------------------------------------------------------------------------
# Walk cycle
# ---------------------------------------------------------------------------

def q_axis(axis, deg):
    return Quaternion(Vector(axis).normalized(), math.radians(deg))


def walk(arm_obj):
    bones = arm_obj.data.bones
    X, Y, Z = (1, 0, 0), (0, 1, 0), (0, 0, 1)

    def local(name, q_arm):
        return fu.armature_quat_to_bone_local(bones[name], q_arm)

    n = FRAME_END - FRAME_START + 1  # period: frame_end + 1 == frame_start
    for f in range(FRAME_START, FRAME_END + 1):
        t = (f - FRAME_START) / n
        ph = 2.0 * math.pi * t
        s = math.sin(ph)
        rot = {}
        # Legs: negative rotation about +X swings the foot forward (-Y).
        rot["Thigh.L"] = local("Thigh.L", q_axis(X, -30.0 * s))
        rot["Thigh.R"] = local("Thigh.R", q_axis(X, 30.0 * s))
        rot["Shin.L"] = local("Shin.L", q_axis(X, 25.0 + 20.0 * math.sin(ph - 1.0)))
        rot["Shin.R"] = local("Shin.R", q_axis(X, 25.0 + 20.0 * math.sin(ph - 1.0 + math.pi)))
        # Arms: lowered 50 deg from the T-pose, swinging opposite to the legs.
        rot["UpperArm.L"] = local("UpperArm.L", q_axis(X, 25.0 * s) @ q_axis(Y, 50.0))
        rot["UpperArm.R"] = local("UpperArm.R", q_axis(X, -25.0 * s) @ q_axis(Y, -50.0))
        rot["Forearm.L"] = local("Forearm.L", q_axis(Z, -(20.0 - 10.0 * s)))
        rot["Forearm.R"] = local("Forearm.R", q_axis(Z, 20.0 + 10.0 * s))
        # Trunk: hips sway, spine / chest counter-twist, head stabilises.
        rot["Hips"] = local("Hips", q_axis(Z, 4.0 * s))
        rot["Spine"] = local("Spine", q_axis(Z, -5.0 * s))
        rot["Chest"] = local("Chest", q_axis(Z, -5.0 * s))
        rot["Neck"] = local("Neck", q_axis(Z, 3.0 * s))
        rot["Head"] = local("Head", q_axis(Z, 3.0 * s))
        # Hips translation (armature space -> Hips rest frame).
        offset = Vector((0.0, -WALK_DISTANCE * t, -BOB * 0.5 * (1.0 - math.cos(2.0 * ph))))
        loc = {"Hips": fu.armature_vec_to_bone_local(bones["Hips"], offset)}
        fu.key_pose(arm_obj, f, rotations=rot, locations=loc)


def main():
    scene = fu.reset_scene()
    fu.setup_scene_timing(scene, FRAME_START, FRAME_END)

    body = build_body(scene)
    arm_obj = fu.new_armature_object(scene)
    fu.build_bones(arm_obj, BONES)
    auto_weights(body, arm_obj)
    walk(arm_obj)

    fu.save_blend(fu.output_path(__file__, "03_humanoid.blend"))


if __name__ == "__main__":
    main()
