# SPDX-License-Identifier: GPL-3.0-or-later
"""Renders see SkinKit's deformation: a still and an animation render (Cycles,
tiny) of the bound tube match renders with Blender's own Armature modifier,
and differ from the rest pose; the positions an animation render sees are
the bake's."""

import os
import sys

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import harness  # noqa: E402


def setup_render():
    scene = bpy.context.scene
    cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(cam)
    cam.location = (4.0, -4.0, 2.0)
    cam.rotation_euler = (1.2, 0.0, 0.785)
    scene.camera = cam
    sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", 'SUN'))
    scene.collection.objects.link(sun)
    scene.render.engine = 'CYCLES'
    scene.cycles.samples = 4
    scene.cycles.use_denoising = False
    scene.cycles.seed = 1
    scene.render.resolution_x = scene.render.resolution_y = 64
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = 'PNG'
    return os.path.dirname(harness.temp_blend("render"))


def pixels(path):
    image = bpy.data.images.load(path)
    out = np.empty(image.size[0] * image.size[1] * 4, dtype=np.float32)
    image.pixels.foreach_get(out)
    bpy.data.images.remove(image)
    return out


def render_still(folder, name, frame):
    scene = bpy.context.scene
    scene.frame_set(frame)
    scene.render.filepath = os.path.join(folder, name + ".png")
    bpy.ops.render.render(write_still=True)
    return pixels(scene.render.filepath)


def assert_same_picture(a, b):
    # Positions agree to ~1e-7 of the mesh size, so pictures agree but for
    # the odd sample on a silhouette; the bend itself changes pixels by > 0.2.
    diff = np.abs(a - b)
    assert diff.max() < 0.05 and diff.mean() < 1e-4, (diff.max(), diff.mean())


def test_still_and_animation_renders_match_the_armature_modifier():
    harness.open_fixture("01_bend_tube")
    obj = bpy.data.objects["Tube"]
    # An animated shape key: the render pipeline evaluates its own depsgraph,
    # whose key values SkinKit must read (the original's are not updated there).
    swell, _ = harness.add_shape_key(obj, "Swell", harness.scale_axis(1, 1.8))
    for frame, value in ((1, 0.0), (20, 1.0)):
        swell.value = value
        swell.keyframe_insert("value", frame=frame)
    folder = setup_render()
    blender_bent = render_still(folder, "armature_20", 20)
    blender_rest = render_still(folder, "armature_1", 1)
    assert np.abs(blender_bent - blender_rest).max() > 0.2, "the bend must show in the render"
    assert harness.bind(obj) == {'FINISHED'}
    assert_same_picture(render_still(folder, "skinkit_20", 20), blender_bent)
    scene = bpy.context.scene
    scene.frame_set(1)
    scene.frame_start = scene.frame_end = 20
    scene.render.filepath = os.path.join(folder, "anim_")
    bpy.ops.render.render(animation=True)  # frames stepped by the render pipeline
    assert_same_picture(pixels(os.path.join(folder, "anim_0020.png")), blender_bent)


class PositionsEngine(bpy.types.RenderEngine):
    """A render engine that records what the render pipeline's own depsgraph
    holds: each frame's evaluated vertex positions of every mesh."""
    bl_idname = "SKINKIT_TEST_POSITIONS"
    bl_label = "SkinKit test: positions"
    frames = {}

    def render(self, depsgraph):
        frame = depsgraph.scene.frame_current
        for inst in depsgraph.object_instances:
            obj = inst.object
            if obj.type == 'MESH':
                mesh = obj.data
                co = np.empty(len(mesh.vertices) * 3, dtype=np.float32)
                mesh.vertices.foreach_get("co", co)
                PositionsEngine.frames[(obj.name, frame)] = co.reshape(-1, 3)
        size = depsgraph.scene.render
        result = self.begin_result(0, 0, size.resolution_x, size.resolution_y)
        self.end_result(result)


def test_animation_render_sees_the_baked_positions():
    from skinkit.core import point_cache
    harness.open_fixture("01_bend_tube")
    obj = bpy.data.objects["Tube"]
    assert harness.bind(obj) == {'FINISHED'}
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 24
    folder = setup_render()
    bpy.utils.register_class(PositionsEngine)
    try:
        scene.render.engine = PositionsEngine.bl_idname
        diag = harness.bbox_diagonal(harness.rest_positions(obj))
        for method in ('LBS', 'DQS'):
            obj.skinkit.method = method
            PositionsEngine.frames.clear()
            scene.render.filepath = os.path.join(folder, method + "_")
            bpy.ops.render.render(animation=True)
            cache = os.path.join(folder, method + ".pc2")
            harness.select_only(obj)
            assert bpy.ops.skinkit.bake(filepath=cache, format='PC2') == {'FINISHED'}
            baked, _ = point_cache.read_pc2(cache)
            assert len(baked) == 24
            worst = 0.0
            for i, frame in enumerate(range(1, 25)):
                rendered = PositionsEngine.frames[("Tube", frame)]
                worst = max(worst, np.linalg.norm(rendered - baked[i], axis=1).max() / diag)
            moved = np.abs(PositionsEngine.frames[("Tube", 20)] - harness.rest_positions(obj)).max()
            print("render vs bake, %s: largest difference %.2e of the diagonal" % (method, worst))
            assert moved > 0.3 and worst < 1e-6, (method, moved, worst)
    finally:
        bpy.utils.unregister_class(PositionsEngine)


def test_a_rig_hidden_from_renders_still_drives_the_rendered_mesh():
    # Nothing of the final render's own depsgraph would evaluate a rig that is
    # hidden from renders if SkinKit did not keep Blender's own relation to it.
    harness.open_fixture("01_bend_tube")
    obj = bpy.data.objects["Tube"]
    reference = obj.copy()  # Blender's own Armature modifier, deforming, beside it
    reference.data = obj.data.copy()
    reference.name = "Reference"
    bpy.context.scene.collection.objects.link(reference)
    assert harness.bind(obj) == {'FINISHED'}
    arm = bpy.data.objects["Armature"]
    arm.hide_render = True
    arm.hide_viewport = True
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 24
    folder = setup_render()
    bpy.utils.register_class(PositionsEngine)
    try:
        scene.render.engine = PositionsEngine.bl_idname
        diag = harness.bbox_diagonal(harness.rest_positions(obj))
        PositionsEngine.frames.clear()
        scene.render.filepath = os.path.join(folder, "hidden_")
        bpy.ops.render.render(animation=True)
        worst = max(np.linalg.norm(PositionsEngine.frames[("Tube", f)]
                                   - PositionsEngine.frames[("Reference", f)], axis=1).max()
                    for f in range(1, 25)) / diag
        moved = np.abs(PositionsEngine.frames[("Tube", 20)] - harness.rest_positions(obj)).max()
        print("rig hidden from renders: largest difference %.2e of the diagonal" % worst)
        assert moved > 0.3 and worst < 1e-5, (moved, worst)
    finally:
        bpy.utils.unregister_class(PositionsEngine)


harness.run(globals())
