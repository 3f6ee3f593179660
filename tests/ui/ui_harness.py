# SPDX-License-Identifier: GPL-3.0-or-later
"""Shared by the UI test scripts (the real Blender window under Xvfb):
screenshots as arrays, the 3D viewport's box, checks that collect failures,
and a timer-driven step runner that exits with the result.

A script defines steps(n) -> seconds until the next step, or None when done,
and calls ui_harness.start(steps)."""

import os
import sys
import tempfile
import traceback

import bpy
import numpy as np

OUT = os.environ.get("SKINKIT_UI_OUT") or tempfile.mkdtemp(prefix="skinkit_ui_")
shots = {}
failures = []


def window():
    return bpy.context.window_manager.windows[0]


def view3d():
    """The largest 3D viewport area of the window."""
    return max((a for a in window().screen.areas if a.type == 'VIEW_3D'),
               key=lambda a: a.width * a.height)


def screenshot(name):
    """Saves OUT/name.png and keeps its pixels (rows bottom-up, RGB)."""
    win = window()
    path = os.path.join(OUT, name + ".png")
    with bpy.context.temp_override(window=win, screen=win.screen):
        bpy.ops.screen.screenshot(filepath=path)
    image = bpy.data.images.load(path)
    w, h = image.size
    pixels = np.empty(w * h * 4, dtype=np.float32)
    image.pixels.foreach_get(pixels)
    bpy.data.images.remove(image)
    shots[name] = pixels.reshape(h, w, 4)[..., :3]


def viewport_pixels(name):
    area = view3d()
    return shots[name][area.y:area.y + area.height, area.x:area.x + area.width]


def changed_fraction(a, b):
    """Share of viewport pixels that differ between two screenshots."""
    return float((np.abs(viewport_pixels(a) - viewport_pixels(b)).max(axis=2) > 0.05).mean())


def check(condition, message):
    if not condition:
        failures.append(message)
        print("FAIL:", message)


def finish():
    print("screenshots in", OUT)
    print("%d passed, %d failed" % (0 if failures else 1, 1 if failures else 0))
    sys.stdout.flush()
    os._exit(1 if failures else 0)


def start(steps):
    """Runs steps(1), steps(2), ... on a timer until one returns None."""
    state = {"n": 0}

    def step():
        state["n"] += 1
        try:
            delay = steps(state["n"])
        except Exception:
            traceback.print_exc()
            failures.append("exception in the UI script")
            delay = None
        if delay is None:
            finish()
        return delay

    bpy.app.timers.register(step, first_interval=2.0)
