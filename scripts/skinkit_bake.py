# SPDX-License-Identifier: GPL-3.0-or-later
"""Runs inside `blender -b FILE.blend --addons skinkit --python scripts/skinkit_bake.py -- ...`
(scripts/skinkit-bake does that for one or many files). Bakes objects of
the open file to PC2 or MDD caches, or one chunk of the frames for a farm;
`-- --merge OUT [--merge OUT2 ...]` joins the chunks of each OUT instead
(open the shot for its frame rate, which MDD's times need; else 24 fps).
Started without `--addons skinkit` (as a farm's Blender is), it enables the
add-on from this checkout's build/addons.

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
    p.add_argument("--merge", action="append", default=[], metavar="OUT",
                   help="join OUT.chunk-*-of-* into OUT (repeat); nothing is baked")
    return p.parse_args(argv)


def enable_addon():
    """A farm's Blender runs this script without --addons skinkit: enable the
    add-on from the build/addons folder of the checkout this script is in."""
    if "skinkit" in bpy.context.preferences.addons:
        return
    import addon_utils
    addons = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                          "build", "addons")
    if not os.path.isdir(os.path.join(addons, "skinkit")):
        print("skinkit-bake: the add-on is not enabled and %s has no skinkit "
              "(build the checkout with scripts/setup.sh)" % addons, file=sys.stderr)
        sys.exit(3)
    if addons not in sys.path:
        sys.path.insert(0, addons)
    addon_utils.enable("skinkit", default_set=True)
    if "skinkit" not in bpy.context.preferences.addons:
        print("skinkit-bake: could not enable the add-on from %s" % addons, file=sys.stderr)
        sys.exit(3)


def merge(outs):
    from skinkit.core import point_cache
    # MDD stores times: with the shot open, its frame rate, as the bake used.
    scene = bpy.context.scene
    fps = scene.render.fps / scene.render.fps_base if bpy.data.filepath else 24.0
    for out in outs:
        try:
            count = point_cache.merge_chunks(out, fps)
        except (ValueError, OSError) as e:
            print("skinkit-bake: %s" % e, file=sys.stderr)
            sys.exit(3)
        print("skinkit-bake: merged %d chunks into %s" % (count, out))


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    try:
        args = parse(argv)
    except SystemExit as e:
        sys.exit(2 if e.code else 0)
    enable_addon()
    if args.merge:
        merge(args.merge)
        return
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
