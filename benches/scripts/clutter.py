#!/usr/bin/env python3
"""Dense clutter as a ROS map: an N x N occupancy grid at 0.05 m with a share
of its cells occupied at random, outside five clearings (the start, the two
regions, the centre and the corner opposite the regions), for the guides'
set-up at scale (docs/real-maps.md, "The automatic guide").

    python3 benches/scripts/clutter.py DIR N [--occupied 0.2] [--seed 1]
    nngtl import-map DIR/cN.yaml --regions DIR/cN_regions.toml --out DIR/cN.toml

Writes DIR/cN.pgm, DIR/cN.yaml and DIR/cN_regions.toml (task `<> l1 && <> l2`,
0.6 m square regions). Deterministic from the seed.
"""
import argparse
import os
import random

RES = 0.05


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir")
    ap.add_argument("n", type=int)
    ap.add_argument("--occupied", type=float, default=0.2)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    n, side = a.n, a.n * RES
    rng = random.Random(a.seed)
    start = (1.0, side - 1.0)
    l1 = (side - 1.0, 1.0)
    l2 = (side - 1.0, side - 1.0)
    clearings = [start, l1, l2, (side / 2, side / 2), (1.0, 1.0)]
    rows = []
    for r in range(n):
        y = (n - 1 - r + 0.5) * RES  # image rows run top down
        row = bytearray()
        for c in range(n):
            x = (c + 0.5) * RES
            clear = any((x - cx) ** 2 + (y - cy) ** 2 <= 0.75**2 for cx, cy in clearings)
            row.append(0 if (not clear and rng.random() < a.occupied) else 254)
        rows.append(bytes(row))
    os.makedirs(a.dir, exist_ok=True)
    stem = os.path.join(a.dir, f"c{n}")
    with open(stem + ".pgm", "wb") as f:
        f.write(b"P5\n%d %d\n255\n" % (n, n))
        f.write(b"".join(rows))
    with open(stem + ".yaml", "w") as f:
        f.write(
            f"image: c{n}.pgm\nresolution: {RES}\norigin: [0.0, 0.0, 0.0]\n"
            "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"
        )

    def square(c):
        (x, y), h = c, 0.3
        return f"[[{x - h:.2f},{y - h:.2f}],[{x + h:.2f},{y - h:.2f}],[{x + h:.2f},{y + h:.2f}],[{x - h:.2f},{y + h:.2f}]]"

    with open(stem + "_regions.toml", "w") as f:
        f.write(
            f'formula = "<> l1 && <> l2"\n[workspace]\nstart = [{start[0]}, {start[1]}]\n\n'
            f'[[workspace.regions]]\nlabel = "l1"\npolygon = {square(l1)}\n\n'
            f'[[workspace.regions]]\nlabel = "l2"\npolygon = {square(l2)}\n'
        )


if __name__ == "__main__":
    main()
