# SPDX-License-Identifier: GPL-3.0-or-later
"""Point cache files that Blender's Mesh Cache modifier reads: PC2 and MDD.

PC2 (little-endian): char[12] "POINTCACHE2\\0", int32 version 1, int32 points,
float32 start frame, float32 sample rate, int32 samples; then samples x
points x float32[3].
"""

import glob
import os
import struct

import numpy as np


class PC2Writer:
    """Writes frames as they come; the header's sample count is fixed on close."""

    def __init__(self, path, num_points, start_frame, sample_rate=1.0):
        self._file = open(path, "wb")
        self._points = int(num_points)
        self._start = float(start_frame)
        self._rate = float(sample_rate)
        self.samples = 0
        self._write_header()

    def _write_header(self):
        self._file.seek(0)
        self._file.write(struct.pack("<12siiffi", b"POINTCACHE2\0", 1, self._points, self._start,
                                     self._rate, self.samples))

    def write(self, positions):
        p = np.ascontiguousarray(positions, dtype="<f4")
        if p.shape != (self._points, 3):
            raise ValueError("positions: expected shape (%d,3), got %s" % (self._points, p.shape))
        self._file.seek(0, 2)
        self._file.write(p.tobytes())
        self.samples += 1

    def close(self):
        if self._file is not None:
            self._write_header()
            self._file.close()
            self._file = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def read_pc2(path):
    """(samples, points, 3) float32 array and (start_frame, sample_rate)."""
    with open(path, "rb") as f:
        magic, version, points, start, rate, samples = struct.unpack("<12siiffi", f.read(32))
        if magic != b"POINTCACHE2\0" or version != 1:
            raise ValueError("%s is not a PC2 file" % path)
        data = np.frombuffer(f.read(), dtype="<f4")
    return data.reshape(samples, points, 3), (start, rate)


class MDDWriter:
    """MDD (big-endian): int32 frames, int32 points, float32 times[frames]
    (seconds), then frames x points x float32[3]. The frame count is fixed
    up front: the times come before the positions."""

    def __init__(self, path, num_points, frames, fps=24.0):
        self._file = open(path, "wb")
        self._points = int(num_points)
        self._frames = list(frames)
        self.samples = 0
        times = np.array([(f - self._frames[0]) / float(fps) for f in self._frames], dtype=">f4")
        self._file.write(struct.pack(">ii", len(self._frames), self._points))
        self._file.write(times.tobytes())

    def write(self, positions):
        p = np.ascontiguousarray(positions, dtype=">f4")
        if p.shape != (self._points, 3):
            raise ValueError("positions: expected shape (%d,3), got %s" % (self._points, p.shape))
        if self.samples >= len(self._frames):
            raise ValueError("MDD: more frames than announced (%d)" % len(self._frames))
        self._file.write(p.tobytes())
        self.samples += 1

    def close(self):
        if self._file is not None:
            self._file.close()
            self._file = None
            if self.samples != len(self._frames):
                raise ValueError("MDD: %d of %d frames written" % (self.samples, len(self._frames)))

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def read_mdd(path):
    """(frames, points, 3) float32 array and the (frames,) times in seconds."""
    with open(path, "rb") as f:
        frames, points = struct.unpack(">ii", f.read(8))
        times = np.frombuffer(f.read(4 * frames), dtype=">f4").astype(np.float32)
        data = np.frombuffer(f.read(), dtype=">f4").astype(np.float32)
    if data.size != frames * points * 3:
        raise ValueError("%s is truncated" % path)
    return data.reshape(frames, points, 3), times


def writer(fmt, path, num_points, frames, fps=24.0):
    """A PC2 or MDD writer for the frames (a list of frame numbers)."""
    if fmt == "PC2":
        return PC2Writer(path, num_points, frames[0])
    if fmt == "MDD":
        return MDDWriter(path, num_points, frames, fps)
    raise ValueError("format: expected 'PC2' or 'MDD', got %r" % fmt)


def merge(fmt, paths, out, fps=24.0):
    """Concatenates chunk caches (consecutive frame ranges, in order) into one
    file, byte for byte what one writer of all frames writes."""
    if fmt == "PC2":
        parts = [read_pc2(p) for p in paths]
        points = parts[0][0].shape[1]
        start, rate = parts[0][1]
        expected = start
        with PC2Writer(out, points, start, rate) as w:
            for data, (s, r) in parts:
                if data.shape[1] != points or abs(s - expected) > 1e-6 or r != rate:
                    raise ValueError("chunks do not follow each other (start %g, expected %g)"
                                     % (s, expected))
                for frame in data:
                    w.write(frame)
                expected = s + rate * data.shape[0]
        return
    if fmt == "MDD":
        parts = [read_mdd(p) for p in paths]
        points = parts[0][0].shape[1]
        frames = sum(d.shape[0] for d, _ in parts)
        first = parts[0][1]
        with MDDWriter(out, points, [first[0] * fps + i for i in range(frames)], fps) as w:
            for data, _ in parts:
                for frame in data:
                    w.write(frame)
        return
    raise ValueError("format: expected 'PC2' or 'MDD', got %r" % fmt)


def merge_chunks(out, fps=24.0):
    """Joins the farm chunks OUT.chunk-I-of-N (all N of them) into OUT,
    written under a temporary name and renamed when complete, then deletes
    the chunks; returns N. fps: the scene's, for MDD's times (each chunk's
    start at 0). Raises ValueError naming what is missing; a failed merge
    leaves no file."""
    chunks = sorted(glob.glob(glob.escape(out) + ".chunk-*-of-*"))
    if not chunks:
        raise ValueError("no chunks for %s" % out)
    count = int(chunks[0].rsplit("-of-", 1)[1])
    if len(chunks) != count:
        raise ValueError("%d of %d chunks of %s are there" % (len(chunks), count, out))
    fmt = "MDD" if out.lower().endswith(".mdd") else "PC2"
    try:
        merge(fmt, chunks, out + ".part", fps)
        os.replace(out + ".part", out)
    except BaseException:
        if os.path.exists(out + ".part"):
            os.remove(out + ".part")
        raise
    for c in chunks:
        os.remove(c)
    return count
