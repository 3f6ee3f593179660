# SPDX-License-Identifier: GPL-3.0-or-later
"""build/skinkit.zip installs through Blender's own installers into a clean
user folder, enables, and binds and deforms a fixture from there: as a legacy
add-on in every supported Blender, and as an extension in 4.2 and later,
after Blender's own extension validator (`blender --command extension
validate`) accepts it and rejects a copy with a broken manifest."""

import os
import shutil
import subprocess
import sys
import tempfile
import zipfile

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


# Blender as a module has no `--command` option: the same handler that
# `blender --command extension` runs, from Blender's bundled bl_pkg add-on.
VALIDATE_INNER = r'''
import sys, bpy
from bl_pkg.bl_extension_cli import cli_extension_handler
sys.exit(cli_extension_handler(["validate", sys.argv[1]]))
'''


def extension_validate(zip_path):
    """(exit status, output) of Blender's extension validator on zip_path."""
    if harness.module_mode():
        cmd = [sys.executable, "-c", VALIDATE_INNER, zip_path]
    else:
        cmd = [bpy.app.binary_path, "--factory-startup", "--command", "extension", "validate", zip_path]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    return result.returncode, result.stdout + result.stderr


def built_zip():
    return os.path.join(os.environ["BLENDER_USER_SCRIPTS"], "skinkit.zip")


def test_zip_validates_as_extension():
    if bpy.app.version < (4, 2, 0):
        print("SKIP extensions arrived in Blender 4.2; this is %s" % bpy.app.version_string)
        return
    status, output = extension_validate(built_zip())
    assert status == 0, output[-3000:]
    # The manifest's range admits this Blender.
    with zipfile.ZipFile(built_zip()) as z:
        import tomllib
        manifest = tomllib.loads(z.read("skinkit/blender_manifest.toml").decode())
    minimum = tuple(int(x) for x in manifest["blender_version_min"].split("."))
    assert minimum <= bpy.app.version, (manifest["blender_version_min"], bpy.app.version_string)
    assert "blender_version_max" not in manifest or \
        bpy.app.version < tuple(int(x) for x in manifest["blender_version_max"].split("."))
    assert set(manifest["permissions"]) == {"files"}, manifest["permissions"]


def test_validator_rejects_a_broken_manifest():
    """The validator in use is strict: the built zip with one permission
    reason ending in a full stop (Blender's rule: none) is refused."""
    if bpy.app.version < (4, 2, 0):
        print("SKIP extensions arrived in Blender 4.2; this is %s" % bpy.app.version_string)
        return
    with tempfile.TemporaryDirectory() as folder:
        broken = os.path.join(folder, "skinkit.zip")
        with zipfile.ZipFile(built_zip()) as src, zipfile.ZipFile(broken, "w") as dst:
            for item in src.infolist():
                data = src.read(item)
                if item.filename == "skinkit/blender_manifest.toml":
                    text = data.decode()
                    line = next(l for l in text.splitlines() if l.startswith("files = "))
                    text = text.replace(line, line[:-1] + '."')
                    assert text != data.decode()
                    data = text.encode()
                dst.writestr(item, data)
        status, output = extension_validate(broken)
    assert status != 0, output[-3000:]
    assert "punctuation" in output, output[-3000:]


def test_zip_installs_as_legacy_addon():
    install_and_bind("legacy")


def test_zip_installs_as_extension():
    if bpy.app.version < (4, 2, 0):
        harness.skip("extensions arrived in Blender 4.2; this is %s" % bpy.app.version_string)
    install_and_bind("extension")


harness.run(globals())
