"""PathNet's training target, and the hand prior it is measured against.

The data set's `path` array is the optimal prefix rasterised (1 on its cells,
0 elsewhere): a thin line between small target regions. Measured with the
planner (`nngtl bench ... --strategies nn-oracle,nn-regions`, docs/benchmark.md),
sampling from that mask is worse than a hand-made heatmap of Gaussian blobs
on the formula's regions, because what saves iterations is landing inside
the regions the run must visit, not on the line between them. So the
`target` label is aimed at those regions:

    target = max(FLOOR,
                 exp(-d_R^2 / (2 REGION_SD^2)),
                 PATH_WEIGHT * exp(-d_P^2 / (2 PATH_SD^2)))

with `d_R` the distance in cells to the nearest cell of a region the optimal
prefix visits (a region channel the path passes within one cell of) and
`d_P` the distance to the nearest path cell. The blobs have the hand prior's
width and floor (`REGION_SD`, `FLOOR`: `BLOB_SD_CELLS` and `BLOB_FLOOR` in
`src/sampling/ablation.rs`), but only on the regions the optimal run visits
(the prior has every region the formula reads, also those it must avoid),
and the path adds a faint corridor between them. Soft targets, trained with
plain binary cross entropy: the net's output estimates the target.

The `route` label is the `sharp` label with the corridor at the regions'
weight (`ROUTE_WEIGHT`, so 1 on the path's cells after squaring): on a
floor plan the way through the doors matters as much as where the regions
are, and C-2, which draws in the rectangle between the tree and the
target, then draws along that way.

The `sharp` label is the target squared, value by value (floor 0.0025,
corridor peak 0.09, blobs of sd REGION_SD / sqrt 2): C-2 draws in
proportion to the heatmap, so a net that estimates it puts, against the
floor, the weight on the regions that the target label's estimate has
only when raised to the power 2 (`[planner] heat_power = 2`), which was
measured to cut nn's iterations by about 40% (docs/benchmark.md, "Sharper heatmaps").

Distances are exact (Euclidean, in cells) up to the radius where the term
falls under the floor, computed by two separable passes of shifts, batched
in numpy.
"""

from __future__ import annotations

import numpy as np

REGION_SD = 3.0
PATH_SD = 1.5
PATH_WEIGHT = 0.3
FLOOR = 0.05

# Beyond these radii (cells) each term is below FLOOR.
REGION_RADIUS = 9
PATH_RADIUS = 4

LABELS = ("path", "target", "sharp", "route")

# The `route` label's corridor weight: the optimal prefix weighs as much as
# the regions it visits.
ROUTE_WEIGHT = 1.0


def truncated_sq_distance(mask: np.ndarray, radius: int) -> np.ndarray:
    """Squared Euclidean distance (cells) from every cell to the nearest True
    cell of `mask` ([B, H, W] bool), exact where it is <= radius^2 (inf where
    no True cell lies within the radius in both axes)."""
    mask = np.asarray(mask, dtype=bool)
    inf = np.float32(np.inf)
    row = np.where(mask, np.float32(0), inf).astype(np.float32)
    for dx in range(1, radius + 1):
        d = np.float32(dx * dx)
        row[..., dx:] = np.minimum(row[..., dx:], np.where(mask[..., :-dx], d, inf))
        row[..., :-dx] = np.minimum(row[..., :-dx], np.where(mask[..., dx:], d, inf))
    out = row.copy()
    for dy in range(1, radius + 1):
        d = np.float32(dy * dy)
        out[..., dy:, :] = np.minimum(out[..., dy:, :], row[..., :-dy, :] + d)
        out[..., :-dy, :] = np.minimum(out[..., :-dy, :], row[..., dy:, :] + d)
    return out


def region_channels(map_: np.ndarray) -> np.ndarray:
    """[B, P, H, W] bool: the region channels (1..) of the map tensor."""
    return np.asarray(map_)[:, 1:] == 1


def visited_regions(map_: np.ndarray, path: np.ndarray) -> np.ndarray:
    """[B, H, W] bool: the cells of every region channel the path passes
    within one cell of (the regions the optimal prefix visits)."""
    regions = region_channels(map_)
    near = truncated_sq_distance(np.asarray(path) > 0, 1) <= 2.0
    touched = (regions & near[:, None]).any(axis=(2, 3))  # [B, P]
    return (regions & touched[:, :, None, None]).any(axis=1)


def formula_regions(map_: np.ndarray) -> np.ndarray:
    """[B, H, W] bool: the cells of every region the formula reads (the map
    has channels only for those)."""
    return region_channels(map_).any(axis=1)


def blobs(cells: np.ndarray) -> np.ndarray:
    """The blob term exp(-d^2 / (2 REGION_SD^2)) around `cells`, 0 far away."""
    d2 = truncated_sq_distance(cells, REGION_RADIUS)
    return np.where(np.isfinite(d2), np.exp(-d2 / (2 * REGION_SD**2)), 0).astype(np.float32)


def hand_prior(map_: np.ndarray) -> np.ndarray:
    """The `nn-regions` arm's heatmap ([B, H, W]): blobs on every region the
    formula reads, at least FLOOR (as `region_prior` in Rust, with distances
    between cell centres instead of to the polygon)."""
    return np.maximum(FLOOR, blobs(formula_regions(map_))).astype(np.float32)


def target_label(map_: np.ndarray, path: np.ndarray, path_weight: float = PATH_WEIGHT) -> np.ndarray:
    """The `target` label ([B, H, W] float32 in [FLOOR, 1]) of the module
    documentation, for a batch of map tensors and path masks; the corridor
    peaks at `path_weight`."""
    region = blobs(visited_regions(map_, path))
    dp = truncated_sq_distance(np.asarray(path) > 0, PATH_RADIUS)
    corridor = np.where(np.isfinite(dp), path_weight * np.exp(-dp / (2 * PATH_SD**2)), 0)
    return np.maximum(np.maximum(region, corridor), FLOOR).astype(np.float32)


def label_u8(kind: str, map_: np.ndarray, path: np.ndarray, batch: int = 256) -> np.ndarray:
    """The label `kind` of every instance, as uint8 (value * 255, rounded),
    computed in batches."""
    if kind not in LABELS:
        raise ValueError(f"unknown label {kind!r} (known: {', '.join(LABELS)})")
    n = map_.shape[0]
    out = np.empty(path.shape, dtype=np.uint8)
    for s in range(0, n, batch):
        p = path[s:s + batch]
        if kind == "path":
            v = (np.asarray(p) > 0).astype(np.float32)
        elif kind == "sharp":
            v = np.square(target_label(map_[s:s + batch], p))
        elif kind == "route":
            v = np.square(target_label(map_[s:s + batch], p, ROUTE_WEIGHT))
        else:
            v = target_label(map_[s:s + batch], p)
        out[s:s + batch] = np.rint(v * 255).astype(np.uint8)
    return out
