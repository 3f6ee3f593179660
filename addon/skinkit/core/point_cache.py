# SPDX-License-Identifier: GPL-3.0-or-later
"""Point cache files that Blender's Mesh Cache modifier reads.

PC2 (little-endian): char[12] "POINTCACHE2\\0", int32 version 1, int32 points,
float32 start frame, float32 sample rate, int32 samples; then samples x
points x float32[3].
"""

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
