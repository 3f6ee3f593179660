# SPDX-License-Identifier: GPL-3.0-or-later
"""Where features plug into the live deformer, so that it never imports them.

Each list is filled by a feature's register() and emptied by its unregister():
- pose_solvers: fn(scene) -> {armature name: {bone name: (4,4) pose matrix,
  armature space}}, run before the bound meshes are skinned (IK chains write
  poses the depsgraph has not evaluated yet);
- resets: fn(), after a file load or an undo (forget what was derived from
  the previous state);
- frame_observers: objects with key(obj) -> hashable (part of what decides
  whether a frame must be deformed again), deformed(obj, skin, inputs,
  positions, dqs_scale) after each deformed frame, and forget(obj);
- on_unbind: fn(obj), before a binding's data is removed.
"""

pose_solvers = []
resets = []
frame_observers = []
on_unbind = []


def plug(hook_list, item):
    if item not in hook_list:
        hook_list.append(item)


def unplug(hook_list, item):
    while item in hook_list:
        hook_list.remove(item)
