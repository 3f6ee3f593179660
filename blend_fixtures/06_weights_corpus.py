"""Fixture 06: the automatic-weights robustness corpus.

Eleven limbs, each a capped tube along its object's local +Z (z in [0, 2],
radius 0.25, 16 segments x 24 rings) with its own two-bone armature
"<Case>.Rig" (bones "Upper" (0,0,0)->(0,0,1) and "Lower" (0,0,1)->(0,0,2),
object transforms equal to the mesh's), no vertex groups and no modifiers,
side by side along X. Each case carries one problem Blender's bone heat
meets on real meshes:

- Clean: the plain tube (the reference).
- Islands: an "eye" inside the tube: a closed sphere shell (r 0.06) around a
  smaller sphere (r 0.03) at (0.15, 0, 1.6); the inner sphere sees no bone.
- Duplicates: every face its own island (all edges split, vertices unmerged).
- ZeroArea: 40 extra zero-area triangles (three coincident vertices each) on
  the surface, and 16 faces collapsed to a line.
- InnerFaces: the ring loops at z = 0.5, 1.0 and 1.5 filled with faces inside
  the tube (non-manifold edges where three faces meet).
- Flipped: the normals of every other face reversed.
- NonManifold: a fin of 8 quads standing out of one line of edges.
- OpenBoundary: no caps, and a hole of 12 faces in the side.
- Scale001 / Scale100: object scale 0.01 / 100 (mesh and rig).
- NegativeScale: object scale (-1, 1, 1) (mesh and rig).
- IslandsTiny, DuplicatesTiny, ZeroAreaTiny, InnerFacesTiny: those defects at
  object scale 0.001 (a 2 mm limb), where Blender 3.4's bone heat fails
  outright ("failed to find solution") because its tolerances are absolute.

Run:  blender -b --factory-startup -noaudio --python-exit-code 1 \\
          --python blend_fixtures/06_weights_corpus.py
Writes 06_weights_corpus.blend next to this script.
"""

import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import bmesh  # noqa: E402
import bpy  # noqa: E402

import fixture_util as fu  # noqa: E402

LENGTH, RADIUS, SEGMENTS, RINGS = 2.0, 0.25, 16, 24

# (object name, defect, object scale)
CASES = [("Clean", "Clean", 1.0), ("Islands", "Islands", 1.0), ("Duplicates", "Duplicates", 1.0),
         ("ZeroArea", "ZeroArea", 1.0), ("InnerFaces", "InnerFaces", 1.0),
         ("Flipped", "Flipped", 1.0), ("NonManifold", "NonManifold", 1.0),
         ("OpenBoundary", "OpenBoundary", 1.0), ("Scale001", "Clean", 0.01),
         ("Scale100", "Clean", 100.0), ("NegativeScale", "Clean", (-1.0, 1.0, 1.0)),
         ("IslandsTiny", "Islands", 0.001), ("DuplicatesTiny", "Duplicates", 0.001),
         ("ZeroAreaTiny", "ZeroArea", 0.001), ("InnerFacesTiny", "InnerFaces", 0.001)]


def sphere(bm, center, radius, segments=10, rings=6):
    """A closed UV sphere added to bm."""
    cx, cy, cz = center
    top = bm.verts.new((cx, cy, cz + radius))
    bottom = bm.verts.new((cx, cy, cz - radius))
    rows = []
    for r in range(1, rings):
        phi = math.pi * r / rings
        rows.append([bm.verts.new((cx + radius * math.sin(phi) * math.cos(2 * math.pi * s / segments),
                                   cy + radius * math.sin(phi) * math.sin(2 * math.pi * s / segments),
                                   cz + radius * math.cos(phi))) for s in range(segments)])
    for s in range(segments):
        t = (s + 1) % segments
        bm.faces.new((top, rows[0][s], rows[0][t]))
        bm.faces.new((bottom, rows[-1][t], rows[-1][s]))
        for r in range(len(rows) - 1):
            bm.faces.new((rows[r][s], rows[r + 1][s], rows[r + 1][t], rows[r][t]))


def ring(r):
    return list(range(r * SEGMENTS, (r + 1) * SEGMENTS))


def build_case(obj_name, name, scale, index):
    verts, faces, _ = fu.capped_tube_geometry(LENGTH, RADIUS, SEGMENTS, RINGS, axis='Z')
    mesh = fu.mesh_from_geometry(name, verts, faces)
    bm = bmesh.new()
    bm.from_mesh(mesh)
    bm.verts.ensure_lookup_table()
    bm.faces.ensure_lookup_table()
    if name == "Islands":
        sphere(bm, (0.15, 0.0, 1.6), 0.06)
        sphere(bm, (0.15, 0.0, 1.6), 0.03)
    elif name == "Duplicates":
        bmesh.ops.split_edges(bm, edges=list(bm.edges))
    elif name == "ZeroArea":
        side = [f for f in bm.faces if len(f.verts) == 4]
        for i in range(40):
            co = side[(i * 7) % len(side)].calc_center_median()
            bm.faces.new([bm.verts.new(co) for _ in range(3)])
        for i in range(16):  # collapse a quad's two far corners onto the near ones
            f = side[(i * 13 + 5) % len(side)]
            vs = list(f.verts)
            vs[2].co = vs[1].co.copy()
            vs[3].co = vs[0].co.copy()
    elif name == "InnerFaces":
        for r in (RINGS // 4, RINGS // 2, 3 * RINGS // 4):
            loop = [bm.verts[i] for i in ring(r)]
            bm.faces.new(loop)
    elif name == "Flipped":
        bmesh.ops.reverse_faces(bm, faces=[f for i, f in enumerate(bm.faces) if i % 2 == 0])
    elif name == "NonManifold":
        line = [bm.verts[i] for i in range(RINGS // 3 * SEGMENTS, 2 * RINGS // 3 * SEGMENTS, SEGMENTS)]
        outer = [bm.verts.new((v.co.x * 2.2, v.co.y * 2.2, v.co.z)) for v in line]
        for a in range(len(line) - 1):
            bm.faces.new((line[a], line[a + 1], outer[a + 1], outer[a]))
    elif name == "OpenBoundary":
        caps = [f for f in bm.faces if len(f.verts) == 3]
        hole = [f for f in bm.faces if len(f.verts) == 4][SEGMENTS * 10:SEGMENTS * 10 + 3] + \
            [f for f in bm.faces if len(f.verts) == 4][SEGMENTS * 11:SEGMENTS * 11 + 3] + \
            [f for f in bm.faces if len(f.verts) == 4][SEGMENTS * 12:SEGMENTS * 12 + 3] + \
            [f for f in bm.faces if len(f.verts) == 4][SEGMENTS * 13:SEGMENTS * 13 + 3]
        bmesh.ops.delete(bm, geom=caps + hole, context='FACES_ONLY')
        loose = [v for v in bm.verts if not v.link_faces]
        bmesh.ops.delete(bm, geom=loose, context='VERTS')
    bm.to_mesh(mesh)
    bm.free()
    mesh.name = obj_name
    obj = fu.new_object(obj_name, mesh)
    rig = fu.new_armature_object(name=obj_name + ".Rig")
    fu.build_bones(rig, [
        dict(name="Upper", head=(0, 0, 0), tail=(0, 0, 1)),
        dict(name="Lower", head=(0, 0, 1), tail=(0, 0, 2), parent="Upper", connected=True),
    ])
    if not isinstance(scale, tuple):
        scale = (scale, scale, scale)
    for o in (obj, rig):
        o.location = (1.5 * index, 0.0, 0.0)
        o.scale = scale


def main():
    scene = fu.reset_scene()
    fu.setup_scene_timing(scene, 1, 1)
    for i, (obj_name, name, scale) in enumerate(CASES):
        build_case(obj_name, name, scale, i)
    fu.save_blend(fu.output_path(__file__, "06_weights_corpus.blend"))


main()
