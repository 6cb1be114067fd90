#!/usr/bin/env python3
"""Writes assets/masks/sphlux_logo.png, the film mask of the ch. 4 mirror scenes
(steamed_mirror, mirror_condensation; the dissertation's "impregnated SCA logo", Fig. 4.6, 4.7).

A greyscale PNG, 256 x 128, 8 bits: white (255) = the mirror holds its full film (m^max_t =
rho_w A_t delta_max), black (0) = the impregnated logo, which holds none and stays clear while
the rest fogs (`phase::atlas` multiplies m^max_t by the mask). The logo is the word SPHLUX in
thick block letters (a 5 x 7 font, 6 x 9 px per font pixel, thickened by one pixel) inside a frame.

Only the standard library: zlib and struct. Run from anywhere:
    python3 scripts/make_mask.py [OUT]        (default: assets/masks/sphlux_logo.png)
"""

import os
import struct
import sys
import zlib

WIDTH, HEIGHT = 256, 128
UNIT_X, UNIT_Y = 6, 9  # pixels per font pixel

FONT = {
    "S": [" ####", "#    ", "#    ", " ### ", "    #", "    #", "#### "],
    "P": ["#### ", "#   #", "#   #", "#### ", "#    ", "#    ", "#    "],
    "H": ["#   #", "#   #", "#   #", "#####", "#   #", "#   #", "#   #"],
    "L": ["#    ", "#    ", "#    ", "#    ", "#    ", "#    ", "#####"],
    "U": ["#   #", "#   #", "#   #", "#   #", "#   #", "#   #", " ### "],
    "X": ["#   #", "#   #", " # # ", "  #  ", " # # ", "#   #", "#   #"],
}


def logo():
    """Rows of 0/255 values: the word and the frame black, the rest white."""
    ink = [[False] * WIDTH for _ in range(HEIGHT)]
    word = "SPHLUX"
    cols = len(word) * 6 - 1
    x0 = (WIDTH - cols * UNIT_X) // 2
    y0 = (HEIGHT - 7 * UNIT_Y) // 2
    for k, ch in enumerate(word):
        for r, row in enumerate(FONT[ch]):
            for c, cell in enumerate(row):
                if cell != "#":
                    continue
                for y in range(y0 + r * UNIT_Y, y0 + (r + 1) * UNIT_Y):
                    for x in range(x0 + (k * 6 + c) * UNIT_X, x0 + (k * 6 + c + 1) * UNIT_X):
                        ink[y][x] = True
    # Thicken the strokes by one pixel.
    thick = [row[:] for row in ink]
    for y in range(HEIGHT):
        for x in range(WIDTH):
            if ink[y][x]:
                for dy in (-1, 0, 1):
                    for dx in (-1, 0, 1):
                        if 0 <= y + dy < HEIGHT and 0 <= x + dx < WIDTH:
                            thick[y + dy][x + dx] = True
    # A frame 5 px thick, 8 px inside the border.
    for y in range(HEIGHT):
        for x in range(WIDTH):
            d = min(x, y, WIDTH - 1 - x, HEIGHT - 1 - y)
            if 8 <= d < 13:
                thick[y][x] = True
    return [[0 if v else 255 for v in row] for row in thick]


def png(rows):
    """An 8-bit greyscale PNG of `rows`."""

    def chunk(kind, data):
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))

    raw = b"".join(b"\x00" + bytes(row) for row in rows)
    header = struct.pack(">IIBBBBB", len(rows[0]), len(rows), 8, 0, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", header)
        + chunk(b"IDAT", zlib.compress(raw, 9))
        + chunk(b"IEND", b"")
    )


def main():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(root, "assets", "masks", "sphlux_logo.png")
    with open(out, "wb") as f:
        f.write(png(logo()))
    print(out)


if __name__ == "__main__":
    main()
