# SPDX-License-Identifier: GPL-3.0-or-later
"""Per-frame deform cost from Python against the memory floor, in the same run.

    python3 benchmarks/deform_floor.py [--vertices 1000000] [--repeats 11] [--threads 1 2]

Scene: V vertices, 4 random influences each (random bones of 64, random
weights), 64 rigidly posed bones. Every method goes through the API users
call: Skin.from_dense once, then skin.deform(method, pose, out=buffer) per
frame (normals: out_normals too); the one-shot functions
(skinkit.core.lbs(rest, matrices, indices, weights), ...) are timed too:
a first call (binding: the cache cleared before it) and a repeated call
(same inputs: the cached bind, after comparing the inputs).

The floor: a one-thread copy (numpy.copyto) of a 256 MB buffer, interleaved
with the deforms in every repeat, gives the bandwidth B (bytes read + written
per second); the floor of a frame is the bytes the user's arrays hold (rest
positions 12, bone indices 16, weights 16 and the output 12 bytes per vertex,
the same for every method: "floor") or those plus the method's own per-vertex
data (COR's centers, BLEND's factor, normals in and out: "own floor"),
divided by B. Every figure is the best of the repeats; ratios are time /
floor. Prints the instruction set and thread count the library uses.
"""

import argparse
import os
import platform
import sys
import time

import numpy as np

_HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.environ.get("SKINKIT_ADDONS_DIR",
                                  os.path.join(_HERE, "..", "build", "addons")))
import skinkit.core as sk  # noqa: E402

BONES = 64
K = 4


def rotation(axis, angle):
    axis = np.asarray(axis, dtype=np.float64)
    x, y, z = axis / np.linalg.norm(axis)
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c + x * x * (1 - c), x * y * (1 - c) - z * s, x * z * (1 - c) + y * s],
                     [y * x * (1 - c) + z * s, c + y * y * (1 - c), y * z * (1 - c) - x * s],
                     [z * x * (1 - c) - y * s, z * y * (1 - c) + x * s, c + z * z * (1 - c)]])


def scene(v, seed=7):
    rng = np.random.default_rng(seed)
    rest = rng.uniform(-1, 1, (v, 3)).astype(np.float32)
    normals = rng.normal(size=(v, 3)).astype(np.float32)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    indices = rng.integers(0, BONES, (v, K), dtype=np.int32)
    weights = rng.uniform(0.1, 1.1, (v, K)).astype(np.float32)
    weights /= weights.sum(axis=1, keepdims=True)
    centers = (0.5 * rest).astype(np.float32)
    factors = rng.uniform(0, 1, v).astype(np.float32)
    bind = np.repeat(np.eye(4)[None], BONES, axis=0)
    pose = np.repeat(np.eye(4)[None], BONES, axis=0)
    for b in range(BONES):
        bind[b, 1, 3] = 0.1 * b
        pose[b] = bind[b]
        pose[b, :3, :3] = rotation((1, 0.3, 0.2), 0.05 * b)
        pose[b, :3, 3] += rng.uniform(-0.1, 0.1, 3)
    skinning = pose @ np.linalg.inv(bind)
    return dict(rest=rest, normals=normals, indices=indices, weights=weights, centers=centers,
                factors=factors, bind=bind, pose=pose, skinning=skinning)


CLOCK = time.perf_counter


def best(fn, times):
    t0 = CLOCK()
    fn()
    times.append(CLOCK() - t0)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--vertices", type=int, default=1000000)
    ap.add_argument("--repeats", type=int, default=11)
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--no-one-shot", action="store_true")
    ap.add_argument("--cpu-time", action="store_true",
                    help="time the copy and the deforms by the calling thread's CPU time "
                         "instead of wall time: steadier on a shared machine (time spent "
                         "waiting for a core is not counted), meaningful for --threads 1 "
                         "only (other threads' work is not counted)")
    args = ap.parse_args()
    global CLOCK
    if args.cpu_time:
        CLOCK = time.thread_time
    v = args.vertices
    s = scene(v)
    skin = sk.Skin.from_dense(s["rest"], s["bind"], s["indices"], s["weights"],
                              rest_normals=s["normals"])
    skin.set_blend_factors(s["factors"])
    skin.set_centers(s["centers"])
    out = np.empty((v, 3), np.float32)
    out_n = np.empty((v, 3), np.float32)
    copy_src = np.ones(256 << 20, np.uint8)
    copy_dst = np.zeros_like(copy_src)
    user_bytes = 56.0 * v  # rest 12 + indices 16 + weights 16 + output 12
    own = {"LBS": 0, "DQS": 0, "COR": 12, "BLEND": 4}

    cases = []
    for m in ("LBS", "DQS", "COR", "BLEND"):
        cases.append((m, lambda m=m: skin.deform(m, s["pose"], out=out), own[m]))
    for m in ("LBS", "DQS", "COR", "BLEND"):
        cases.append((m + "+normals", lambda m=m: skin.deform(
            m, s["pose"], normals=True, out=out, out_normals=out_n), own[m] + 24))
    one_shot = []
    if not args.no_one_shot:
        opts = {"LBS": {}, "DQS": {}, "COR": {"centers": s["centers"]},
                "BLEND": {"blend_factors": s["factors"]}}
        fns = {"LBS": sk.lbs, "DQS": sk.dqs, "COR": sk.cor, "BLEND": sk.blend}
        for m in ("LBS", "DQS", "COR", "BLEND"):
            def fresh(m=m):
                # The first call: no cached bind.
                sk.clear_cache()
                t0 = CLOCK()
                fns[m](s["rest"], s["skinning"], s["indices"], s["weights"], **opts[m])
                return CLOCK() - t0
            one_shot.append((m, fresh, lambda m=m: fns[m](s["rest"], s["skinning"], s["indices"],
                                                          s["weights"], **opts[m])))

    info = sk.runtime_info()
    print("machine: %s, %s, %d CPUs; library ISA %s" % (
        platform.machine(), _cpu_model(), os.cpu_count(), info["isa"]))
    print("vertices %d, %d influences, %d bones, best of %d, %s, %s" % (
        v, K, BONES, args.repeats, "thread CPU time" if args.cpu_time else "wall time",
        time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())))
    for threads in args.threads:
        sk.configure(threads=threads)
        copy_t = []
        t = {name: [] for name, _, _ in cases}
        fresh_t = {m: [] for m, _, _ in one_shot}
        cached_t = {m: [] for m, _, _ in one_shot}
        for name, fn, _ in cases:
            fn()  # warm: pages of out, the pool's threads
        for _ in range(args.repeats):
            best(lambda: np.copyto(copy_dst, copy_src), copy_t)
            for name, fn, _ in cases:
                best(fn, t[name])
            for m, fresh, cached in one_shot:
                fresh_t[m].append(fresh())
                best(cached, cached_t[m])
        bw = 2.0 * copy_src.nbytes / min(copy_t)
        floor = user_bytes / bw
        print("\nthreads %d: one-thread copy %.1f GB/s, floor %.2f ms" % (
            sk.runtime_info()["threads"], bw / 1e9, floor * 1e3))
        print("  %-16s %9s %8s %10s" % ("method", "ms", "x floor", "x own floor"))
        per_frame = {}
        for name, _, extra in cases:
            ms = min(t[name])
            per_frame[name] = ms
            own_floor = (user_bytes + extra * v) / bw
            print("  %-16s %9.2f %8.2f %10.2f" % (name, ms * 1e3, ms / floor, ms / own_floor))
        for m in ("LBS", "DQS", "COR", "BLEND"):
            print("  normals add %-5s %6.0f%%" % (
                m, 100 * (per_frame[m + "+normals"] / per_frame[m] - 1)))
        for m, _, _ in one_shot:
            f, c = min(fresh_t[m]), min(cached_t[m])
            print("  one-shot %-6s first call %7.2f ms (%.2fx deform), repeated %6.2f ms "
                  "(%.2fx)" % (m, f * 1e3, f / per_frame[m], c * 1e3, c / per_frame[m]))
    skin.close()


def _cpu_model():
    try:
        with open("/proc/cpuinfo") as f:
            text = f.read()
        name = next(l.split(":", 1)[1].strip() for l in text.splitlines()
                    if l.startswith("model name"))
        flags = next(l.split(":", 1)[1].split() for l in text.splitlines()
                     if l.startswith("flags"))
        isa = ("avx512f" in flags and "AVX-512") or ("avx2" in flags and "AVX2") or "SSE"
        return "%s (%s)" % (name, isa)
    except (OSError, StopIteration):
        return platform.processor() or "unknown CPU"


if __name__ == "__main__":
    main()
