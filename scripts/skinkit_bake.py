# SPDX-License-Identifier: GPL-3.0-or-later
"""Runs inside `blender -b FILE.blend --addons skinkit --python scripts/skinkit_bake.py -- ...`
(scripts/skinkit-bake does that for one or many files). Bakes objects of
the open file to PC2 or MDD caches, or one chunk of the frames for a farm.

Exit codes: 0 done; 2 bad arguments; 3 nothing to bake or a bake error.
"""

import argparse
import os
import sys

import bpy


def parse(argv):
    p = argparse.ArgumentParser(prog="skinkit-bake")
    p.add_argument("--object", action="append", default=[],
                   help="mesh to bake (repeat; default: every bound mesh, else every mesh with "
                        "an Armature modifier)")
    p.add_argument("--frames", help="A-B (default: the scene's range)")
    p.add_argument("--method", choices=["LBS", "DQS", "BLEND", "COR"],
                   help="default: each object's own")
    p.add_argument("--format", choices=["pc2", "mdd", "abc"], default="pc2",
                   help="abc: through Blender's Alembic exporter, one file for all the objects "
                        "(where this Blender has Alembic)")
    p.add_argument("--out", default="{blend}_{object}.{ext}",
                   help="output path; {blend}, {object} and {ext} are replaced")
    p.add_argument("--subdivide", type=int, default=0,
                   help="refine the skinned cage with OpenSubdiv this many levels")
    p.add_argument("--chunk", help="i/n: bake only the i-th of n frame chunks (for a farm); "
                                   "then merge with skinkit-bake --merge")
    return p.parse_args(argv)


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    try:
        args = parse(argv)
    except SystemExit as e:
        sys.exit(2 if e.code else 0)
    from skinkit.blender.features.bake import bake
    from skinkit.blender.errors import UserError
    scene = bpy.context.scene
    if args.frames:
        try:
            a, b = (int(x) for x in args.frames.split("-"))
        except ValueError:
            print("skinkit-bake: --frames must be A-B, got %r" % args.frames, file=sys.stderr)
            sys.exit(2)
    else:
        a, b = scene.frame_start, scene.frame_end
    frames = list(range(a, b + 1))
    suffix = ""
    if args.chunk:
        try:
            i, n = (int(x) for x in args.chunk.split("/"))
            frames = bake.chunk_frames(frames, i, n)
        except ValueError as e:
            print("skinkit-bake: --chunk: %s" % e, file=sys.stderr)
            sys.exit(2)
        suffix = ".chunk-%03d-of-%03d" % (i, n)
    if not frames:
        print("skinkit-bake: no frames to bake", file=sys.stderr)
        sys.exit(2)
    if args.object:
        missing = [n for n in args.object if n not in bpy.data.objects]
        if missing:
            print("skinkit-bake: no object named %r in %s" % (missing[0], bpy.data.filepath),
                  file=sys.stderr)
            sys.exit(3)
        objects = [bpy.data.objects[n] for n in args.object]
    else:
        objects = [o for o in scene.objects if o.type == 'MESH' and o.skinkit.bound] or \
            [o for o in scene.objects if o.type == 'MESH' and
             any(m.type == 'ARMATURE' for m in o.modifiers)]
    blend = os.path.splitext(os.path.basename(bpy.data.filepath))[0] or "untitled"

    def path_for(obj):
        return args.out.format(blend=blend, object=bpy.path.clean_name(obj.name),
                               ext=args.format) + suffix
    if args.format == "abc":
        path = args.out.format(blend=blend, object="all", ext="abc")
        try:
            bake.export_alembic(objects, path, frames[0], frames[-1])
        except (UserError, ValueError, OSError, RuntimeError) as e:
            print("skinkit-bake: %s" % e, file=sys.stderr)
            sys.exit(3)
        print("skinkit-bake: %d objects, frames %d-%d -> %s" % (len(objects), frames[0],
                                                                frames[-1], path))
        return
    try:
        written, seconds = bake.bake_to_files(objects, frames, args.format.upper(), path_for,
                                              args.method, subdivision_levels=args.subdivide)
    except (UserError, ValueError, OSError) as e:
        print("skinkit-bake: %s" % e, file=sys.stderr)
        sys.exit(3)
    for name, path in written.items():
        print("skinkit-bake: %s frames %d-%d -> %s" % (name, frames[0], frames[-1], path))
    print("skinkit-bake: %d frames x %d objects in %.2f s (%.1f frames/s)"
          % (len(frames), len(written), seconds, len(frames) / seconds if seconds else 0.0))


main()
