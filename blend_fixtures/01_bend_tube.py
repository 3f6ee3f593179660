"""Fixture 01: a capped tube bent at the middle by a two-bone chain.

Mesh "Tube": closed cylinder along +Z, z in [0, 2], radius 0.25,
16 segments around, 32 vertex rings along, triangle-fan caps.
Bones: "Upper" (0,0,0)->(0,0,1), "Lower" (0,0,1)->(0,0,2) (parent Upper,
connected).  Weights: Lower = smoothstep(0.7, 1.3, z), Upper = 1 - Lower
(only non-zero weights written).
Animation, frames 1..24 (every frame keyed, linear in angle):
Lower rotates about its local X from 0 to 120 deg, Upper from 0 to 20 deg.

Run:  blender -b --factory-startup -noaudio --python-exit-code 1 \
          --python blend_fixtures/01_bend_tube.py
Writes 01_bend_tube.blend next to this script.
"""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import fixture_util as fu  # noqa: E402

FRAME_START, FRAME_END = 1, 24
LENGTH, RADIUS, SEGMENTS, RINGS = 2.0, 0.25, 16, 32


def main():
    scene = fu.reset_scene()
    fu.setup_scene_timing(scene, FRAME_START, FRAME_END)

    arm_obj = fu.new_armature_object(scene)
    fu.build_bones(arm_obj, [
        dict(name="Upper", head=(0, 0, 0), tail=(0, 0, 1)),
        dict(name="Lower", head=(0, 0, 1), tail=(0, 0, 2), parent="Upper", connected=True),
    ])

    verts, faces, axial = fu.capped_tube_geometry(LENGTH, RADIUS, SEGMENTS, RINGS, axis='Z')
    mesh_obj = fu.new_object("Tube", fu.mesh_from_geometry("Tube", verts, faces))
    mesh_obj.parent = arm_obj  # plain object parent, identity transforms

    def weights(vi):
        lower = fu.smoothstep(0.7, 1.3, axial[vi])
        return {"Upper": 1.0 - lower, "Lower": lower}

    fu.assign_weights(mesh_obj, ["Upper", "Lower"], weights)
    fu.add_armature_modifier(mesh_obj, arm_obj)

    n = FRAME_END - FRAME_START
    for f in range(FRAME_START, FRAME_END + 1):
        t = (f - FRAME_START) / n
        fu.key_pose(arm_obj, f, rotations={
            "Upper": fu.axis_angle_quat((1, 0, 0), 20.0 * t),
            "Lower": fu.axis_angle_quat((1, 0, 0), 120.0 * t),
        })

    fu.save_blend(fu.output_path(__file__, "01_bend_tube.blend"))


if __name__ == "__main__":
    main()
