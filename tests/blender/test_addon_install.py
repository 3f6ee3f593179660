# SPDX-License-Identifier: GPL-3.0-or-later
"""build/skinkit.zip installs through Blender's own installers into a clean
user folder, enables, and binds and deforms a fixture from there: as a legacy
add-on in every supported Blender, and as an extension in 4.2 and later."""

import os
import subprocess
import sys
import tempfile

import bpy

sys.path.insert(0, os.path.dirname(__file__))
import harness  # noqa: E402

INNER = r'''
import importlib, sys, bpy
kind, zip_path, fixture = sys.argv[sys.argv.index("--") + 1:]
assert not any(name.endswith("skinkit") for name in bpy.context.preferences.addons.keys())
if kind == "legacy":
    bpy.ops.preferences.addon_install(filepath=zip_path)
    bpy.ops.preferences.addon_enable(module="skinkit")
    module, folder = "skinkit", bpy.utils.user_resource('SCRIPTS')
else:
    assert bpy.ops.extensions.package_install_files(
        filepath=zip_path, repo="user_default", enable_on_install=True) == {'FINISHED'}
    module, folder = "bl_ext.user_default.skinkit", bpy.utils.user_resource('EXTENSIONS')
assert module in bpy.context.preferences.addons, list(bpy.context.preferences.addons.keys())
installed = importlib.import_module(module)
assert installed.__file__.startswith(folder), (installed.__file__, folder)
bpy.ops.wm.open_mainfile(filepath=fixture)
obj = bpy.data.objects["Tube"]
bpy.context.view_layer.objects.active = obj
assert bpy.ops.skinkit.bind() == {'FINISHED'}
bpy.context.scene.frame_set(20)
import numpy as np
mesh = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
co = np.array([v.co for v in mesh.vertices]); rest = np.array([v.co for v in obj.data.vertices])
assert np.abs(co - rest).max() > 0.3, "the installed add-on does not deform"
print("INSTALLED-AND-BOUND", kind, obj.skinkit.bound)
'''


def install_and_bind(kind):
    build = os.environ["BLENDER_USER_SCRIPTS"]
    with tempfile.TemporaryDirectory() as user:
        script = os.path.join(user, "inner.py")
        with open(script, "w") as f:
            f.write(INNER)
        # Every user folder of the new Blender inside the temporary one.
        env = dict(os.environ,
                   BLENDER_USER_SCRIPTS=os.path.join(user, "scripts"),
                   BLENDER_USER_CONFIG=os.path.join(user, "config"),
                   BLENDER_USER_RESOURCES=os.path.join(user, "resources"))
        result = subprocess.run(
            harness.blender_command(script, [kind, os.path.join(build, "skinkit.zip"),
                                             harness.fixture_path("01_bend_tube")]),
            capture_output=True, text=True, env=env, timeout=300)
        assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
        assert "INSTALLED-AND-BOUND %s True" % kind in result.stdout, result.stdout[-3000:]


def test_zip_installs_as_legacy_addon():
    install_and_bind("legacy")


def test_zip_installs_as_extension():
    if bpy.app.version < (4, 2, 0):
        harness.skip("extensions arrived in Blender 4.2; this is %s" % bpy.app.version_string)
    install_and_bind("extension")


harness.run(globals())
