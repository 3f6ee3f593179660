# SPDX-License-Identifier: GPL-3.0-or-later
"""Runs a Blender test script under official Blender as a Python module
(PyPI's bpy), the way `blender -b --factory-startup --python-exit-code 1
[FILE] [--addons NAME] --python SCRIPT -- ARGS` runs it under the binary.

usage: python bpy_runner.py [--addons NAME] [--file BLEND] SCRIPT [-- ARGS...]

The add-on is found through BLENDER_USER_SCRIPTS, as with the binary. Any
exception, or a non-zero sys.exit, in SCRIPT exits non-zero.
"""

import os
import runpy
import sys


def main(argv):
    addons, blend = [], None
    while argv and argv[0].startswith("--") and argv[0] != "--":
        flag = argv.pop(0)
        if flag == "--addons":
            addons += argv.pop(0).split(",")
        elif flag == "--file":
            blend = argv.pop(0)
        else:
            sys.exit("bpy_runner: unknown option %s" % flag)
    if not argv:
        sys.exit(__doc__)
    script = argv.pop(0)
    if argv and argv[0] == "--":
        argv.pop(0)
    # Scripts read their arguments after "--", as under the binary.
    sys.argv = [script, "--"] + argv
    import bpy  # noqa: F401  (after the environment is set: it reads it at import)
    import addon_utils
    for name in addons:
        if addon_utils.enable(name, default_set=True) is None:
            sys.exit("bpy_runner: could not enable add-on %r" % name)
    if blend:
        bpy.ops.wm.open_mainfile(filepath=blend)
    sys.path.insert(0, os.path.dirname(os.path.abspath(script)))
    runpy.run_path(script, run_name="__main__")


def _exit_code(code):
    """sys.exit's argument as a process status (a message: printed, 1)."""
    if code is None:
        return 0
    if isinstance(code, int):
        return code
    print(code, file=sys.stderr)
    return 1


if __name__ == "__main__":
    # The status is decided here and the process ends at once (os._exit):
    # the bpy 4.5 module's own teardown at interpreter exit hangs after a
    # Rigify rig has been generated (Blender 4.5.18; 5.2 exits), which would
    # turn a finished test into a timeout. The binary, which ends without
    # that teardown, has no such hang.
    import traceback
    try:
        main(sys.argv[1:])
        status = 0
    except SystemExit as e:
        status = _exit_code(e.code)
    except BaseException:  # noqa: B902  (as the interpreter: a traceback, status 1)
        traceback.print_exc()
        status = 1
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(status)
