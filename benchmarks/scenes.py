# SPDX-License-Identifier: GPL-3.0-or-later
"""Scenes the scripted Blender benchmarks build: a tube mesh of a given size
around the Z axis and a chain of bones along it."""

import bpy
import numpy as np


def tube(name, num_vertices, segments, length, radius=lambda z: 1.0):
    """An open tube of about num_vertices (rings of `segments`) along +Z from
    0 to length, radius(z) per ring; a new mesh object linked to the scene."""
    rings = max(2, num_vertices // segments)
    z = np.linspace(0.0, length, rings)
    a = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)
    zz, aa = np.meshgrid(z, a, indexing="ij")
    r = np.broadcast_to(np.vectorize(radius)(zz) if callable(radius) else radius, zz.shape)
    co = np.stack([r * np.cos(aa), r * np.sin(aa), zz], -1).reshape(-1, 3).astype(np.float32)
    rr, ss = np.meshgrid(np.arange(rings - 1), np.arange(segments), indexing="ij")
    v0 = rr * segments + ss
    v1 = rr * segments + (ss + 1) % segments
    quads = np.stack([v0, v1, v1 + segments, v0 + segments], -1).reshape(-1).astype(np.int32)
    mesh = bpy.data.meshes.new(name)
    mesh.vertices.add(len(co))
    mesh.vertices.foreach_set("co", co.reshape(-1))
    mesh.loops.add(len(quads))
    mesh.loops.foreach_set("vertex_index", quads)
    mesh.polygons.add(len(quads) // 4)
    mesh.polygons.foreach_set("loop_start", np.arange(0, len(quads), 4, dtype=np.int32))
    mesh.polygons.foreach_set("loop_total", np.full(len(quads) // 4, 4, dtype=np.int32))
    mesh.update(calc_edges=True)
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def bone_chain(name, bones, length):
    """An armature object with `bones` connected bones "B00".. along +Z."""
    arm = bpy.data.objects.new(name, bpy.data.armatures.new(name))
    bpy.context.scene.collection.objects.link(arm)
    bpy.context.view_layer.objects.active = arm
    bpy.ops.object.mode_set(mode='EDIT')
    parent = None
    for i in range(bones):
        b = arm.data.edit_bones.new("B%02d" % i)
        b.head = (0, 0, length * i / bones)
        b.tail = (0, 0, length * (i + 1) / bones)
        b.parent = parent
        b.use_connect = parent is not None
        parent = b
    bpy.ops.object.mode_set(mode='OBJECT')
    return arm
