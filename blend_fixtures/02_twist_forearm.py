"""Fixture 02: forearm twist (the "candy wrapper" case).

Mesh "Forearm": closed cylinder along +Y, y in [0, 2], radius 0.2,
16 segments around, 40 vertex rings along, triangle-fan caps.
Bones: "Forearm" (0,0,0)->(0,1,0), "Wrist" (0,1,0)->(0,2,0) (parent Forearm,
connected).  Weights: Wrist = smoothstep(0.4, 1.6, y), Forearm = 1 - Wrist
(only non-zero weights written).
Animation, frames 1..24 (every frame keyed, linear in angle):
Wrist twists about its own Y axis (the bone axis) from 0 to 170 deg.
Linear blend skinning collapses the middle; dual quaternions keep volume.

Run:  blender -b --factory-startup -noaudio --python-exit-code 1 \
          --python blend_fixtures/02_twist_forearm.py
Writes 02_twist_forearm.blend next to this script.
"""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import fixture_util as fu  # noqa: E402

FRAME_START, FRAME_END = 1, 24
LENGTH, RADIUS, SEGMENTS, RINGS = 2.0, 0.2, 16, 40
TWIST_DEG = 170.0


def main():
    scene = fu.reset_scene()
    fu.setup_scene_timing(scene, FRAME_START, FRAME_END)

    arm_obj = fu.new_armature_object(scene)
    fu.build_bones(arm_obj, [
        dict(name="Forearm", head=(0, 0, 0), tail=(0, 1, 0)),
        dict(name="Wrist", head=(0, 1, 0), tail=(0, 2, 0), parent="Forearm", connected=True),
    ])

    verts, faces, axial = fu.capped_tube_geometry(LENGTH, RADIUS, SEGMENTS, RINGS, axis='Y')
    mesh_obj = fu.new_object("Forearm", fu.mesh_from_geometry("Forearm", verts, faces))
    mesh_obj.parent = arm_obj  # plain object parent, identity transforms

    def weights(vi):
        wrist = fu.smoothstep(0.4, 1.6, axial[vi])
        return {"Forearm": 1.0 - wrist, "Wrist": wrist}

    fu.assign_weights(mesh_obj, ["Forearm", "Wrist"], weights)
    fu.add_armature_modifier(mesh_obj, arm_obj)

    n = FRAME_END - FRAME_START
    for f in range(FRAME_START, FRAME_END + 1):
        t = (f - FRAME_START) / n
        fu.key_pose(arm_obj, f, rotations={
            "Wrist": fu.axis_angle_quat((0, 1, 0), TWIST_DEG * t),
        })

    fu.save_blend(fu.output_path(__file__, "02_twist_forearm.blend"))


if __name__ == "__main__":
    main()
