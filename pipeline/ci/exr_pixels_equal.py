#!/usr/bin/env python3
"""exr_pixels_equal.py A.exr B.exr: exit 0 when two uncompressed scanline OpenEXR files hold the
same pixels bit for bit (headers, which carry command lines and times, may differ), 1 otherwise.

Only what slurm_test.sh needs (`render --compression none`): single-part scanline files with
NONE compression, where every block is one scanline and the blocks follow the offset table.
"""
import struct
import sys


def pixel_blocks(path):
    with open(path, "rb") as f:
        data = f.read()
    if data[:4] != b"\x76\x2f\x31\x01":
        raise ValueError("%s: not an OpenEXR file" % path)
    if struct.unpack_from("<I", data, 4)[0] & 0x1e00:  # tiled, long names, deep, multipart
        raise ValueError("%s: not a plain single-part scanline file" % path)
    pos, attrs = 8, {}
    while data[pos] != 0:
        name_end = data.index(b"\0", pos)
        type_end = data.index(b"\0", name_end + 1)
        size = struct.unpack_from("<i", data, type_end + 1)[0]
        value_at = type_end + 5
        attrs[data[pos:name_end].decode()] = data[value_at:value_at + size]
        pos = value_at + size
    pos += 1
    if attrs.get("compression") != b"\0":
        raise ValueError("%s: compressed (render with --compression none)" % path)
    x0, y0, x1, y1 = struct.unpack("<4i", attrs["dataWindow"])
    blocks = y1 - y0 + 1  # NONE: one scanline a block
    return attrs["dataWindow"], attrs["channels"], data[pos + 8 * blocks:]


def main():
    try:
        a, b = pixel_blocks(sys.argv[1]), pixel_blocks(sys.argv[2])
    except (OSError, ValueError, KeyError, IndexError, struct.error) as e:
        print("exr_pixels_equal: %s" % e, file=sys.stderr)
        return 1
    for what, x, y in (("data window", a[0], b[0]), ("channels", a[1], b[1]), ("pixels", a[2], b[2])):
        if x != y:
            print("exr_pixels_equal: %s and %s differ in their %s" % (sys.argv[1], sys.argv[2], what),
                  file=sys.stderr)
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
