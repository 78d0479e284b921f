#!/usr/bin/env python3
"""Writes the PNG seed corpus of fuzz_png_depth (and the tiny PNG that fuzz_tum_depth_list
embeds) with zlib and struct only. Re-run after editing; the output is deterministic:
    python3 tests/fuzz/make_png_seeds.py tests/fuzz/corpus/png_depth
"""
import os
import struct
import sys
import zlib


def chunk(kind, payload):
    body = kind + payload
    return struct.pack(">I", len(payload)) + body + struct.pack(">I", zlib.crc32(body) & 0xFFFFFFFF)


def png(width, height, rows, bit_depth=16, color_type=0, interlace=0, extra=b"", level=9):
    """rows: raw scanlines, each with its filter byte first (already interlaced if asked)."""
    ihdr = struct.pack(">IIBBBBB", width, height, bit_depth, color_type, 0, 0, interlace)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + extra +
            chunk(b"IDAT", zlib.compress(b"".join(rows), level)) + chunk(b"IEND", b""))


def grey16_rows(width, height, value, filter_type=0):
    rows = []
    for y in range(height):
        pixels = b"".join(struct.pack(">H", (value(x, y)) & 0xFFFF) for x in range(width))
        rows.append(bytes([filter_type]) + pixels)
    return rows


def adam7_rows(width, height, value):
    # Pass origins and steps of Adam7: each pass is a small image of its own, scanlines unfiltered.
    passes = [(0, 0, 8, 8), (4, 0, 8, 8), (0, 4, 4, 8), (2, 0, 4, 4), (0, 2, 2, 4), (1, 0, 2, 2), (0, 1, 1, 2)]
    rows = []
    for x0, y0, dx, dy in passes:
        xs = list(range(x0, width, dx))
        for y in range(y0, height, dy):
            if xs:
                rows.append(b"\x00" + b"".join(struct.pack(">H", value(x, y) & 0xFFFF) for x in xs))
    return rows


def ramp(x, y):
    return 1000 + 37 * x + 311 * y


def seeds():
    out = {}
    out["valid_4x3_grey16.png"] = png(4, 3, grey16_rows(4, 3, ramp))
    out["valid_640x480_zero.png"] = png(640, 480, grey16_rows(640, 480, lambda x, y: 0))
    out["valid_1x1_max.png"] = png(1, 1, grey16_rows(1, 1, lambda x, y: 65535))
    out["valid_9x5_sub_filter.png"] = png(9, 5, grey16_rows(9, 5, ramp, filter_type=1))
    out["valid_9x9_interlaced.png"] = png(9, 9, adam7_rows(9, 9, ramp), interlace=1)
    text = chunk(b"tEXt", b"Comment\x00depth in 1/5000 m")
    out["valid_5x2_text_chunk.png"] = png(5, 2, grey16_rows(5, 2, ramp), extra=text)
    # Wrong pixel formats: refused by read_header.
    out["grey8_4x3.png"] = png(4, 3, [b"\x00" + bytes(range(4))] * 3, bit_depth=8)
    out["rgb16_2x2.png"] = png(2, 2, [b"\x00" + b"\x01\x02" * 6] * 2, color_type=2)
    # Broken files.
    good = out["valid_4x3_grey16.png"]
    out["truncated_in_idat.png"] = good[: len(good) - 20]
    out["signature_only.png"] = good[:8]
    bad_crc = bytearray(good)
    bad_crc[29] ^= 0xFF  # last CRC byte of IHDR
    out["bad_ihdr_crc.png"] = bytes(bad_crc)
    out["too_little_data_4x30.png"] = png(4, 30, grey16_rows(4, 3, ramp))
    out["huge_header_20000x1.png"] = png(20000, 1, grey16_rows(1, 1, ramp))
    out["not_a_png.txt"] = b"1305031102.175304 depth/1305031102.175304.png\n"
    return out


def main():
    target = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "corpus", "png_depth")
    os.makedirs(target, exist_ok=True)
    for name, data in sorted(seeds().items()):
        with open(os.path.join(target, name), "wb") as f:
            f.write(data)
    if "--c-array" in sys.argv:
        data = seeds()["valid_4x3_grey16.png"]
        print(", ".join("0x%02x" % b for b in data))


if __name__ == "__main__":
    main()
