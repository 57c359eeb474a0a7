"""Held-out metrics of trained models.

    python -m nngtl_train.evaluate --data DATA_DIR --models MODELS_DIR [--json OUT.json]

Recomputes the metrics from the ONNX files with onnxruntime when it is
installed (batch 1, exactly what the Rust side runs), else from the .pt
checkpoints with PyTorch; the output says which ("backend"). The held-out set
is the one `train.py` used: the last 10% of the instances by index.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np
import torch

from . import data as D
from . import labels as L
from . import metrics as M
from . import models as NN
from .export import INPUT_NAMES


def batches(data: D.DatasetArrays, indices, batch: int):
    ds = D.NngtlDataset(data, indices, augment=False)
    loader = torch.utils.data.DataLoader(ds, batch_size=batch, shuffle=False, num_workers=0)
    yield from loader


def evaluate(data: D.DatasetArrays, indices, state_fn, path_fn, batch: int = 16) -> dict:
    """state_fn / path_fn map (map, node_feat, adj, node_mask) float32 numpy batches
    to numpy outputs ([B, NMAX] probabilities, [B, G, G] probabilities)."""
    S = data.maxima.states
    probs, labels, nstates, trivial, parts, mass = [], [], [], [], [], []
    t0 = time.perf_counter()
    for b in batches(data, indices, batch):
        x = tuple(b[k].numpy() for k in INPUT_NAMES)
        if state_fn is not None:
            probs.append(np.asarray(state_fn(*x))[:, :S])
            labels.append(b["state_label"].numpy())
            nstates.append(b["num_states"].numpy())
            # Initial (column 0) and feasible accepting (column 1) states.
            nf = b["node_feat"].numpy()[:, :S]
            trivial.append((nf[:, :, 0] > 0) | (nf[:, :, 1] > 0))
        if path_fn is not None:
            heat = np.asarray(path_fn(*x))
            path = b["path"].numpy()
            parts.append(M.path_metrics(heat, path, x[0][:, 0]))
            heats = {"pathnet": heat, "hand_prior": L.hand_prior(x[0]), "target_label": L.target_label(x[0], path)}
            mass.append(M.mass_metrics(heats, path, L.visited_regions(x[0], path), x[0][:, 0]))
    out = {"held_out_instances": int(len(indices)), "seconds": time.perf_counter() - t0}
    if state_fn is not None:
        out["statenet"] = (
            M.state_metrics(np.concatenate(probs), np.concatenate(labels), np.concatenate(nstates),
                            np.concatenate(trivial))
            if probs else {}
        )
    if path_fn is not None:
        out["pathnet"] = {**M.summarise_path(parts), **M.summarise_mass(mass)} if parts else {}
    return out


def torch_fn(model: torch.nn.Module, device: str = "cpu"):
    model.eval()

    def run(*x):
        with torch.no_grad():
            t = [torch.from_numpy(a).to(device) for a in x]
            return model(*t).float().cpu().numpy()

    return run


def onnx_fn(path: str):
    import onnxruntime as ort

    opts = ort.SessionOptions()
    opts.intra_op_num_threads = torch.get_num_threads()
    sess = ort.InferenceSession(path, opts, providers=["CPUExecutionProvider"])

    def run(*x):
        outs = []
        for i in range(x[0].shape[0]):  # the exported models take batch 1
            feed = {n: np.ascontiguousarray(a[i:i + 1]) for n, a in zip(INPUT_NAMES, x)}
            outs.append(sess.run(None, feed)[0])
        return np.concatenate(outs)

    return run


def load_checkpoint(path: str) -> tuple[torch.nn.Module, dict]:
    ck = torch.load(path, map_location="cpu", weights_only=False)
    model = NN.build(ck["kind"], ck["config"])
    model.load_state_dict(ck["state_dict"])
    model.eval()
    return model, ck


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m nngtl_train.evaluate", description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", required=True, help="dataset directory (manifest.json + shards)")
    ap.add_argument("--models", required=True, help="directory with pathnet/statenet .onnx and .pt")
    ap.add_argument("--backend", choices=["auto", "onnx", "torch"], default="auto")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--batch", type=int, default=16)
    ap.add_argument("--json", help="also write the metrics to this file")
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)

    backend = args.backend
    if backend == "auto":
        try:
            import onnxruntime  # noqa: F401

            backend = "onnx"
        except ImportError:
            backend = "torch"
    data = D.load_dataset(args.data)
    _, held = D.split_indices(len(data))
    if backend == "onnx":
        sf = onnx_fn(os.path.join(args.models, "statenet.onnx"))
        pf = onnx_fn(os.path.join(args.models, "pathnet.onnx"))
        source = "ONNX files via onnxruntime"
    else:
        sf = torch_fn(load_checkpoint(os.path.join(args.models, "statenet.pt"))[0])
        pf = torch_fn(load_checkpoint(os.path.join(args.models, "pathnet.pt"))[0])
        source = "PyTorch checkpoints (onnxruntime not installed)" if args.backend == "auto" else "PyTorch checkpoints"
    res = evaluate(data, held, sf, pf, args.batch)
    res["backend"] = source
    res["data"] = {"directory": os.path.abspath(args.data), "manifest_sha256": data.manifest_sha256,
                   "count": len(data)}
    text = json.dumps(res, indent=2)
    print(text, flush=True)
    if args.json:
        with open(args.json, "w") as f:
            f.write(text + "\n")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except D.DatasetError as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(2)
