# SPDX-License-Identifier: GPL-3.0-or-later
"""Whether the live deformer may run now.

SkinKit holds it back while it drives Blender itself: a bake setting frames
with the mesh's modifiers muted, a weight reader's temporary object sharing
the mesh. The deformer asks held(); loading a file releases every hold (a
bake interrupted by the load never resumes)."""

import contextlib

_holds = 0


def held():
    return _holds > 0


@contextlib.contextmanager
def live_updates_held():
    global _holds
    _holds += 1
    try:
        yield
    finally:
        _holds = max(0, _holds - 1)


def release_all():
    global _holds
    _holds = 0


# Meshes of the user's that SkinKit itself wrote since Blender last reported
# updates (Compare's heat map): their next update is not an edit.
_written = set()


def written_by_skinkit(mesh):
    _written.add(mesh.name_full)


def take_written():
    names = set(_written)
    _written.clear()
    return names
