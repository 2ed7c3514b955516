#!/usr/bin/env python3
"""The example depth-image warp (tests/plugin/example_plugin.c) as a program for
`warpcheck validate --command 'python3 depth_warp.py {base_exr} {target_json} {out}' --out-ext .npy`
(docs/validate-your-warp.md "A program in any language").

Reads the base frame's depth (channel Z) from the EXR, the intrinsics and both poses from the
target JSON, and writes the flow as a float32 H x W x 2 .npy. The arithmetic is element-wise
IEEE double in the same order as the plugin's, so both give the same bits. Needs only numpy: the
EXR is read by the small reader below (scanline files, NONE / ZIPS / ZIP compression, as
OpenEXR's file layout document describes: header attributes, offset table, chunks whose
channels are stored in name order; ZIP = zlib of the bytes split into two interleaved halves
with a delta predictor)."""
import json
import struct
import sys
import zlib

import numpy as np

SAMPLE_BYTES = {0: 4, 1: 2, 2: 4}  # UINT, HALF, FLOAT pixel types: uint32, half, float32
SAMPLE_DTYPE = {0: "<u4", 1: "<f2", 2: "<f4"}
LINES_PER_CHUNK = {0: 1, 2: 1, 3: 16}  # NONE, ZIPS, ZIP


def read_header(f):
    attrs = {}
    while True:
        name = b""
        while (c := f.read(1)) != b"\0":
            name += c
        if not name:
            return attrs
        kind = b""
        while (c := f.read(1)) != b"\0":
            kind += c
        (size,) = struct.unpack("<i", f.read(4))
        attrs[name.decode()] = (kind.decode(), f.read(size))


def channel_list(value):
    channels, at = [], 0
    while value[at] != 0:
        end = value.index(b"\0", at)
        name = value[at:end].decode()
        (ptype,) = struct.unpack("<i", value[end + 1:end + 5])
        channels.append((name, ptype))
        at = end + 17  # name\0, pixel type, pLinear + 3 reserved, x and y sampling
    return channels


def unzip(data, expected):
    raw = np.frombuffer(zlib.decompress(data), dtype=np.uint8)
    if raw.size != expected:
        raise ValueError("bad zip chunk")
    t = (np.cumsum(raw.astype(np.int64)) - 128 * np.arange(raw.size)) % 256  # undo the predictor
    t = t.astype(np.uint8)
    half = (raw.size + 1) // 2
    out = np.empty_like(t)
    out[0::2], out[1::2] = t[:half], t[half:]
    return out.tobytes()


def read_exr_channel(path, wanted):
    with open(path, "rb") as f:
        if struct.unpack("<ii", f.read(8))[0] != 20000630:
            raise ValueError(f"{path}: not an OpenEXR file")
        attrs = read_header(f)
        channels = channel_list(attrs["channels"][1])
        compression = attrs["compression"][1][0]
        x0, y0, x1, y1 = struct.unpack("<iiii", attrs["dataWindow"][1])
        width, height = x1 - x0 + 1, y1 - y0 + 1
        lines = LINES_PER_CHUNK[compression]
        chunks = (height + lines - 1) // lines
        offsets = struct.unpack(f"<{chunks}Q", f.read(8 * chunks))
        plane = np.empty((height, width), dtype=SAMPLE_DTYPE[dict(channels)[wanted]])
        for offset in offsets:
            f.seek(offset)
            y, size = struct.unpack("<ii", f.read(8))
            data = f.read(size)
            n = min(lines, y1 + 1 - y)
            expected = n * width * sum(SAMPLE_BYTES[p] for _, p in channels)
            if compression != 0 and size < expected:
                data = unzip(data, expected)
            at = 0
            for line in range(n):
                for name, ptype in channels:
                    step = width * SAMPLE_BYTES[ptype]
                    if name == wanted:
                        plane[y - y0 + line] = np.frombuffer(data[at:at + step], SAMPLE_DTYPE[ptype])
                    at += step
        return plane


def main():
    base_exr, target_json, out = sys.argv[1:4]
    pair = json.load(open(target_json))
    k = pair["intrinsics"]
    fx, fy, cx, cy = k["fx"], k["fy"], k["cx"], k["cy"]
    b, t = pair["world_from_base"], pair["world_from_target"]
    z = read_exr_channel(base_exr, "Z").astype(np.float64)
    if z.shape != (k["height"], k["width"]):
        raise SystemExit(f"depth is {z.shape}, intrinsics say {k['height']}x{k['width']}")
    v, u = np.meshgrid(np.arange(z.shape[0]) + 0.5, np.arange(z.shape[1]) + 0.5, indexing="ij")
    with np.errstate(invalid="ignore", divide="ignore"):
        x = (u - cx) / fx * z
        y = (v - cy) / fy * z
        d = [b[r][0] * x + b[r][1] * y + b[r][2] * z + b[r][3] - t[r][3] for r in range(3)]
        c = [t[0][r] * d[0] + t[1][r] * d[1] + t[2][r] * d[2] for r in range(3)]
        valid = np.isfinite(z) & (c[2] > 0)
        flow = np.full(z.shape + (2,), np.nan, dtype=np.float32)
        flow[..., 0] = np.where(valid, fx * c[0] / c[2] + cx - u, np.nan).astype(np.float32)
        flow[..., 1] = np.where(valid, fy * c[1] / c[2] + cy - v, np.nan).astype(np.float32)
    with open(out, "wb") as f:  # np.save on a name would append .npy to it
        np.save(f, flow)


if __name__ == "__main__":
    main()
