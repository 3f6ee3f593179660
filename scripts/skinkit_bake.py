# SPDX-License-Identifier: GPL-3.0-or-later
"""Runs inside `blender -b FILE.blend --addons skinkit --python scripts/skinkit_bake.py -- ...`
(scripts/skinkit-bake does that for one or many files). Bakes objects of
the open file to PC2 or MDD caches, or one chunk of the frames for a farm;
`-- --merge OUT [--merge OUT2 ...]` joins the chunks of each OUT instead
(open the shot for its frame rate, which MDD's times need; else 24 fps).
Started without `--addons skinkit` (as a farm's Blender is), it enables the
add-on from this checkout's build/addons. Run with plain Python (no bpy) it
only prints its help (`--help`).

Exit codes: 0 done; 2 bad arguments (nothing is written); 3 nothing to bake
or a bake error (no partial file is left).
"""

import argparse
import os
import re
import sys

try:
    import bpy
except ImportError:  # plain Python: --help only
    bpy = None

EPILOG = """\
output path: {blend}, {object} and {ext} are replaced; with several objects the path must
contain {object} (each object gets its own file). A cache is written under a temporary
name and renamed when complete: a failed bake leaves no file.

playing a cache: the first sample is the first baked frame. SkinKit's own helper (the
Bake sub-panel's Play..., or skinkit.blender.features.bake.bake.play_cache) sets Blender's
Mesh Cache modifier to play it there: Frame Start = the first baked frame (Mesh Cache's
default 0 plays a bake of frames 1-N one frame late), Play Mode Scene, Time Mode Frame,
Frame Scale 1 (frame_map_new / frame_map_old under Time Remapping).

--subdivide N: the cache holds the subdivided vertices (OpenSubdiv's order, not Blender's
Subdivision Surface's), so the refined mesh is written beside it: NAME.subdivided.blend
for NAME.pc2. Append its object (File > Append, Object): it already plays the cache.

exit codes: 0 done; 2 bad arguments (nothing written); 3 nothing to bake or a bake
failed (no partial file left).
"""


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        self.print_usage(sys.stderr)
        print("skinkit-bake: %s" % message, file=sys.stderr)
        sys.exit(2)


def _frames(text):
    m = re.fullmatch(r"\s*(-?\d+)\s*(?:-\s*(-?\d+)\s*)?", text)
    if m is None:
        raise argparse.ArgumentTypeError("expected A-B (or one frame A), got %r" % text)
    a = int(m.group(1))
    b = int(m.group(2)) if m.group(2) is not None else a
    if b < a:
        raise argparse.ArgumentTypeError("the range %d-%d is empty" % (a, b))
    return a, b


def _chunk(text):
    m = re.fullmatch(r"\s*(\d+)\s*/\s*(\d+)\s*", text)
    if m is None:
        raise argparse.ArgumentTypeError("expected i/n (the i-th of n chunks), got %r" % text)
    i, n = int(m.group(1)), int(m.group(2))
    if not 1 <= i <= n:
        raise argparse.ArgumentTypeError("expected 1 <= i <= n, got %d/%d" % (i, n))
    return i, n


def _levels(text):
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError("expected a whole number, got %r" % text) from None
    if not 0 <= n <= 6:
        raise argparse.ArgumentTypeError("expected 0 to 6 levels, got %d" % n)
    return n


def parser():
    p = _Parser(prog="skinkit-bake", formatter_class=argparse.RawDescriptionHelpFormatter,
                usage="skinkit-bake FILE.blend [FILE.blend ...] [options]\n"
                      "       skinkit-bake --merge OUT.(pc2|mdd)",
                description="Bake meshes deformed by SkinKit (or by an Armature modifier) to "
                            "point caches in background Blender.",
                epilog=EPILOG)
    p.add_argument("--object", action="append", default=[],
                   help="mesh to bake (repeat; default: every bound mesh, else every mesh with "
                        "an Armature modifier)")
    p.add_argument("--frames", type=_frames, help="A-B (default: the scene's range)")
    p.add_argument("--method", choices=["LBS", "DQS", "BLEND", "COR"],
                   help="default: each object's own")
    p.add_argument("--format", choices=["pc2", "mdd", "abc"], default="pc2",
                   help="abc: through Blender's Alembic exporter, one file for all the objects "
                        "(where this Blender has Alembic); no --chunk, no --subdivide")
    p.add_argument("--out", default="{blend}_{object}.{ext}",
                   help="output path (default: %(default)s)")
    p.add_argument("--subdivide", type=_levels, default=0, metavar="LEVELS",
                   help="refine the skinned cage with OpenSubdiv (Catmull-Clark) 0-6 levels")
    p.add_argument("--chunk", type=_chunk, metavar="i/n",
                   help="bake only the i-th of n frame chunks (for a farm); then merge with "
                        "skinkit-bake --merge OUT")
    p.add_argument("--merge", action="append", default=[], metavar="OUT",
                   help="join OUT.chunk-*-of-* into OUT (repeat); nothing is baked")
    return p


def fail(code, message):
    print("skinkit-bake: %s" % message, file=sys.stderr)
    sys.exit(code)


def _out_path(template, **fields):
    try:
        return template.format(**fields)
    except (KeyError, IndexError, ValueError) as e:
        fail(2, "--out %r: only {blend}, {object} and {ext} may appear in braces (%s)"
             % (template, e))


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
    args = parser().parse_args(argv)
    enable_addon()
    if args.merge:
        merge(args.merge)
        return
    from skinkit.blender.errors import UserError
    from skinkit.blender.features.bake import bake
    scene = bpy.context.scene
    a, b = args.frames or (scene.frame_start, scene.frame_end)
    frames = list(range(a, b + 1))
    if not frames:
        fail(2, "the scene's frame range %d-%d is empty; give --frames" % (a, b))
    if args.format == "abc" and (args.chunk or args.subdivide):
        fail(2, "--format abc writes one whole file through Blender's exporter: no --chunk or "
                "--subdivide")
    suffix = ""
    if args.chunk:
        i, n = args.chunk
        frames = bake.chunk_frames(frames, i, n)
        if not frames:
            fail(2, "--chunk %d/%d of %d frames is empty: use fewer chunks" % (i, n, b - a + 1))
        suffix = ".chunk-%03d-of-%03d" % (i, n)
    if args.object:
        missing = [n for n in args.object if n not in bpy.data.objects]
        if missing:
            fail(2, "no object named %r in %s" % (missing[0], bpy.data.filepath))
        objects = list(dict.fromkeys(bpy.data.objects[n] for n in args.object))
        bad = [o.name for o in objects if o.type != 'MESH']
        if bad:
            fail(2, "--object %r is not a mesh" % bad[0])
    else:
        objects = [o for o in scene.objects if o.type == 'MESH' and o.skinkit.bound] or \
            [o for o in scene.objects if o.type == 'MESH' and
             any(m.type == 'ARMATURE' for m in o.modifiers)]
    if not objects:
        fail(3, "nothing to bake in %s: no bound mesh and no mesh with an Armature modifier"
             % bpy.data.filepath)
    blend = os.path.splitext(os.path.basename(bpy.data.filepath))[0] or "untitled"

    def path_for(obj):
        return _out_path(args.out, blend=blend, object=bpy.path.clean_name(obj.name),
                         ext=args.format) + suffix
    if args.format == "abc":
        path = os.path.abspath(_out_path(args.out, blend=blend, object="all", ext="abc"))
        try:
            os.makedirs(os.path.dirname(path), exist_ok=True)
            bake.export_alembic(objects, path, frames[0], frames[-1])
        except (UserError, ValueError, OSError, RuntimeError) as e:
            fail(3, e)
        print("skinkit-bake: %d objects, frames %d-%d -> %s" % (len(objects), frames[0],
                                                                frames[-1], path))
        return
    paths = {}
    for obj in objects:
        path = os.path.abspath(path_for(obj))
        if path in paths:
            fail(2, "%r and %r would both be written to %s: put {object} in --out"
                 % (paths[path], obj.name, path))
        paths[path] = obj.name
    topologies = []
    try:
        job = bake.BakeJob(objects, frames, args.format.upper(), path_for, args.method,
                           subdivision_levels=args.subdivide)
        report = bake.Progress(len(job.frames))
        try:
            job.run(report)
        finally:
            seconds = report.end()
        if args.subdivide and (not args.chunk or args.chunk[0] == 1):
            try:
                for obj in objects:
                    # Beside the whole cache (a chunk's suffix goes: the merged file's name).
                    cache = os.path.abspath(path_for(obj))
                    cache = cache[:len(cache) - len(suffix)]
                    topology = os.path.splitext(cache)[0] + ".subdivided.blend"
                    bake.write_topology(obj, job.subdividers[obj.name], cache,
                                        args.format.upper(), a if args.chunk else frames[0],
                                        topology)
                    topologies.append((obj.name, topology))
            except BaseException:
                job.cancel()
                raise
        written = job.finish()
    except (UserError, ValueError, OSError) as e:
        for _, topology in topologies:
            if os.path.exists(topology):
                os.remove(topology)
        fail(3, e)
    for name, topology in topologies:
        print("skinkit-bake: %s: the subdivided mesh playing its cache -> %s" % (name, topology))
    for name, path in written.items():
        print("skinkit-bake: %s frames %d-%d -> %s" % (name, frames[0], frames[-1], path))
    print("skinkit-bake: %d frames x %d objects in %.2f s (%.1f frames/s)"
          % (len(frames), len(written), seconds, len(frames) / seconds if seconds else 0.0))


if bpy is None:
    parser().parse_args(sys.argv[1:])  # prints the help (or the usage) and exits
    parser().print_help()
    sys.exit(0)
main()
