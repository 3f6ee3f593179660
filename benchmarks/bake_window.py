# SPDX-License-Identifier: GPL-3.0-or-later
"""The bake in Blender's window against the same bake run all at once, same
process, same scene: the modal operator (a timer tick bakes as many frames
as fit in a tenth of a second, then Blender redraws) should stay within 2x
of the all-at-once rate that background bakes run at.

    BLENDER_USER_SCRIPTS=build xvfb-run -a blender --factory-startup -noaudio --addons skinkit \\
        --python benchmarks/bake_window.py -- [--levels 3] [--frames 250]

The scene is bake_throughput.py's: the real character of
blend_fixtures/05_real_character.blend, subdivided, bound, its walk looping.
"""

import argparse
import os
import sys
import tempfile
import time

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bake_throughput  # noqa: E402


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser(prog="bake_window")
    p.add_argument("--levels", type=int, default=3)
    p.add_argument("--frames", type=int, default=250)
    return p.parse_args(argv)


ARGS = parse_args()
FOLDER = tempfile.mkdtemp(prefix="skinkit_bake_window_")
state = {}


def report_and_quit(text):
    print(text)
    sys.stdout.flush()
    bpy.ops.wm.quit_blender()


def setup():
    """Runs as the script starts (a window's context): the scene, bound, and
    the all-at-once bake."""
    from skinkit.blender.features.bake import bake
    obj, _ = bake_throughput.character(ARGS.levels)
    view_layer = bpy.context.view_layer
    for o in view_layer.objects:
        o.select_set(o == obj)
    view_layer.objects.active = obj
    with bpy.context.temp_override(object=obj, active_object=obj, selected_objects=[obj]):
        assert bpy.ops.skinkit.bind() == {'FINISHED'}
    scene = bpy.context.scene
    frames = list(range(scene.frame_start, scene.frame_start + ARGS.frames))
    _, seconds = bake.bake_to_files([obj], frames, "PC2",
                                    lambda o: os.path.join(FOLDER, "at_once.pc2"), progress=False)
    state.update(obj=obj, frames=frames, at_once=seconds)


def start():
    """From a timer, once the window runs: the modal bake."""
    obj, frames = state["obj"], state["frames"]
    window = bpy.context.window_manager.windows[0]
    area = max(window.screen.areas, key=lambda a: a.width * a.height)
    state["path"] = os.path.join(FOLDER, "modal.pc2")
    with bpy.context.temp_override(window=window, area=area, screen=window.screen,
                                   active_object=obj, object=obj, selected_objects=[obj]):
        state["t0"] = time.perf_counter()
        result = bpy.ops.skinkit.bake(filepath=state["path"], frame_start=frames[0],
                                      frame_end=frames[-1])
    if result != {'RUNNING_MODAL'}:
        report_and_quit("the bake did not run modal: %r" % result)
        return None
    return 0.01


def poll():
    if not os.path.exists(state["path"]):
        if time.perf_counter() - state["t0"] > 600:
            report_and_quit("the modal bake did not finish in 600 s")
            return None
        return 0.01
    modal = time.perf_counter() - state["t0"]
    n = len(state["frames"])
    report_and_quit("Blender %s, %d vertices, %d frames: all at once %.1f frames/s, in the window "
                    "(modal) %.1f frames/s: %.2fx the time"
                    % (bpy.app.version_string, len(state["obj"].data.vertices), n,
                       n / state["at_once"], n / modal, modal / state["at_once"]))
    return None


def step():
    if "t0" not in state:
        nxt = start()
        if nxt is not None:
            bpy.app.timers.register(poll, first_interval=nxt)
    return None


setup()
bpy.app.timers.register(step, first_interval=1.0)
