"""Fixture 05: a real, artist-made skinned and animated character.

Source: Khronos glTF sample model "RiggedFigure" (donated by Cesium, CC-BY 4.0),
``sources/RiggedFigure.gltf`` + ``sources/RiggedFigure0.bin``, copied unchanged
from a Debian package (see ``sources/RiggedFigure.LICENSE.txt``).  Weights,
skeleton and animation are the artist's, imported with Blender's bundled glTF
importer (default options); only the steps below are added on top:

* the importer's 19 per-joint animations (one glTF animation per joint, so one
  action per joint: one active, 18 on NLA tracks) are merged into one action
  "RiggedFigureAction", set as the armature's active action, NLA tracks removed;
* the skinned mesh object and its data are renamed "Figure"; the armature
  object and its data are named "Armature"; the glTF root node (an empty,
  parent of the armature, rotating the COLLADA Z-up figure upright) is kept and
  renamed "Root";
* "Figure" keeps exactly one Armature modifier named "Armature" (vertex groups
  on, envelopes off, preserve volume off, pointing at "Armature");
* scene frame_start/frame_end = the action's frame range, rounded (0..30 at
  24 fps: the glTF clip is 1.25 s).

Run:  blender -b --factory-startup -noaudio --python-exit-code 1 \
          --python blend_fixtures/05_real_character.py
Writes 05_real_character.blend next to this script.
"""

import os
import sys
import warnings

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import bpy  # noqa: E402

import fixture_util as fu  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.join(HERE, "sources", "RiggedFigure.gltf")
MESH_NAME = "Figure"
ARMATURE_NAME = "Armature"
ROOT_NAME = "Root"
ACTION_NAME = "RiggedFigureAction"


def restore_numpy_aliases():
    """Blender 3.4's glTF importer uses ``np.bool`` (and friends), removed in
    NumPy 1.24, which Debian's Blender 3.4 runs with.  Restore only the missing
    ones; harmless on newer Blender versions whose importer no longer uses them."""
    import numpy as np
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for name, value in (("bool", bool), ("int", int), ("float", float),
                            ("object", object), ("str", str)):
            if not hasattr(np, name):
                setattr(np, name, value)


def import_gltf(path):
    restore_numpy_aliases()
    if not hasattr(bpy.ops.import_scene, "gltf"):
        import addon_utils
        addon_utils.enable("io_scene_gltf2", default_set=True)
    before = set(bpy.data.objects)
    result = bpy.ops.import_scene.gltf(filepath=path)
    if "FINISHED" not in result:
        raise RuntimeError("glTF import failed: %r" % (result,))
    return [o for o in bpy.data.objects if o not in before]


def collect_fcurves(arm_obj):
    """(data_path, array_index, group name, keyframes) for every F-curve of the
    armature's active action and of the actions in its NLA strips."""
    ad = arm_obj.animation_data
    actions = []
    if ad.action is not None:
        actions.append(ad.action)
    for track in ad.nla_tracks:
        for strip in track.strips:
            if strip.action is not None and strip.action not in actions:
                actions.append(strip.action)
    curves = []
    for act in actions:
        layers = getattr(act, "layers", None)
        if layers is not None and len(layers) > 0:  # layered actions (4.4+)
            bags = []
            for layer in layers:
                for strip in layer.strips:
                    for bag in strip.channelbags:
                        bags.append(bag)
            fcurves = [fc for bag in bags for fc in bag.fcurves]
        else:
            fcurves = list(act.fcurves)
        for fc in fcurves:
            keys = [(tuple(k.co), tuple(k.handle_left), tuple(k.handle_right),
                     k.interpolation, k.handle_left_type, k.handle_right_type)
                    for k in fc.keyframe_points]
            curves.append((fc.data_path, fc.array_index,
                           fc.group.name if fc.group else "", keys))
    return actions, curves


def merge_actions(arm_obj):
    """One action holding every glTF joint channel, active on the armature."""
    actions, curves = collect_fcurves(arm_obj)
    seen = set()
    for path, index, _g, _k in curves:
        if (path, index) in seen:
            raise RuntimeError("channel %s[%d] animated twice" % (path, index))
        seen.add((path, index))
    ad = arm_obj.animation_data
    for track in list(ad.nla_tracks):
        ad.nla_tracks.remove(track)
    ad.action = None
    merged = bpy.data.actions.new(ACTION_NAME)
    ad.action = merged
    for path, index, group, keys in sorted(curves, key=lambda c: (c[0], c[1])):
        if hasattr(merged, "fcurve_ensure_for_datablock"):  # 4.4+
            try:  # group_name is 5.0+
                fc = merged.fcurve_ensure_for_datablock(arm_obj, path, index=index,
                                                        group_name=group)
            except TypeError:
                fc = merged.fcurve_ensure_for_datablock(arm_obj, path, index=index)
        else:
            fc = merged.fcurves.new(path, index=index, action_group=group)
        fc.keyframe_points.add(len(keys))
        for kp, (co, hl, hr, interp, hlt, hrt) in zip(fc.keyframe_points, keys):
            kp.co = co
            kp.interpolation = interp
            kp.handle_left_type = hlt
            kp.handle_right_type = hrt
            kp.handle_left = hl
            kp.handle_right = hr
        fc.update()
    for act in actions:
        if act.users == 0:
            bpy.data.actions.remove(act)
    return merged, len(curves)


def main():
    scene = fu.reset_scene()
    new_objects = import_gltf(SOURCE)

    arms = [o for o in new_objects if o.type == 'ARMATURE']
    # Skinned meshes only: newer importers (4.x) also add an "Icosphere" mesh
    # used as the bones' custom display shape.
    meshes = [o for o in new_objects if o.type == 'MESH'
              and any(m.type == 'ARMATURE' for m in o.modifiers)]
    if len(arms) != 1 or len(meshes) != 1:
        raise RuntimeError("expected one armature and one mesh, got %r"
                           % [(o.name, o.type) for o in new_objects])
    arm_obj, mesh_obj = arms[0], meshes[0]

    arm_obj.name = ARMATURE_NAME
    arm_obj.data.name = ARMATURE_NAME
    mesh_obj.name = MESH_NAME
    mesh_obj.data.name = MESH_NAME
    if arm_obj.parent is not None and arm_obj.parent.type == 'EMPTY':
        arm_obj.parent.name = ROOT_NAME

    # Exactly one Armature modifier, with the fixture conventions.
    arm_mods = [m for m in mesh_obj.modifiers if m.type == 'ARMATURE']
    for m in arm_mods[1:]:
        mesh_obj.modifiers.remove(m)
    if arm_mods:
        fu.configure_armature_modifier(arm_mods[0], arm_obj)
    else:
        fu.add_armature_modifier(mesh_obj, arm_obj)
    arm_obj.data.pose_position = 'POSE'

    merged, n_curves = merge_actions(arm_obj)
    f0, f1 = merged.frame_range
    frame_start, frame_end = int(round(f0)), int(round(f1))
    fu.setup_scene_timing(scene, frame_start, frame_end, fps=24)

    # Sanity checks on what was built.
    mods = [m for m in mesh_obj.modifiers if m.type == 'ARMATURE']
    assert len(mods) == 1 and mods[0].object == arm_obj
    assert not mods[0].use_deform_preserve_volume
    assert arm_obj.animation_data.action == merged
    assert len(arm_obj.animation_data.nla_tracks) == 0

    print("SkinKit fixture 05: mesh %r (%d verts, %d vertex groups), armature %r "
          "(%d bones), action %r (%d F-curves), frames %d..%d"
          % (mesh_obj.name, len(mesh_obj.data.vertices), len(mesh_obj.vertex_groups),
             arm_obj.name, len(arm_obj.data.bones), merged.name, n_curves,
             frame_start, frame_end))
    fu.save_blend(fu.output_path(__file__, "05_real_character.blend"))


main()
