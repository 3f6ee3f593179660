# SPDX-License-Identifier: GPL-3.0-or-later
"""Makes the farm test's shot: the open file (01_bend_tube: Tube) plus the
meshes of 02_twist_forearm (Forearm, renamed "Fore arm.L" so that its cache
name is cleaned) and 04_messy_rig (Messy), each with its own armature;
frames 1-24 at 30 fps.
usage: blender -b blend_fixtures/01_bend_tube.blend --factory-startup -noaudio
       --python-exit-code 1 --python tests/farm/make_shot.py -- OUT.blend"""

import os
import sys

import bpy

out = sys.argv[sys.argv.index("--") + 1]
fixtures = os.path.dirname(bpy.data.filepath)
scene = bpy.context.scene
for name, mesh in (("02_twist_forearm.blend", "Forearm"), ("04_messy_rig.blend", "Messy")):
    with bpy.data.libraries.load(os.path.join(fixtures, name), link=False) as (src, dst):
        dst.objects = [mesh, "Armature"]
    for o in dst.objects:
        scene.collection.objects.link(o)
    rig = [m.object for m in dst.objects[0].modifiers if m.type == 'ARMATURE']
    assert rig and rig[0] == dst.objects[1], "%s lost its armature" % mesh
bpy.data.objects["Forearm"].name = "Fore arm.L"
scene.frame_start, scene.frame_end = 1, 24
scene.render.fps = 30  # not the 24 a merge assumes without the shot
os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
bpy.ops.wm.save_as_mainfile(filepath=out)
print("farm shot: %s" % ", ".join(sorted(o.name for o in scene.objects if o.type == 'MESH')))
