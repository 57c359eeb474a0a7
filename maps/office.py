#!/usr/bin/env python3
"""Draw the example office floor as a ROS map_server map: office.pgm + office.yaml.

usage: python3 maps/office.py [OUT_DIR]     (default: the folder of this script)

An 18 m x 10 m floor (5 cm cells) inside a 20 m x 12 m image: outer walls,
a corridor along the middle, six rooms with doors onto it, a round pillar,
tables, a few single-cell specks of sensor noise, a door left half open
(cells touching only at a corner), and unknown (grey) cells outside the
walls. Pure Python, deterministic: the same bytes on every run.
"""
import math
import os
import sys

RES = 0.05            # metres per cell
W, H = 400, 240       # cells: 20 m x 12 m
ORIGIN = (-1.0, -1.0)  # lower-left corner of the image, metres

FREE, OCC, UNKNOWN = 254, 0, 205


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.abspath(__file__))
    grid = [[UNKNOWN] * W for _ in range(H)]  # grid[row][col], row 0 at the top

    def cell(x, y):
        """(row, col) of the map point (x, y) in metres."""
        col = int(math.floor((x - ORIGIN[0]) / RES))
        row = H - 1 - int(math.floor((y - ORIGIN[1]) / RES))
        return row, col

    def fill(x0, y0, x1, y1, v):
        """Cells whose centres lie in [x0, x1] x [y0, y1] (metres)."""
        for row in range(H):
            yc = ORIGIN[1] + (H - 1 - row + 0.5) * RES
            if not (y0 <= yc <= y1):
                continue
            for col in range(W):
                xc = ORIGIN[0] + (col + 0.5) * RES
                if x0 <= xc <= x1:
                    grid[row][col] = v

    def disc(cx, cy, r, v):
        for row in range(H):
            yc = ORIGIN[1] + (H - 1 - row + 0.5) * RES
            for col in range(W):
                xc = ORIGIN[0] + (col + 0.5) * RES
                if (xc - cx) ** 2 + (yc - cy) ** 2 <= r * r:
                    grid[row][col] = v

    t = 0.15  # wall thickness
    # The floor: free inside the outer walls (0..18 x 0..10 m).
    fill(0.0, 0.0, 18.0, 10.0, FREE)
    # Outer walls.
    fill(-t, -t, 18.0 + t, 0.0, OCC)
    fill(-t, 10.0, 18.0 + t, 10.0 + t, OCC)
    fill(-t, -t, 0.0, 10.0 + t, OCC)
    fill(18.0, -t, 18.0 + t, 10.0 + t, OCC)
    # The corridor y in [4, 6]: walls along it, with doors.
    fill(0.0, 4.0 - t, 18.0, 4.0, OCC)
    fill(0.0, 6.0, 18.0, 6.0 + t, OCC)
    # Room walls: three rooms above (x 0-6, 6-12, 12-18), three below.
    for x in (6.0, 12.0):
        fill(x, 6.0, x + t, 10.0, OCC)
        fill(x, 0.0, x + t, 4.0, OCC)
    # Doors (1 m wide) onto the corridor.
    for x0 in (2.5, 8.5, 14.5):
        fill(x0, 6.0 - 0.01, x0 + 1.0, 6.0 + t + 0.01, FREE)
        fill(x0 + 0.5, 4.0 - t - 0.01, x0 + 1.5, 4.0 + 0.01, FREE)
    # A round pillar in the lower-right room, and tables.
    disc(15.0, 2.0, 0.5, OCC)
    fill(1.0, 7.5, 3.0, 8.5, OCC)     # meeting table, upper-left room
    fill(7.0, 1.0, 8.0, 2.5, OCC)     # desk block, lower-middle room
    fill(13.0, 8.0, 16.0, 8.6, OCC)   # lab bench, upper-right room
    # A door in the upper-middle room's partition left half open: a
    # diagonal run of cells that touch only at their corners.
    fill(6.0, 8.0, 6.0 + t, 9.0, FREE)
    r0, c0 = cell(6.05, 9.0)
    for k in range(12):
        grid[r0 + k][c0 + k] = OCC
    # Sensor noise: single occupied cells, and one unknown cell, in rooms.
    for x, y in ((4.0, 2.0), (10.5, 8.8), (16.7, 3.6), (9.3, 2.9)):
        r, c = cell(x, y)
        grid[r][c] = OCC
    r, c = cell(3.3, 1.4)
    grid[r][c] = UNKNOWN

    with open(os.path.join(out, "office.pgm"), "wb") as f:
        f.write(b"P5\n# nngtl example office floor (maps/office.py)\n%d %d\n255\n" % (W, H))
        f.write(bytes(v for row in grid for v in row))
    with open(os.path.join(out, "office.yaml"), "w") as f:
        f.write("image: office.pgm\n")
        f.write("mode: trinary\n")
        f.write("resolution: %.2f\n" % RES)
        f.write("origin: [%.1f, %.1f, 0.0]\n" % ORIGIN)
        f.write("negate: 0\n")
        f.write("occupied_thresh: 0.65\n")
        f.write("free_thresh: 0.196\n")


if __name__ == "__main__":
    main()
