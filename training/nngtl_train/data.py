"""Loading the `nngtl dataset` output and serving augmented samples.

A dataset directory holds `manifest.json` and the shards it lists
(`shard-00000.npz`, ...). Every shard is checked against the sha256 in the
manifest before it is read; a mismatch, a missing file or an array of the wrong
shape raises `DatasetError` naming the file.

Split: the held-out set is the LAST `ceil(0.1 * N)` instances by index (at
least one when N >= 2), the training set the rest. The Rust generator draws
instance i from seed (base seed, i), so the split is stable when a dataset is
regenerated with the same seed and does not depend on the shard layout.

Augmentation: each training sample gets one of the eight dihedral transforms
of the square grid, drawn from a generator seeded by (seed, epoch, index), so
a run is reproducible whatever the order in which samples are fetched. Map
channels and the path mask are transformed together; the automaton graph is
left unchanged (a rotated or mirrored workspace has the same task).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from dataclasses import dataclass, field

import numpy as np
import torch

# Arrays every shard must hold, with their rank (other members, e.g. `expert`, are ignored).
SHARD_ARRAYS = {
    "map": 4,
    "path": 3,
    "node_feat": 3,
    "adj": 3,
    "node_mask": 2,
    "state_label": 2,
    "num_states": 1,
    "num_nodes": 1,
    "seed": 1,
    "expert_cost": 1,
}

HELD_OUT_FRACTION = 0.1


class DatasetError(Exception):
    """A dataset directory that cannot be used, with the offending file named."""


def sha256_file(path: str) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


@dataclass
class Maxima:
    states: int
    transitions: int
    nodes: int
    props: int
    node_features: int
    grid: int

    def as_dict(self) -> dict:
        return dict(self.__dict__)


@dataclass
class DatasetArrays:
    """All instances of a dataset in memory, in the dtypes of the shards."""

    directory: str
    manifest: dict
    manifest_sha256: str
    maxima: Maxima
    map: np.ndarray  # int8 [N, 8, G, G]
    path: np.ndarray  # uint8 [N, G, G]
    node_feat: np.ndarray  # float32 [N, NMAX, F]
    adj: np.ndarray  # uint8 [N, NMAX, NMAX]
    node_mask: np.ndarray  # uint8 [N, NMAX]
    state_label: np.ndarray  # uint8 [N, S]
    num_states: np.ndarray  # int32 [N]
    num_nodes: np.ndarray  # int32 [N]
    seed: np.ndarray  # uint64 [N]
    expert_cost: np.ndarray  # float32 [N]
    shard_files: list = field(default_factory=list)
    # PathNet's training target (uint8, value * 255) and its kind
    # (`labels.LABELS`); None: the path mask itself.
    label: np.ndarray | None = None
    label_kind: str = "path"

    def __len__(self) -> int:
        return int(self.map.shape[0])


def _maxima_from(manifest: dict, first: dict, manifest_path: str) -> Maxima:
    """Maxima from the manifest, cross-checked with the first shard's shapes."""
    m = manifest.get("maxima", {})
    node_feat = first["node_feat"]
    shapes = Maxima(
        states=int(first["state_label"].shape[1]),
        transitions=int(m.get("transitions", node_feat.shape[1] - first["state_label"].shape[1] - 1)),
        nodes=int(node_feat.shape[1]),
        props=int(first["map"].shape[1]) - 1,
        node_features=int(node_feat.shape[2]),
        grid=int(first["map"].shape[2]),
    )
    for key in ("states", "nodes", "props", "node_features", "grid"):
        if key in m and int(m[key]) != getattr(shapes, key):
            raise DatasetError(
                f"{manifest_path}: maxima.{key} = {m[key]} but the shard arrays have {getattr(shapes, key)}"
            )
    return shapes


def load_dataset(directory: str, verify: bool = True) -> DatasetArrays:
    """Reads a dataset directory fully into memory (verifying sha256 first)."""
    manifest_path = os.path.join(directory, "manifest.json")
    if not os.path.isfile(manifest_path):
        raise DatasetError(f"{manifest_path}: no manifest.json in the dataset directory")
    with open(manifest_path, "rb") as f:
        raw = f.read()
    try:
        manifest = json.loads(raw)
    except json.JSONDecodeError as e:
        raise DatasetError(f"{manifest_path}: not valid JSON ({e})") from e
    shards = manifest.get("shards")
    if not isinstance(shards, list) or not shards:
        raise DatasetError(f"{manifest_path}: the manifest lists no shards")

    parts: dict[str, list] = {k: [] for k in SHARD_ARRAYS}
    files = []
    for entry in shards:
        name = entry.get("file")
        if not name:
            raise DatasetError(f"{manifest_path}: a shard entry has no 'file'")
        path = os.path.join(directory, name)
        if not os.path.isfile(path):
            raise DatasetError(f"{path}: shard listed in the manifest is missing")
        if verify:
            want = str(entry.get("sha256", "")).lower()
            got = sha256_file(path)
            if want != got:
                raise DatasetError(
                    f"{path}: sha256 mismatch (manifest says {want or 'nothing'}, file has {got}); "
                    "the shard is corrupt or does not belong to this manifest"
                )
        try:
            with np.load(path, allow_pickle=False) as z:
                arrays = {k: z[k] for k in SHARD_ARRAYS if k in z.files}
        except Exception as e:  # zip or npy format errors
            raise DatasetError(f"{path}: cannot be read as .npz ({e})") from e
        for k, rank in SHARD_ARRAYS.items():
            if k not in arrays:
                raise DatasetError(f"{path}: array '{k}' is missing")
            if arrays[k].ndim != rank:
                raise DatasetError(f"{path}: array '{k}' has rank {arrays[k].ndim}, expected {rank}")
        n = arrays["map"].shape[0]
        for k, a in arrays.items():
            if a.shape[0] != n:
                raise DatasetError(f"{path}: array '{k}' holds {a.shape[0]} instances, 'map' holds {n}")
        if "count" in entry and int(entry["count"]) != n:
            raise DatasetError(f"{path}: manifest says {entry['count']} instances, the shard holds {n}")
        for k, a in arrays.items():
            parts[k].append(a)
        files.append(name)

    first = {k: v[0] for k, v in parts.items()}
    maxima = _maxima_from(manifest, first, manifest_path)
    joined = {}
    for k, v in parts.items():
        shapes = {a.shape[1:] for a in v}
        if len(shapes) != 1:
            raise DatasetError(f"{manifest_path}: shards disagree on the shape of '{k}': {sorted(shapes)}")
        joined[k] = np.concatenate(v, axis=0) if len(v) > 1 else v[0]
    total = joined["map"].shape[0]
    if "count" in manifest and int(manifest["count"]) != total:
        raise DatasetError(f"{manifest_path}: manifest count {manifest['count']} but the shards hold {total}")
    return DatasetArrays(
        directory=directory,
        manifest=manifest,
        manifest_sha256=hashlib.sha256(raw).hexdigest(),
        maxima=maxima,
        shard_files=files,
        **joined,
    )


def join_datasets(parts: list) -> tuple:
    """Several data sets as one, in order, and each one's index range.

    Returns (joined, [(start, end), ...]). The joined set's manifest lists
    the parts (directory, manifest sha256, count, seed, generator); its
    `manifest_sha256` is the sha256 of the parts' hashes, one per line. One
    part is returned as it is.
    """
    if len(parts) == 1:
        return parts[0], [(0, len(parts[0]))]
    first = parts[0]
    for p in parts[1:]:
        if p.maxima != first.maxima:
            raise DatasetError(
                f"{p.directory}: its maxima {p.maxima.as_dict()} differ from {first.directory}'s "
                f"{first.maxima.as_dict()}; the data sets cannot be trained on together")
    ranges, start = [], 0
    for p in parts:
        ranges.append((start, start + len(p)))
        start += len(p)
    arrays = {k: np.concatenate([getattr(p, k) for p in parts], axis=0) for k in SHARD_ARRAYS}
    manifest = {
        "parts": [{"directory": os.path.abspath(p.directory), "manifest_sha256": p.manifest_sha256,
                   "count": len(p), "seed": p.manifest.get("seed"),
                   "options": p.manifest.get("options"), "generator": p.manifest.get("generator")}
                  for p in parts],
        "count": start,
        "seed": [p.manifest.get("seed") for p in parts],
        "nngtl_version": first.manifest.get("nngtl_version"),
    }
    sha = hashlib.sha256("\n".join(p.manifest_sha256 for p in parts).encode()).hexdigest()
    joined = DatasetArrays(directory=",".join(p.directory for p in parts), manifest=manifest,
                           manifest_sha256=sha, maxima=first.maxima,
                           shard_files=[os.path.join(p.directory, f) for p in parts for f in p.shard_files],
                           **arrays)
    return joined, ranges


def split_ranges(ranges: list, held_out_fraction: float = HELD_OUT_FRACTION) -> tuple:
    """(train, held_out, per-part held-out) over joined index ranges: each part's
    held-out set is its own last ceil(f*n) instances (split_indices per part)."""
    train, held, per_part = [], [], []
    for start, end in ranges:
        t, h = split_indices(end - start, held_out_fraction)
        train.append(t + start)
        held.append(h + start)
        per_part.append(h + start)
    return np.concatenate(train), np.concatenate(held), per_part


def split_indices(n: int, held_out_fraction: float = HELD_OUT_FRACTION) -> tuple[np.ndarray, np.ndarray]:
    """(train, held_out) index arrays: the held-out set is the last ceil(f*n) instances."""
    if n < 2:
        return np.arange(n), np.arange(0)
    h = min(n - 1, max(1, int(math.ceil(held_out_fraction * n))))
    return np.arange(n - h), np.arange(n - h, n)


# ----- dihedral transforms -------------------------------------------------

def dihedral(a: np.ndarray, k: int) -> np.ndarray:
    """Transform k in 0..8 of the last two (square) axes of `a`.

    k % 4 = number of counter-clockwise quarter turns (np.rot90 on the image
    as displayed, row 0 at the top), then, if k >= 4, a left-right mirror
    (columns reversed). k = 0 is the identity. A cell (r, c) of an n x n grid
    goes to:
      0: (r, c)          1: (n-1-c, r)      2: (n-1-r, n-1-c)  3: (c, n-1-r)
      4: (r, n-1-c)      5: (n-1-c, n-1-r)  6: (n-1-r, c)      7: (c, r)
    """
    if not 0 <= k < 8:
        raise ValueError(f"dihedral transform index {k} not in 0..8")
    out = np.rot90(a, k % 4, axes=(-2, -1))
    if k >= 4:
        out = out[..., ::-1]
    return np.ascontiguousarray(out)


def dihedral_cell(r: int, c: int, n: int, k: int) -> tuple[int, int]:
    """Where cell (r, c) of an n x n grid lands under `dihedral(., k)`."""
    for _ in range(k % 4):
        r, c = n - 1 - c, r
    if k >= 4:
        c = n - 1 - c
    return r, c


class NngtlDataset(torch.utils.data.Dataset):
    """Samples of a subset of a `DatasetArrays` as float32 tensors.

    With `augment`, sample i in epoch e uses the dihedral transform drawn from
    numpy's generator seeded by (seed, e, i); call `set_epoch` before each epoch.
    """

    def __init__(self, data: DatasetArrays, indices, augment: bool = False, seed: int = 0):
        self.data = data
        self.indices = np.asarray(indices, dtype=np.int64)
        self.augment = augment
        self.seed = int(seed)
        self.epoch = 0

    def set_epoch(self, epoch: int) -> None:
        self.epoch = int(epoch)

    def __len__(self) -> int:
        return len(self.indices)

    def transform_of(self, i: int) -> int:
        if not self.augment:
            return 0
        rng = np.random.default_rng([self.seed, self.epoch, int(self.indices[i])])
        return int(rng.integers(0, 8))

    def __getitem__(self, i: int) -> dict:
        d = self.data
        j = int(self.indices[i])
        k = self.transform_of(i)
        m = dihedral(d.map[j], k).astype(np.float32)
        p = dihedral(d.path[j], k).astype(np.float32)
        y = p if d.label is None else dihedral(d.label[j], k).astype(np.float32) / 255.0
        return {
            "map": torch.from_numpy(m),
            "path": torch.from_numpy(p),
            "label": torch.from_numpy(y),
            "node_feat": torch.from_numpy(np.ascontiguousarray(d.node_feat[j], dtype=np.float32)),
            "adj": torch.from_numpy(d.adj[j].astype(np.float32)),
            "node_mask": torch.from_numpy(d.node_mask[j].astype(np.float32)),
            "state_label": torch.from_numpy(d.state_label[j].astype(np.float32)),
            "num_states": torch.tensor(int(d.num_states[j]), dtype=torch.int64),
            "index": torch.tensor(j, dtype=torch.int64),
            "transform": torch.tensor(k, dtype=torch.int64),
        }


def attach_label(data: DatasetArrays, kind: str, parts: list | None = None) -> DatasetArrays:
    """Computes PathNet's training target `kind` (`labels.LABELS`) for every
    instance and keeps it in `data` (served as the samples' `label`).

    `parts`, `[((start, end), kind), ...]`, gives index ranges a label of
    their own (a joined data set's parts, see `join_datasets`); the rest get
    `kind`. `label_kind` then names each kind with its range."""
    from . import labels as L

    n = len(data.path)
    spans, pos = [], 0  # (start, end, kind), in order, covering 0..n once
    for (start, end), k in sorted(parts or []):
        if pos < start:
            spans.append((pos, start, kind))
        spans.append((start, end, k))
        pos = end
    if pos < n:
        spans.append((pos, n, kind))
    data.label = np.empty(data.path.shape, dtype=np.uint8)
    data.label_kind = kind
    for start, end, k in spans:
        data.label[start:end] = L.label_u8(k, data.map[start:end], data.path[start:end])
        if k != kind:
            data.label_kind += f", {k} on {start}..{end}"
    return data


def is_floorplans(part: DatasetArrays) -> bool:
    """Whether a data set was made with `nngtl dataset --floorplans`."""
    return bool((part.manifest.get("options") or {}).get("floorplans"))


def state_node_mask(node_feat: torch.Tensor, states: int) -> torch.Tensor:
    """[B, S] mask of the real automaton-state nodes among the first S nodes."""
    return node_feat[:, :states, 10]


def positive_fraction(data: DatasetArrays, indices) -> float:
    """Share of label-1 cells among all cells of the given instances' path
    masks (with a soft label: its mean value)."""
    idx = np.asarray(indices, dtype=np.int64)
    if len(idx) == 0:
        return 0.0
    total = 0
    for start in range(0, len(idx), 256):
        chunk = idx[start:start + 256]
        if data.label is None:
            total += int(np.count_nonzero(data.path[chunk]))
        else:
            total += float(data.label[chunk].astype(np.float64).sum()) / 255.0
    return total / float(len(idx) * data.path.shape[1] * data.path.shape[2])
