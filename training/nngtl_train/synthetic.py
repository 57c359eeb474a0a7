"""Synthetic instances in exactly the `nngtl dataset` format (for tests, timing, golden).

The workspaces follow the paper's generator loosely (two rectangles, seven 3x3
regions, a start cell); the "automaton" is a random graph with the right node
and edge structure; the "expert path" is a random polyline. None of it is a
planning result: use it to exercise code, not to judge a model.
"""

from __future__ import annotations

import hashlib
import json
import os

import numpy as np

PROPS = 7
NODE_FEATURES = 13


def _line_cells(r0, c0, r1, c1):
    n = max(abs(r1 - r0), abs(c1 - c0)) + 1
    rs = np.rint(np.linspace(r0, r1, n)).astype(int)
    cs = np.rint(np.linspace(c0, c1, n)).astype(int)
    return rs, cs


def make_instance(rng: np.random.Generator, states: int, transitions: int, grid: int = 200,
                  real_states: int | None = None, real_transitions: int | None = None) -> dict:
    """One instance with maxima (states, transitions); NMAX = states + transitions + 1.

    The automaton has a uniform 2..real_states states and 1..real_transitions
    transition nodes (default: up to the maxima)."""
    g = grid
    nmax = states + transitions + 1
    m = np.zeros((PROPS + 1, g, g), dtype=np.int8)
    for hw in (((3 * g) // 10, g // 10), (g // 10, (3 * g) // 10)):
        h = max(1, hw[0] + int(rng.integers(0, max(1, g // 10))))
        w = max(1, hw[1] + int(rng.integers(0, max(1, g // 10))))
        r = int(rng.integers(0, max(1, g - h)))
        c = int(rng.integers(0, max(1, g - w)))
        m[0, r:r + h, c:c + w] = 1
    free = np.argwhere(m[0] == 0)
    ns = int(rng.integers(2, min(states, real_states or states) + 1))
    used_props = rng.permutation(PROPS)[: int(rng.integers(1, PROPS + 1))]
    for p in used_props:
        r, c = free[int(rng.integers(0, len(free)))]
        m[1 + p, max(0, r - 1):r + 2, max(0, c - 1):c + 2] = 1
        m[1 + p][m[0] == 1] = 0
    sr, sc = free[int(rng.integers(0, len(free)))]
    m[0, sr, sc] = -1

    # path: a random polyline from the start, dilated by the 4-neighbourhood
    path = np.zeros((g, g), dtype=np.uint8)
    r, c = int(sr), int(sc)
    for _ in range(int(rng.integers(1, 4))):
        r1, c1 = (int(v) for v in free[int(rng.integers(0, len(free)))])
        rs, cs = _line_cells(r, c, r1, c1)
        path[rs, cs] = 1
        r, c = r1, c1
    d = path.copy()
    d[1:, :] |= path[:-1, :]
    d[:-1, :] |= path[1:, :]
    d[:, 1:] |= path[:, :-1]
    d[:, :-1] |= path[:, 1:]
    d[m[0] == 1] = 0
    path = d

    # automaton graph: states 0..ns, then transition nodes, then one pool node
    node_feat = np.zeros((nmax, NODE_FEATURES), dtype=np.float32)
    adj = np.zeros((nmax, nmax), dtype=np.uint8)
    nt = int(rng.integers(1, min(transitions, real_transitions or transitions) + 1))
    node_feat[0, 0] = 1.0
    acc = int(rng.integers(1, ns))
    node_feat[acc, 1] = 1.0
    for q in range(ns):
        node_feat[q, 2] = float(rng.uniform(0, 1)) if q != acc else 0.0
        node_feat[q, 10] = 1.0
    for t in range(nt):
        i = ns + t
        src, dst = int(rng.integers(0, ns)), int(rng.integers(0, ns))
        node_feat[i, 3:10] = rng.integers(-1, 2, size=PROPS).astype(np.float32)
        node_feat[i, 11] = 1.0
        adj[i, src] = 1  # state src -> transition i
        adj[dst, i] = 1  # transition i -> state dst
    pool = ns + nt
    node_feat[pool, 12] = 1.0
    nn_ = pool + 1
    adj[pool, :nn_] = 1
    for i in range(nn_):
        adj[i, i] = 1
    node_mask = np.zeros(nmax, dtype=np.uint8)
    node_mask[:nn_] = 1
    state_label = np.zeros(states, dtype=np.uint8)
    state_label[0] = 1
    state_label[acc] = 1
    state_label[:ns][rng.random(ns) < 0.3] = 1
    return {
        "map": m,
        "path": path,
        "node_feat": node_feat,
        "adj": adj,
        "node_mask": node_mask,
        "state_label": state_label,
        "num_states": np.int32(ns),
        "num_nodes": np.int32(nn_),
        "seed": np.uint64(rng.integers(0, 2**63)),
        "expert_cost": np.float32(rng.uniform(0.5, 2.0)),
    }


def write_dataset(directory: str, count: int, states: int = 32, transitions: int = 128, grid: int = 200,
                  shard_size: int = 1000, seed: int = 0, real_states: int | None = None,
                  real_transitions: int | None = None) -> dict:
    """Writes `count` synthetic instances as shards + manifest.json; returns the manifest."""
    os.makedirs(directory, exist_ok=True)
    rng = np.random.default_rng(seed)
    shards = []
    for s, start in enumerate(range(0, count, shard_size)):
        insts = [make_instance(rng, states, transitions, grid, real_states, real_transitions)
                 for _ in range(min(shard_size, count - start))]
        arrays = {k: np.stack([inst[k] for inst in insts]) for k in insts[0]}
        name = f"shard-{s:05d}.npz"
        path = os.path.join(directory, name)
        np.savez_compressed(path, **arrays)
        with open(path, "rb") as f:
            digest = hashlib.sha256(f.read()).hexdigest()
        shards.append({"file": name, "count": len(insts), "sha256": digest})
    manifest = {
        "count": count,
        "shards": shards,
        "maxima": {
            "states": states,
            "transitions": transitions,
            "nodes": states + transitions + 1,
            "props": PROPS,
            "node_features": NODE_FEATURES,
            "grid": grid,
        },
        "seed": seed,
        "nngtl_version": "synthetic",
    }
    with open(os.path.join(directory, "manifest.json"), "w") as f:
        json.dump(manifest, f, indent=2)
    return manifest
