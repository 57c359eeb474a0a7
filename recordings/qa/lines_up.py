"""Measures screenshots of the web viewer: does what is drawn line up?

    python3 recordings/qa/lines_up.py squares IMAGE
        The picture of a `depth_offsets.py` recording: the width, in pixels,
        of the band the 300 squares' left and right edges make along the
        middle row. One square (every entity drawn at the same place) is a
        band of a few pixels; fails above MAX_BAND.

    python3 recordings/qa/lines_up.py inside IMAGE X0 X1 [SX SY]
        A workspace view between columns X0 and X1 of the picture: finds the
        workspace's bounds (grey lines) and the goal markers (gold discs);
        fails when a goal's centre lies outside the bounds by more than
        MAX_OUTSIDE pixels (every goal is a tree node, inside the
        workspace). With SX SY (the start's place, as fractions of the
        workspace's width and height), also finds the start (the green disc)
        and fails when its centre is more than MAX_OUTSIDE pixels from there:
        use a picture where nothing covers the start (iteration 0), since a
        covered disc's visible part has another centre.

Exit code 0: lines up; 1: does not; 2: the picture is not what was expected.
Needs Pillow (`pip install pillow`).
"""

import sys

from PIL import Image

MAX_BAND = 4
MAX_OUTSIDE = 2.0
GOAL = (255, 200, 0)
START = (0, 200, 110)
GAP = 16


def grey(c):
    """The bounds' grey, or its anti-aliased edge on the white background."""
    return max(c) - min(c) <= 6 and 120 <= c[0] <= 225


def middle(cluster_of):
    """The centre of the first and of the last run of consecutive values."""
    v = sorted(cluster_of)
    runs = [[v[0]]]
    for a in v[1:]:
        if a > runs[-1][-1] + 1:
            runs.append([])
        runs[-1].append(a)
    return sum(runs[0]) / len(runs[0]), sum(runs[-1]) / len(runs[-1])


def near(c, ref, tol):
    return all(abs(a - b) <= tol for a, b in zip(c, ref))


def squares(path):
    im = Image.open(path).convert("RGB")
    w, h = im.size
    y = h // 2
    row = [im.getpixel((x, y)) for x in range(w)]
    # Columns of the square's edges: coloured (not grey UI, not background).
    ink = [x for x, c in enumerate(row) if max(c) - min(c) > 60]
    if not ink:
        print(f"{path}: no square along row {y}")
        return 2
    runs = []
    start = prev = ink[0]
    for x in ink[1:]:
        if x > prev + 1:
            runs.append((start, prev))
            start = x
        prev = x
    runs.append((start, prev))
    left, right = runs[0], runs[-1]
    widths = [left[1] - left[0] + 1, right[1] - right[0] + 1]
    ok = max(widths) <= MAX_BAND
    print(
        f"{path}: left edge {left[0]}..{left[1]} ({widths[0]} px), "
        f"right edge {right[0]}..{right[1]} ({widths[1]} px): "
        + ("one square" if ok else "the squares do not line up")
    )
    return 0 if ok else 1


def blobs(px, w, h, x0, x1, color, tol):
    """The centres and sizes of the connected areas of `color`."""
    pts = {
        (x, y)
        for y in range(h)
        for x in range(x0, min(x1, w))
        if near(px[x, y], color, tol)
    }
    seen = set()
    out = []
    for p in pts:
        if p in seen:
            continue
        blob = [p]
        seen.add(p)
        i = 0
        while i < len(blob):
            x, y = blob[i]
            i += 1
            for q in ((x + 1, y), (x - 1, y), (x, y + 1), (x, y - 1)):
                if q in pts and q not in seen:
                    seen.add(q)
                    blob.append(q)
        cx = sum(q[0] for q in blob) / len(blob)
        cy = sum(q[1] for q in blob) / len(blob)
        out.append((cx, cy, len(blob)))
    return out


def inside(path, x0, x1, start=None):
    im = Image.open(path).convert("RGB")
    w, h = im.size
    px = im.load()
    cols = {}
    for y in range(h):
        for x in range(x0, min(x1, w)):
            if grey(px[x, y]):
                cols[x] = cols.get(x, 0) + 1
    # The bounds' sides are the columns holding the most grey; top and
    # bottom are where the grey of those columns ends, around the middle.
    long_cols = [x for x, n in cols.items() if n > 0.4 * h]
    if len(long_cols) < 2:
        print(f"{path}: no workspace bounds found between columns {x0} and {x1}")
        return 2
    left, right = middle(long_cols)

    def extent(x):
        ys = [y for y in range(h) if grey(px[x, y]) or grey(px[x + 1, y])]
        mid = h // 2
        top = bottom = min(ys, key=lambda y: abs(y - mid))
        ys = set(ys)
        # Gaps where something is drawn over the line (up to GAP pixels).
        while any(top - k in ys for k in range(1, GAP)):
            top -= 1
        while any(bottom + k in ys for k in range(1, GAP)):
            bottom += 1
        return top, bottom

    (t1, b1), (t2, b2) = extent(int(left)), extent(int(right))
    top, bottom = (t1 + t2) / 2, (b1 + b2) / 2
    worst = 0.0
    goals = 0
    for cx, cy, n in blobs(px, w, h, x0, x1, GOAL, 30):
        if n < 6:
            continue  # anti-aliasing specks
        goals += 1
        worst = max(worst, left - cx, cx - right, top - cy, cy - bottom)
    start_text = ""
    start_off = 0.0
    if start is not None:
        starts = [b for b in blobs(px, w, h, x0, x1, START, 30) if b[2] >= 20]
        if not starts:
            print(f"{path}: no start marker between columns {x0} and {x1}")
            return 2
        cx, cy, _ = max(starts, key=lambda b: b[2])
        ex, ey = left + start[0] * (right - left), bottom - start[1] * (bottom - top)
        start_off = max(abs(cx - ex), abs(cy - ey))
        start_text = f"start {start_off:.1f} px from its place; "
    ok = worst <= MAX_OUTSIDE and start_off <= MAX_OUTSIDE
    print(
        f"{path}: bounds x {left:.1f}..{right:.1f}, y {top:.1f}..{bottom:.1f}; "
        f"{start_text}{goals} goal marker(s), the farthest {worst:.1f} px outside: "
        + ("lines up" if ok else "does not line up")
    )
    if start is None and goals == 0:
        print("  (nothing to measure)")
        return 2
    return 0 if ok else 1


def main(argv):
    if len(argv) >= 3 and argv[1] == "squares":
        return squares(argv[2])
    if len(argv) >= 7 and argv[1] == "inside":
        return inside(argv[2], int(argv[3]), int(argv[4]), (float(argv[5]), float(argv[6])))
    if len(argv) >= 5 and argv[1] == "inside":
        return inside(argv[2], int(argv[3]), int(argv[4]))
    print(__doc__)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv))
