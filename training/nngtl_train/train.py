"""Trains StateNet, then PathNet, and exports both to ONNX.

    python -m nngtl_train.train --data DATA_DIR --out MODELS_DIR
        [--epochs-state E1] [--epochs-path E2] [--batch B] [--seed S] [--threads 2]

Writes MODELS_DIR/{statenet,pathnet}.onnx, {statenet,pathnet}.pt and
metrics.json. Deterministic for a given --seed, data and thread count.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time

import numpy as np
import torch
import torch.nn.functional as F

from . import data as D
from . import evaluate as E
from . import export as X
from . import labels as L
from . import models as NN

# Defaults sized for ~5,000 instances on two free CPU cores (README "Timing"):
# measured in this loop on real data, 2 threads: StateNet 8.6 ms/sample,
# PathNet 17.0 ms/sample (loading included), so for 4,500 training instances
# 15 x ~40 s + 30 x ~80 s (epochs incl. the held-out pass) ~ 50 minutes.
DEFAULT_EPOCHS_STATE = 15
DEFAULT_EPOCHS_PATH = 30
DEFAULT_BATCH = 16
POS_FRACTION_FOR_PLAIN_BCE = 0.1
PILOT_NOTE = (
    "Pilot measurement behind this rule: first 1,000 instances of `nngtl dataset --count 6000 --seed 1` "
    "(positive share 1.43%), StateNet 3 + PathNet 3 epochs, seed 0: held-out top-10% coverage 0.231 with "
    "pos_weight 8.29 vs 0.141 with plain BCE (chance 0.10); the weighted loss also lowered the plain BCE "
    "about as much (0.440 vs 0.436).")


def log(msg: str) -> None:
    print(msg, flush=True)


def seed_everything(seed: int) -> None:
    os.environ.setdefault("CUBLAS_WORKSPACE_CONFIG", ":4096:8")  # deterministic cuBLAS on CUDA
    torch.manual_seed(seed)
    np.random.seed(seed % (2**32))
    torch.use_deterministic_algorithms(True, warn_only=True)
    if torch.backends.cudnn.is_available():
        torch.backends.cudnn.benchmark = False


def to_device(batch: dict, device: torch.device) -> dict:
    return {k: v.to(device, non_blocking=True) for k, v in batch.items()}


def crop_nodes(batch: dict, states: int) -> dict:
    """Drops the trailing padding nodes that no instance of the batch uses.

    Real nodes are a prefix of the padded node set, and both nets are
    invariant to the amount of padding (tests/test_training.py checks it), so
    training on the cropped graphs gives the same outputs as on the full
    NMAX ones; it only skips the O(N^2) attention work on padding. At least
    `states` nodes are kept so that the first S nodes still line up with
    state_label. The exported models always take the full NMAX.
    """
    used = batch["node_mask"].amax(dim=0)  # [N]
    real = torch.nonzero(used > 0)
    n = max(int(real.max()) + 1 if len(real) else 0, states)
    if n >= batch["node_mask"].shape[1]:
        return batch
    out = dict(batch)
    out["node_feat"] = batch["node_feat"][:, :n]
    out["adj"] = batch["adj"][:, :n, :n]
    out["node_mask"] = batch["node_mask"][:, :n]
    return out


def inputs(b: dict):
    return b["map"], b["node_feat"], b["adj"], b["node_mask"]


def state_loss(model, b: dict, states: int) -> torch.Tensor:
    """Cross entropy over the real automaton-state nodes only."""
    logits = model.logits(*inputs(b))[:, :states]  # [B, S, 2]
    mask = D.state_node_mask(b["node_feat"], states)
    ce = F.cross_entropy(logits.reshape(-1, 2), b["state_label"].reshape(-1).long(), reduction="none")
    return (ce * mask.reshape(-1)).sum() / torch.clamp(mask.sum(), min=1.0)


def make_path_loss(kind: str, pos_weight: float, gamma: float = 2.0):
    pw = None

    def loss(model, b: dict, states: int) -> torch.Tensor:
        nonlocal pw
        logits = model.logits(*inputs(b))
        y = b["label"]
        if kind == "focal":
            bce = F.binary_cross_entropy_with_logits(logits, y, reduction="none")
            p = torch.sigmoid(logits)
            pt = p * y + (1 - p) * (1 - y)
            return ((1 - pt) ** gamma * bce).mean()
        if kind == "density":
            return NN.density_loss(logits, y, float(model.config.get("density_floor", L.FLOOR)))
        if kind == "weighted":
            if pw is None or pw.device != logits.device:
                pw = torch.tensor(pos_weight, device=logits.device)
            return F.binary_cross_entropy_with_logits(logits, y, pos_weight=pw)
        return F.binary_cross_entropy_with_logits(logits, y)

    return loss


def choose_path_loss(requested: str, pos_frac: float, label: str = "path") -> tuple[str, float, str]:
    """(kind, pos_weight, reason). 'auto' decides from the label and the measured positive share."""
    odds = (1 - pos_frac) / pos_frac if pos_frac > 0 else 1.0
    if requested == "density":
        return "density", 1.0, (
            "requested: cross entropy between the label above its floor (normalised per map) and the "
            "softmax of the logits over the map; the heatmap is floor + (1 - floor) * density / max")
    if requested == "auto" and label != "path":
        return "bce", 1.0, (
            f"soft {label} label (mean value {pos_frac:.4f}, floor included): plain BCE, whose minimiser is "
            "the target itself, so the heatmap estimates the label rather than a reweighted version of it")
    if requested == "auto":
        if pos_frac >= POS_FRACTION_FOR_PLAIN_BCE:
            return "bce", 1.0, (
                f"measured positive share of the training path masks = {pos_frac:.4%} "
                f">= {POS_FRACTION_FOR_PLAIN_BCE:.0%}: plain BCE (no reweighting needed)")
        w = math.sqrt(odds)
        return "weighted", w, (
            f"measured positive share of the training path masks = {pos_frac:.4%} (negatives:positives = "
            f"{odds:.1f}:1): with plain BCE the positives would carry only that share of the gradient and the "
            f"net drifts to predicting ~0 everywhere, so BCE with pos_weight = sqrt(neg/pos) = {w:.2f}; the "
            "square root rebalances the gradient without the full neg/pos weight, which would make the heatmap "
            "broad (the sampler uses it as a distribution, so ranking and peakedness matter, not calibration). "
            + PILOT_NOTE)
    if requested == "weighted":
        w = math.sqrt(odds)
        return "weighted", w, f"requested; pos_weight = sqrt(neg/pos) = {w:.2f} at positive share {pos_frac:.4%}"
    return requested, 1.0, f"requested ({requested}); positive share {pos_frac:.4%}"


def run_epochs(name, model, loss_fn, data, train_idx, held_idx, epochs, batch, lr, seed, device, log_every):
    """Adam + cosine decay to lr/10; returns the per-epoch history."""
    states = data.maxima.states
    ds = D.NngtlDataset(data, train_idx, augment=True, seed=seed)
    gen = torch.Generator().manual_seed(seed)
    loader = torch.utils.data.DataLoader(ds, batch_size=batch, shuffle=True, generator=gen, num_workers=0)
    opt = torch.optim.Adam(model.parameters(), lr=lr)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=max(1, epochs), eta_min=lr / 10)
    history = []
    t_start = time.perf_counter()
    for epoch in range(epochs):
        ds.set_epoch(epoch)
        model.train()
        t0 = time.perf_counter()
        total, n_seen = 0.0, 0
        for it, b in enumerate(loader):
            b = to_device(crop_nodes(b, states), device)
            loss = loss_fn(model, b, states)
            if not torch.isfinite(loss):
                raise FloatingPointError(f"{name}: non-finite loss at epoch {epoch + 1} batch {it + 1}")
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            bs = b["map"].shape[0]
            total += loss.item() * bs
            n_seen += bs
            if log_every and (it + 1) % log_every == 0:
                el = time.perf_counter() - t0
                log(f"[{name}] epoch {epoch + 1}/{epochs} batch {it + 1}/{len(loader)} "
                    f"loss {total / n_seen:.5f} {1000 * el / n_seen:.1f} ms/sample")
        train_wall = time.perf_counter() - t0
        lr_now = opt.param_groups[0]["lr"]
        sched.step()
        held = held_loss(model, loss_fn, data, held_idx, batch, device) if len(held_idx) else float("nan")
        wall = time.perf_counter() - t0
        rec = {"epoch": epoch + 1, "train_loss": total / max(1, n_seen), "held_out_loss": held, "lr": lr_now,
               "train_seconds": train_wall, "epoch_seconds": wall,
               "train_ms_per_sample": 1000 * train_wall / max(1, n_seen)}
        history.append(rec)
        log(f"[{name}] epoch {epoch + 1}/{epochs} train_loss {rec['train_loss']:.5f} held_out_loss {held:.5f} "
            f"lr {lr_now:.2e} wall {wall:.1f}s ({rec['train_ms_per_sample']:.1f} ms/sample) "
            f"total {time.perf_counter() - t_start:.1f}s")
    return history


def held_loss(model, loss_fn, data, held_idx, batch, device) -> float:
    model.eval()
    tot, n = 0.0, 0
    with torch.no_grad():
        for b in E.batches(data, held_idx, batch):
            b = to_device(crop_nodes(b, data.maxima.states), device)
            bs = b["map"].shape[0]
            tot += float(loss_fn(model, b, data.maxima.states)) * bs
            n += bs
    return tot / max(1, n)


def checkpoint(model, kind, data, args, extra) -> dict:
    return {
        "kind": kind,
        "config": model.config,
        "state_dict": {k: v.detach().cpu() for k, v in model.state_dict().items()},
        "maxima": data.maxima.as_dict(),
        "data_manifest_sha256": data.manifest_sha256,
        "data_count": len(data),
        "seed": args.seed,
        **extra,
    }


def cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


def file_size(path: str) -> int:
    return os.path.getsize(path) if os.path.exists(path) else 0


def from_checkpoint(path: str, device) -> tuple:
    """(model on device, checkpoint, where it came from: path, data hash and count, epochs)."""
    model, ck = E.load_checkpoint(path)
    origin = {"from": os.path.abspath(path), "data_manifest_sha256": ck.get("data_manifest_sha256"),
              "data_count": ck.get("data_count"), "epochs": ck.get("epochs")}
    return model.to(device), ck, origin


def export_cpu(model, kind, path, data):
    X.export_onnx(model, kind, path, data.maxima.as_dict(),
                  {"data_manifest_sha256": data.manifest_sha256, "data_count": len(data)})


def parse_args(argv=None):
    ap = argparse.ArgumentParser(prog="python -m nngtl_train.train", description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", required=True, action="append",
                    help="dataset directory written by `nngtl dataset`; give it again to train on several "
                         "(each keeps its own last 10%% held out, and metrics.json scores each apart)")
    ap.add_argument("--out", required=True, help="models directory to write")
    ap.add_argument("--epochs-state", type=int, default=DEFAULT_EPOCHS_STATE, help="StateNet epochs (default %(default)s)")
    ap.add_argument("--epochs-path", type=int, default=DEFAULT_EPOCHS_PATH, help="PathNet epochs (default %(default)s)")
    ap.add_argument("--batch", type=int, default=DEFAULT_BATCH, help="batch size (default %(default)s)")
    ap.add_argument("--seed", type=int, default=0, help="seed of initialisation, shuffling, augmentation, dropout")
    ap.add_argument("--threads", type=int, default=2,
                    help="torch CPU threads (default 2; use 1 while the machine is busy with other work)")
    ap.add_argument("--lr-state", type=float, default=1e-3, help="StateNet Adam learning rate (default %(default)s)")
    ap.add_argument("--lr-path", type=float, default=1e-3, help="PathNet Adam learning rate (default %(default)s)")
    ap.add_argument("--path-loss", choices=["auto", "bce", "weighted", "focal", "density"], default="auto",
                    help="auto: weighted BCE (pos_weight sqrt(neg/pos)) when under 10%% of the mask cells are "
                         "positive, plain BCE on a soft label; density: a log-density over the map, trained on "
                         "the label's shares of mass (PathNet output 'density')")
    ap.add_argument("--label", choices=list(L.LABELS), default="sharp",
                    help="PathNet's training target: target = blobs on the regions the optimal prefix visits "
                         "plus a faint corridor along it (labels.py), sharp = that target squared (the shipped "
                         "PathNet's), route = sharp with the corridor as heavy as the regions, path = the rasterised "
                         "optimal prefix (default %(default)s)")
    ap.add_argument("--floor-label", choices=list(L.LABELS), default=None,
                    help="PathNet's target on the data sets made with `nngtl dataset --floorplans` "
                         "(default: --label's); route = the sharp label with the corridor along the "
                         "optimal prefix as heavy as the regions")
    ap.add_argument("--statenet", metavar="CKPT",
                    help="reuse this trained StateNet checkpoint (.pt; its .onnx beside it is copied too) "
                         "instead of training one")
    ap.add_argument("--init-statenet", metavar="CKPT",
                    help="start StateNet from this checkpoint's weights (and size) and train it for "
                         "--epochs-state epochs: fine-tuning")
    ap.add_argument("--init-pathnet", metavar="CKPT",
                    help="start PathNet from this checkpoint's weights (and size) and train it for "
                         "--epochs-path epochs: fine-tuning (its graph layers are not copied from StateNet)")
    ap.add_argument("--pathnet-size", choices=list(NN.SIZES["pathnet"]), default="narrow",
                    help="full: the U-Net at the map's 200 x 200; compact: at 100 x 100 (the map averaged over "
                         "2 x 2 cells), narrower; narrow: the compact net at about half its widths, about 3 ms "
                         "on one core (the shipped net) (default %(default)s)")
    ap.add_argument("--statenet-size", choices=list(NN.SIZES["statenet"]), default="narrow",
                    help="full: a 4 x 4 stem (residual stages from 50 x 50); compact: an 8 x 8 stem (from 25 x 25) "
                         "and a 128-wide lift; narrow: the compact net at a quarter of its parameters, about "
                         "1.5 ms on one core (the shipped net) (default %(default)s)")
    ap.add_argument("--no-init-from-statenet", action="store_true",
                    help="do not copy StateNet attention layers into PathNet's graph encoder")
    ap.add_argument("--log-every", type=int, default=50, help="progress line every N batches (0 = off)")
    ap.add_argument("--device", default="auto", help="auto (cuda if available), cpu or cuda")
    return ap.parse_args(argv)


def main(argv=None) -> int:
    args = parse_args(argv)
    t_all = time.perf_counter()
    torch.set_num_threads(args.threads)
    try:
        torch.set_num_interop_threads(min(args.threads, 2))
    except RuntimeError:
        pass  # already set in this process
    device = torch.device("cuda" if (args.device == "auto" and torch.cuda.is_available()) else
                          ("cpu" if args.device == "auto" else args.device))
    seed_everything(args.seed)
    os.makedirs(args.out, exist_ok=True)

    t0 = time.perf_counter()
    parts = [D.load_dataset(d) for d in args.data]
    data, ranges = D.join_datasets(parts)
    train_idx, held_idx, held_by_part = D.split_ranges(ranges)
    t1 = time.perf_counter()
    floor_label = args.floor_label or args.label
    D.attach_label(data, args.label,
                   [(r, floor_label) for p, r in zip(parts, ranges) if D.is_floorplans(p)])
    log(f"pathnet label: {data.label_kind} ({time.perf_counter() - t1:.1f}s)")
    log(f"data: {len(data)} instances from {', '.join(args.data)} ({len(data.shard_files)} shards, "
        f"maxima {data.maxima.as_dict()}), train {len(train_idx)} / held-out {len(held_idx)} "
        f"(last {len(held_idx)} by index), loaded in {time.perf_counter() - t0:.1f}s; device {device}")

    # ---- StateNet
    torch.manual_seed(args.seed)
    reused, state_init = None, None
    if args.statenet:
        state, ck, reused = from_checkpoint(args.statenet, device)
        log(f"statenet: reused from {args.statenet} ({NN.count_parameters(state)} parameters, "
            f"trained on {ck.get('data_count')} instances)")
        hist_state, wall_state = [], 0.0
        out_pt = os.path.join(args.out, "statenet.pt")
        if os.path.abspath(args.statenet) != os.path.abspath(out_pt):
            torch.save(ck, out_pt)
        export_cpu(state, "statenet", os.path.join(args.out, "statenet.onnx"), data)
    else:
        if args.init_statenet:
            state, ck, state_init = from_checkpoint(args.init_statenet, device)
            log(f"statenet: initialised from {args.init_statenet} (trained on {ck.get('data_count')} instances)")
        else:
            state = NN.StateNet(in_channels=data.maxima.props + 1, node_features=data.maxima.node_features,
                                **NN.SIZES["statenet"][args.statenet_size]).to(device)
        log(f"statenet ({args.statenet_size}): {NN.count_parameters(state)} parameters, {args.epochs_state} epochs, "
            f"batch {args.batch}")
        t0 = time.perf_counter()
        hist_state = run_epochs("statenet", state, state_loss, data, train_idx, held_idx, args.epochs_state,
                                args.batch, args.lr_state, args.seed, device, args.log_every)
        wall_state = time.perf_counter() - t0
        torch.save(checkpoint(state, "statenet", data, args, {"epochs": args.epochs_state}),
                   os.path.join(args.out, "statenet.pt"))
        export_cpu(state, "statenet", os.path.join(args.out, "statenet.onnx"), data)

    # ---- PathNet
    torch.manual_seed(args.seed + 1)
    path_init = None
    if args.init_pathnet:
        path, ck, path_init = from_checkpoint(args.init_pathnet, device)
        copied = []
        log(f"pathnet: initialised from {args.init_pathnet} (trained on {ck.get('data_count')} instances)")
    else:
        path = NN.PathNet(in_channels=data.maxima.props + 1, node_features=data.maxima.node_features,
                          grid=data.maxima.grid, **NN.SIZES["pathnet"][args.pathnet_size],
                          **({"output": "density", "density_floor": L.FLOOR} if args.path_loss == "density" else {})
                          ).to(device)
        copied = [] if args.no_init_from_statenet else NN.init_pathnet_from_statenet(path, state)
    pos_frac = D.positive_fraction(data, train_idx)
    loss_kind, pos_weight, reason = choose_path_loss(args.path_loss, pos_frac, args.label)
    log(f"pathnet ({args.pathnet_size}): {NN.count_parameters(path)} parameters, {args.epochs_path} epochs, "
        f"batch {args.batch}; "
        f"graph layers initialised from StateNet: {copied or 'none'}; loss {loss_kind} "
        f"(pos_weight {pos_weight:.2f}): {reason}")
    t0 = time.perf_counter()
    hist_path = run_epochs("pathnet", path, make_path_loss(loss_kind, pos_weight), data, train_idx, held_idx,
                           args.epochs_path, args.batch, args.lr_path, args.seed, device, args.log_every)
    wall_path = time.perf_counter() - t0
    torch.save(checkpoint(path, "pathnet", data, args,
                          {"epochs": args.epochs_path, "loss": loss_kind, "pos_weight": pos_weight,
                           "label": args.label, "floor_label": floor_label}),
               os.path.join(args.out, "pathnet.pt"))
    export_cpu(path, "pathnet", os.path.join(args.out, "pathnet.onnx"), data)

    # ---- held-out metrics (PyTorch, eval mode; evaluate.py recomputes them from the ONNX files)
    t0 = time.perf_counter()
    held = E.evaluate(data, held_idx, E.torch_fn(state, device), E.torch_fn(path, device), args.batch)
    log(f"held-out: {json.dumps({k: held[k] for k in ('statenet', 'pathnet')})} "
        f"({time.perf_counter() - t0:.1f}s)")
    held_by_data = {}
    if len(parts) > 1:
        for part, idx in zip(parts, held_by_part):
            m = E.evaluate(data, idx, E.torch_fn(state, device), E.torch_fn(path, device), args.batch)
            held_by_data[os.path.abspath(part.directory)] = m
            log(f"held-out of {part.directory}: {json.dumps({k: m[k] for k in ('statenet', 'pathnet')})}")

    files = {n: os.path.join(args.out, n) for n in ("statenet.onnx", "pathnet.onnx", "statenet.pt", "pathnet.pt")}
    seeds = data.seed
    metrics = {
        "held_out": held,
        "held_out_source": "PyTorch checkpoints in eval mode at the end of training",
        "held_out_by_data": held_by_data,
        "models": {
            "statenet": {"parameters": NN.count_parameters(state), "onnx_bytes": file_size(files["statenet.onnx"]),
                         "pt_bytes": file_size(files["statenet.pt"]), "config": state.config,
                         "epochs": args.epochs_state, "lr": args.lr_state, "wall_seconds": wall_state,
                         "history": hist_state, "loss": "cross entropy over real state nodes",
                         "reused": reused, "initialised_from": state_init},
            "pathnet": {"parameters": NN.count_parameters(path), "onnx_bytes": file_size(files["pathnet.onnx"]),
                        "pt_bytes": file_size(files["pathnet.pt"]), "config": path.config,
                        "epochs": args.epochs_path, "lr": args.lr_path, "wall_seconds": wall_path,
                        "history": hist_path, "loss": loss_kind, "pos_weight": pos_weight,
                        "loss_reason": reason, "train_positive_fraction": pos_frac,
                        "label": args.label,
                        "floor_label": floor_label,
                        "label_parameters": {"region_sd_cells": L.REGION_SD, "path_sd_cells": L.PATH_SD,
                                             "path_weight": L.PATH_WEIGHT, "route_weight": L.ROUTE_WEIGHT,
                                             "floor": L.FLOOR}
                        if {args.label, floor_label} & {"target", "sharp", "route"} else None,
                        "initialised_from_statenet": copied, "initialised_from": path_init},
        },
        "batch": args.batch,
        "seed": args.seed,
        "lr_schedule": "Adam, cosine decay per epoch from lr to lr/10",
        "augmentation": "one of 8 dihedral transforms per sample, drawn from numpy default_rng((seed, epoch, index))",
        "data": {
            "directory": [os.path.abspath(d) for d in args.data],
            "parts": data.manifest.get("parts"),
            "manifest_sha256": data.manifest_sha256,
            "count": len(data),
            "maxima": data.maxima.as_dict(),
            "manifest_seed": data.manifest.get("seed"),
            "nngtl_version": data.manifest.get("nngtl_version"),
            "instance_seed_range": [int(seeds.min()), int(seeds.max())] if len(seeds) else None,
            "split": {"rule": "held-out = last ceil(10%) of each data set's instances by index",
                      "train": len(train_idx),
                      "held_out": len(held_idx),
                      "held_out_first_index": int(held_idx[0]) if len(held_idx) else None},
            "train_path_positive_fraction": pos_frac,
        },
        "environment": {
            "torch": torch.__version__, "numpy": np.__version__, "python": platform.python_version(),
            "processor": platform.processor(), "cpu_model": cpu_model(), "machine": platform.machine(),
            "cpu_count": os.cpu_count(),
            "threads": args.threads, "device": str(device),
            "cuda_device": torch.cuda.get_device_name(0) if device.type == "cuda" else None,
        },
        "wall_seconds_total": time.perf_counter() - t_all,
    }
    with open(os.path.join(args.out, "metrics.json"), "w") as f:
        json.dump(metrics, f, indent=2)
    log(f"wrote {', '.join(sorted(files))} and metrics.json to {args.out} "
        f"in {metrics['wall_seconds_total']:.1f}s")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except D.DatasetError as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(2)
    except ValueError as e:  # a model size that does not fit the data (models.py names it)
        print(f"error: {e}", file=sys.stderr)
        sys.exit(2)
