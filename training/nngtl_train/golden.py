"""Golden inputs and PyTorch outputs for the Rust (tract) golden test.

    python -m nngtl_train.golden --models MODELS_DIR --out DIR [--data DATA_DIR]

Writes, as float32 little-endian C-order `.npy` files with batch 1:
  map.npy [1,8,G,G], node_feat.npy [1,NMAX,13], adj.npy [1,NMAX,NMAX],
  node_mask.npy [1,NMAX], heatmap.npy [1,G,G], state_prob.npy [1,NMAX]
and golden.json describing where they came from. The outputs are those of the
.pt checkpoints in eval mode. The inputs are the first held-out instance of
--data (untransformed) when given, else a synthetic instance drawn with seed 0
at the checkpoints' maxima.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

import numpy as np
import torch

from . import data as D
from . import synthetic
from .evaluate import load_checkpoint


def golden_inputs(maxima: dict, data_dir: str | None):
    if data_dir:
        data = D.load_dataset(data_dir)
        if data.maxima.nodes != int(maxima["nodes"]) or data.maxima.grid != int(maxima["grid"]):
            raise D.DatasetError(f"{data_dir}: maxima {data.maxima.as_dict()} differ from the models' {maxima}")
        _, held = D.split_indices(len(data))
        j = int(held[0]) if len(held) else 0
        inst = {k: getattr(data, k)[j] for k in ("map", "node_feat", "adj", "node_mask")}
        source = {"data": os.path.abspath(data_dir), "manifest_sha256": data.manifest_sha256, "index": j}
    else:
        rng = np.random.default_rng(0)
        inst = synthetic.make_instance(rng, int(maxima["states"]), int(maxima["nodes"]) - int(maxima["states"]) - 1,
                                       int(maxima["grid"]))
        source = {"synthetic": "nngtl_train.synthetic.make_instance(default_rng(0))"}
    arrays = {k: np.ascontiguousarray(np.asarray(inst[k], dtype="<f4")[None]) for k in
              ("map", "node_feat", "adj", "node_mask")}
    return arrays, source


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m nngtl_train.golden", description=__doc__.split("\n\n")[0])
    ap.add_argument("--models", required=True, help="directory with statenet.pt and pathnet.pt")
    ap.add_argument("--out", required=True, help="directory for the .npy files")
    ap.add_argument("--data", help="dataset directory: use its first held-out instance as input")
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)

    path, ck_p = load_checkpoint(os.path.join(args.models, "pathnet.pt"))
    state, ck_s = load_checkpoint(os.path.join(args.models, "statenet.pt"))
    if ck_p["maxima"] != ck_s["maxima"]:
        raise SystemExit("error: pathnet.pt and statenet.pt were trained on different maxima")
    arrays, source = golden_inputs(ck_p["maxima"], args.data)
    x = [torch.from_numpy(arrays[k]) for k in ("map", "node_feat", "adj", "node_mask")]
    with torch.no_grad():
        arrays["heatmap"] = path(*x).numpy().astype("<f4")
        arrays["state_prob"] = state(*x).numpy().astype("<f4")
    os.makedirs(args.out, exist_ok=True)
    for k, a in arrays.items():
        np.save(os.path.join(args.out, f"{k}.npy"), np.ascontiguousarray(a))
    info = {"source": source, "maxima": ck_p["maxima"], "shapes": {k: list(a.shape) for k, a in arrays.items()},
            "dtype": "<f4", "models": os.path.abspath(args.models), "tolerance": 1e-4,
            "torch": torch.__version__}
    with open(os.path.join(args.out, "golden.json"), "w") as f:
        json.dump(info, f, indent=2)
    print(json.dumps(info, indent=2), flush=True)
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except D.DatasetError as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(2)
