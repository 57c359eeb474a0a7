"""Measures training and inference cost per sample on synthetic full-size inputs.

    python -m nngtl_train.timing [--batch 16] [--batches 4] [--threads 2] [--data DATA_DIR]

Prints ms/sample of one Adam step (forward + backward) for each net, the eval
forward time, and the epoch counts that fit a time budget for a given
dataset size. The first batch is a warm-up and is not counted.
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np
import torch

from . import data as D
from . import models as NN
from . import synthetic
from .train import crop_nodes, make_path_loss, state_loss


def measure(kind: str, batch: dict, steps: int, states: int) -> dict:
    torch.manual_seed(0)
    model = NN.build(kind)
    opt = torch.optim.Adam(model.parameters(), lr=1e-3)
    loss_fn = state_loss if kind == "statenet" else make_path_loss("weighted", 5.0)
    bs = batch["map"].shape[0]
    walls, cpus = [], []
    model.train()
    for i in range(steps + 1):
        t, c = time.perf_counter(), time.process_time()
        loss = loss_fn(model, batch, states)
        opt.zero_grad()
        loss.backward()
        opt.step()
        if i > 0:
            walls.append(time.perf_counter() - t)
            cpus.append(time.process_time() - c)
    model.eval()
    x = (batch["map"][:1], batch["node_feat"][:1], batch["adj"][:1], batch["node_mask"][:1])
    with torch.no_grad():
        model(*x)
        t = time.perf_counter()
        for _ in range(3):
            model(*x)
        infer = (time.perf_counter() - t) / 3
    return {
        "parameters": NN.count_parameters(model),
        "train_ms_per_sample_median": 1000 * float(np.median(walls)) / bs,
        "train_ms_per_sample_min": 1000 * float(np.min(walls)) / bs,
        "train_cpu_ms_per_sample_median": 1000 * float(np.median(cpus)) / bs,
        "eval_ms_batch1": 1000 * infer,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m nngtl_train.timing")
    ap.add_argument("--batch", type=int, default=16)
    ap.add_argument("--batches", type=int, default=4)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--states", type=int, default=32)
    ap.add_argument("--transitions", type=int, default=128)
    ap.add_argument("--instances", type=int, default=5000, help="dataset size to plan epochs for")
    ap.add_argument("--budget-minutes", type=float, default=55.0)
    ap.add_argument("--only", choices=["statenet", "pathnet"])
    ap.add_argument("--data", help="take the batch from this dataset (random instances) instead of synthetic ones")
    ap.add_argument("--real-states", type=int, default=12,
                    help="automata of 2..N states (corpus: median 4, p90 11 after pruning)")
    ap.add_argument("--real-transitions", type=int, default=48,
                    help="1..N transition nodes (corpus: median 7, p90 38)")
    ap.add_argument("--no-crop", action="store_true", help="run on all NMAX nodes (worst case)")
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    keys = ("map", "path", "node_feat", "adj", "node_mask", "state_label")
    if args.data:
        data = D.load_dataset(args.data)
        idx = np.random.default_rng(0).choice(len(data), size=min(args.batch, len(data)), replace=False)
        batch = {k: torch.from_numpy(getattr(data, k)[np.sort(idx)].astype(np.float32)) for k in keys}
        args.states = data.maxima.states
    else:
        rng = np.random.default_rng(0)
        insts = [synthetic.make_instance(rng, args.states, args.transitions, real_states=args.real_states,
                                         real_transitions=args.real_transitions) for _ in range(args.batch)]
        batch = {k: torch.from_numpy(np.stack([i[k] for i in insts]).astype(np.float32)) for k in keys}
    if not args.no_crop:
        batch = crop_nodes(batch, args.states)
    out = {"threads": args.threads, "batch": args.batch, "nmax": args.states + args.transitions + 1,
           "nodes_after_crop": int(batch["node_mask"].shape[1]),
           "load_average": os.getloadavg()}
    for kind in ("statenet", "pathnet"):
        if args.only and kind != args.only:
            continue
        out[kind] = measure(kind, batch, args.batches, args.states)
        print(kind, json.dumps(out[kind]), flush=True)
    if not args.only:
        n_train = int(args.instances * 0.9)
        s = out["statenet"]["train_ms_per_sample_median"] / 1000 * n_train
        p = out["pathnet"]["train_ms_per_sample_median"] / 1000 * n_train
        out["seconds_per_epoch"] = {"statenet": s, "pathnet": p, "train_instances": n_train}
    print(json.dumps(out, indent=2), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
