"""Fixture 04: "messy" rig exercising the Armature modifier's edge rules.

Mesh object "Messy": closed tube along local +Z, z in [0, 3], radius 0.3,
16 segments, 36 vertex rings, triangle-fan caps.  NOT parented to the
armature; location (3, -2, 1), rotation_euler (0.2, -0.1, 0.3) XYZ,
scale (1.0, 1.7, 0.6).  It is not animated.

Armature object "Armature": location (-1, 2, 0.5), rotation_euler
(0.1, 0.3, -0.2) XYZ, scale (0.8, 1.2, 1.0) at frame 1, and its object
location / rotation_euler are keyed on every frame 1..30 (it drifts and
turns; the scale stays constant).  Bone heads/tails are the world-space
points on the tube axis mapped through the inverse of the armature's
frame-1 matrix_world, so the bones sit inside the mesh in world space.

Bones (all rotation_mode QUATERNION, every frame keyed):
  "Root" (deform)  tube z 0.15 -> 1.10, no parent, not animated
  "Mid"  (deform)  tube z 1.10 -> 2.00, parent Root, connected, 0 -> 70 deg
  "Tip"  (deform)  tube z 2.00 -> 2.85, parent Mid, connected,  0 -> 90 deg
  "Control" (use_deform=False) tube (0.12, 0, 1.2) -> (0.12, 0, 1.9), no
           parent, 0 -> 170 deg.

Vertex groups (created in this order, deliberately not bone order):
  "Ghost"   - matches no bone; 0.6 on every vertex with z < 1.6, 0.9 on the
              static bottom vertices.  Must be ignored.
  "Tip", "Root", "Mid" - deform weights: three overlapping normalised hat
              functions of z (centres 0.6 / 1.55 / 2.5, half-width 1.4), so
              vertices with 1.1 < z < 2.0 have 3 influences.  A few vertices
              (28) are scaled to a total of 0.5, and a few (10) by 1.5 with
              each weight clamped to 1 (totals 1.14 .. 1.5).
  "Control" - non-deform bone's group, must be ignored: 0.8 on vertices with
              local x > 0 and 1.0 < z < 2.2 (they also have deform weights),
              and 0.7 on every other static bottom vertex.
Static vertices: the two lowest rings (z = 0 and z = 3/35) and the bottom
centre have ONLY "Ghost"/"Control" weights, so they must stay at rest.

Run:  blender -b --factory-startup -noaudio --python-exit-code 1 \
          --python blend_fixtures/04_messy_rig.py
Writes 04_messy_rig.blend next to this script.
"""

import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import bpy  # noqa: E402
from mathutils import Vector  # noqa: E402

import fixture_util as fu  # noqa: E402

FRAME_START, FRAME_END = 1, 30
LENGTH, RADIUS, SEGMENTS, RINGS = 3.0, 0.3, 16, 36

MESH_LOC, MESH_ROT, MESH_SCALE = (3.0, -2.0, 1.0), (0.2, -0.1, 0.3), (1.0, 1.7, 0.6)
ARM_LOC, ARM_ROT, ARM_SCALE = (-1.0, 2.0, 0.5), (0.1, 0.3, -0.2), (0.8, 1.2, 1.0)
# Armature object drift over the range (added to the frame-1 values).
ARM_LOC_DELTA, ARM_ROT_DELTA = (0.4, -0.25, 0.3), (0.2, -0.1, 0.25)

STATIC_Z = 0.1          # vertices below this have only Ghost/Control weights
HAT_CENTRES = {"Root": 0.6, "Mid": 1.55, "Tip": 2.5}
HAT_HALF_WIDTH = 1.4


def main():
    scene = fu.reset_scene()
    fu.setup_scene_timing(scene, FRAME_START, FRAME_END)

    # Object transforms first, so world <-> armature space is known.
    verts, faces, axial = fu.capped_tube_geometry(LENGTH, RADIUS, SEGMENTS, RINGS, axis='Z')
    mesh_obj = fu.new_object("Messy", fu.mesh_from_geometry("Messy", verts, faces))
    mesh_obj.rotation_mode = 'XYZ'
    mesh_obj.location = MESH_LOC
    mesh_obj.rotation_euler = MESH_ROT
    mesh_obj.scale = MESH_SCALE

    arm_obj = fu.new_armature_object(scene)
    arm_obj.rotation_mode = 'XYZ'
    arm_obj.location = ARM_LOC
    arm_obj.rotation_euler = ARM_ROT
    arm_obj.scale = ARM_SCALE
    bpy.context.view_layer.update()

    mesh_world = mesh_obj.matrix_world.copy()
    arm_world_inv = arm_obj.matrix_world.inverted()

    def arm_space(p_mesh_local):
        """Mesh-local point -> world -> armature space."""
        return tuple(arm_world_inv @ (mesh_world @ Vector(p_mesh_local)))

    fu.build_bones(arm_obj, [
        dict(name="Root", head=arm_space((0, 0, 0.15)), tail=arm_space((0, 0, 1.10))),
        dict(name="Mid", head=arm_space((0, 0, 1.10)), tail=arm_space((0, 0, 2.00)),
             parent="Root", connected=True),
        dict(name="Tip", head=arm_space((0, 0, 2.00)), tail=arm_space((0, 0, 2.85)),
             parent="Mid", connected=True),
        dict(name="Control", head=arm_space((0.12, 0, 1.2)), tail=arm_space((0.12, 0, 1.9)),
             deform=False),
    ])

    co = [Vector(v) for v in verts]

    def weights(vi):
        z = axial[vi]
        w = {}
        if z < STATIC_Z:
            # Static: only groups the modifier must ignore.
            w["Ghost"] = 0.9
            is_centre = vi >= RINGS * SEGMENTS
            if is_centre or (vi % SEGMENTS) % 2 == 0:
                w["Control"] = 0.7
            return w
        if z < 1.6:
            w["Ghost"] = 0.6
        if co[vi].x > 1e-6 and 1.0 < z < 2.2:
            w["Control"] = 0.8
        hats = {b: max(0.0, 1.0 - abs(z - c) / HAT_HALF_WIDTH) for b, c in HAT_CENTRES.items()}
        total = sum(hats.values())
        scale = 1.0
        if vi < RINGS * SEGMENTS:
            ring, seg = divmod(vi, SEGMENTS)
            if ring % 5 == 2 and seg % 4 == 1:
                scale = 0.5       # weights sum to 0.5
            elif ring % 7 == 3 and seg % 8 == 6:
                scale = 1.5       # weights sum to 1.5
        for b, h in hats.items():
            if h > 0.0:
                w[b] = min(1.0, scale * h / total)  # vertex weights live in [0, 1]
        return w

    fu.assign_weights(mesh_obj, ["Ghost", "Tip", "Control", "Root", "Mid"], weights)
    fu.add_armature_modifier(mesh_obj, arm_obj)  # no parenting on purpose

    n = FRAME_END - FRAME_START
    for f in range(FRAME_START, FRAME_END + 1):
        t = (f - FRAME_START) / n
        fu.key_pose(arm_obj, f, rotations={
            "Root": fu.axis_angle_quat((1, 0, 0), 0.0),
            "Mid": fu.axis_angle_quat((1.0, 0.0, 0.3), 70.0 * t),
            "Tip": fu.axis_angle_quat((1.0, 0.4, 0.0), 90.0 * t),
            "Control": fu.axis_angle_quat((0.3, 1.0, 0.5), 170.0 * t),
        })
        # Object-level animation of the armature (mesh object stays put).
        s = math.sin(0.5 * math.pi * t)
        arm_obj.location = [a + s * d for a, d in zip(ARM_LOC, ARM_LOC_DELTA)]
        arm_obj.rotation_euler = [a + t * d for a, d in zip(ARM_ROT, ARM_ROT_DELTA)]
        arm_obj.keyframe_insert(data_path="location", frame=f)
        arm_obj.keyframe_insert(data_path="rotation_euler", frame=f)

    fu.save_blend(fu.output_path(__file__, "04_messy_rig.blend"))


if __name__ == "__main__":
    main()
