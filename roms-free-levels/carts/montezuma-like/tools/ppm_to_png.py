#!/usr/bin/env python3
"""Converts binary PPM (P6) screenshots to PNG, enlarged k times (Python standard library only). CC0.
Run: python3 ppm_to_png.py SCALE OUT_DIR FILE.ppm...   (writes OUT_DIR/FILE.png)"""
import os
import struct
import sys
import zlib


def read_ppm(path):
    data = open(path, "rb").read()
    parts = data.split(maxsplit=4)
    if parts[0] != b"P6" or parts[3] != b"255":
        raise SystemExit("%s: not an 8-bit P6 PPM" % path)
    width, height = int(parts[1]), int(parts[2])
    pixels = parts[4]
    if len(pixels) != width * height * 3:
        raise SystemExit("%s: %d pixel bytes, expected %d" % (path, len(pixels), width * height * 3))
    return width, height, pixels


def chunk(kind, payload):
    return struct.pack(">I", len(payload)) + kind + payload + struct.pack(">I", zlib.crc32(kind + payload))


def write_png(path, width, height, pixels, scale):
    rows = []
    for y in range(height):
        row = pixels[3 * width * y:3 * width * (y + 1)]
        wide = b"".join(row[3 * x:3 * x + 3] * scale for x in range(width))
        rows.extend([b"\x00" + wide] * scale)
    header = struct.pack(">IIBBBBB", width * scale, height * scale, 8, 2, 0, 0, 0)
    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(b"".join(rows), 9))
    open(path, "wb").write(png + chunk(b"IEND", b""))


def main():
    scale, out_dir = int(sys.argv[1]), sys.argv[2]
    for path in sys.argv[3:]:
        width, height, pixels = read_ppm(path)
        name = os.path.splitext(os.path.basename(path))[0] + ".png"
        write_png(os.path.join(out_dir, name), width, height, pixels, scale)


main()
