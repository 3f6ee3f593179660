# SPDX-License-Identifier: GPL-3.0-or-later
"""build/skinkit.zip installs through Blender's own add-on installer into a
clean user scripts folder, enables, and binds a fixture from there."""

import os
import subprocess
import sys
import tempfile

import bpy

sys.path.insert(0, os.path.dirname(__file__))
import harness  # noqa: E402

INNER = r'''
import sys, bpy
zip_path, fixture = sys.argv[sys.argv.index("--") + 1:]
assert "skinkit" not in bpy.context.preferences.addons
bpy.ops.preferences.addon_install(filepath=zip_path)
bpy.ops.preferences.addon_enable(module="skinkit")
import skinkit
assert skinkit.__file__.startswith(bpy.utils.user_resource('SCRIPTS')), skinkit.__file__
bpy.ops.wm.open_mainfile(filepath=fixture)
obj = bpy.data.objects["Tube"]
bpy.context.view_layer.objects.active = obj
assert bpy.ops.skinkit.bind() == {'FINISHED'}
bpy.context.scene.frame_set(20)
import numpy as np
mesh = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
co = np.array([v.co for v in mesh.vertices]); rest = np.array([v.co for v in obj.data.vertices])
assert np.abs(co - rest).max() > 0.3, "the installed add-on does not deform"
print("INSTALLED-AND-BOUND", obj.skinkit.bound)
'''


def test_zip_installs_with_blenders_installer():
    build = os.environ["BLENDER_USER_SCRIPTS"]
    with tempfile.TemporaryDirectory() as scripts:
        script = os.path.join(scripts, "inner.py")
        with open(script, "w") as f:
            f.write(INNER)
        env = dict(os.environ, BLENDER_USER_SCRIPTS=os.path.join(scripts, "user"))
        result = subprocess.run(
            [bpy.app.binary_path, "-b", "--factory-startup", "-noaudio", "--python-exit-code", "1",
             "--python", script, "--", os.path.join(build, "skinkit.zip"),
             harness.fixture_path("01_bend_tube")],
            capture_output=True, text=True, env=env, timeout=300)
        assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
        assert "INSTALLED-AND-BOUND True" in result.stdout, result.stdout[-3000:]


harness.run(globals())
