"""ONNX export with the input/output contract the Rust side relies on.

Inputs, in this order, batch fixed to 1:
  map        float32 [1, 8, G, G]
  node_feat  float32 [1, NMAX, 13]
  adj        float32 [1, NMAX, NMAX]
  node_mask  float32 [1, NMAX]
Outputs:
  PathNet   heatmap     float32 [1, G, G]   sigmoid probabilities
  StateNet  state_prob  float32 [1, NMAX]   P(node on the optimal run); 0 on padding
Metadata props (all strings): nngtl_model ("pathnet" | "statenet"), nmax,
states, transitions, grid, props, node_features, data_manifest_sha256,
data_count, torch_version, opset.
"""

from __future__ import annotations

import copy
import io
import warnings

import onnx
import torch

INPUT_NAMES = ["map", "node_feat", "adj", "node_mask"]
OUTPUT_NAME = {"pathnet": "heatmap", "statenet": "state_prob"}
OPSET = 17

# Ops the exported graphs may contain: a conservative subset of what
# tract-onnx 0.23 registers (checked against its op table).
ALLOWED_OPS = {
    "Conv", "ConvTranspose", "BatchNormalization", "MatMul", "Gemm", "Softmax", "Sigmoid",
    "LeakyRelu", "Relu", "Concat", "Reshape", "Expand", "Tile", "ReduceMean", "ReduceSum",
    "Mul", "Add", "Sub", "Div", "Where", "Transpose", "Unsqueeze", "Squeeze", "Gather",
    "Slice", "Clip", "Max", "Min", "MaxPool", "GlobalAveragePool", "Constant", "Identity",
    "Flatten", "Shape", "Cast", "Split", "ReduceMax", "Exp",
}


class _Export(torch.nn.Module):
    def __init__(self, model):
        super().__init__()
        self.model = model

    def forward(self, map, node_feat, adj, node_mask):  # noqa: A002 (names are the ONNX names)
        return self.model(map, node_feat, adj, node_mask)


def dummy_inputs(nmax: int, grid: int = 200, channels: int = 8, node_features: int = 13):
    return (
        torch.zeros(1, channels, grid, grid),
        torch.zeros(1, nmax, node_features),
        torch.zeros(1, nmax, nmax),
        torch.zeros(1, nmax),
    )


def export_onnx(model: torch.nn.Module, kind: str, path: str, maxima: dict, extra_meta: dict | None = None,
                example=None) -> onnx.ModelProto:
    """Exports an eval-mode copy of `model` to `path` and returns the ONNX model."""
    model = copy.deepcopy(model).cpu().eval()
    if hasattr(model, "fold_for_export"):
        model.fold_for_export()
    nmax = int(maxima["nodes"])
    grid = int(maxima["grid"])
    args = example if example is not None else dummy_inputs(nmax, grid, int(maxima["props"]) + 1,
                                                            int(maxima["node_features"]))
    buf = io.BytesIO()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.onnx.export(
            _Export(model),
            args,
            buf,
            input_names=INPUT_NAMES,
            output_names=[OUTPUT_NAME[kind]],
            opset_version=OPSET,
            dynamo=False,
            do_constant_folding=True,
        )
    proto = onnx.load_from_string(buf.getvalue())
    meta = {
        "nngtl_model": kind,
        "nmax": str(nmax),
        "states": str(int(maxima["states"])),
        "transitions": str(int(maxima.get("transitions", nmax - int(maxima["states"]) - 1))),
        "grid": str(grid),
        "props": str(int(maxima["props"])),
        "node_features": str(int(maxima["node_features"])),
        "torch_version": torch.__version__,
        "opset": str(OPSET),
    }
    meta.update({k: str(v) for k, v in (extra_meta or {}).items()})
    del proto.metadata_props[:]
    for k, v in meta.items():
        p = proto.metadata_props.add()
        p.key, p.value = k, v
    onnx.checker.check_model(proto)
    bad = sorted(op_types(proto) - ALLOWED_OPS)
    if bad:
        raise RuntimeError(f"{path}: exported graph uses ops outside the tract-safe set: {bad}")
    onnx.save(proto, path)
    return proto


def constant_nodes(proto: onnx.ModelProto) -> list[str]:
    """Op types of nodes (other than Constant/Identity) whose inputs are all
    constants: work the exporter left unfolded. Expected to be empty."""
    const = {i.name for i in proto.graph.initializer} | {""}
    left = []
    for n in proto.graph.node:
        if n.op_type == "Constant":
            const |= set(n.output)
        elif all(i in const for i in n.input):
            const |= set(n.output)
            if n.op_type != "Identity":
                left.append(n.op_type)
    return left


def op_types(proto: onnx.ModelProto) -> set[str]:
    return {n.op_type for n in proto.graph.node}


def io_signature(proto: onnx.ModelProto) -> dict:
    """{'inputs': [(name, elem_type, dims)], 'outputs': [...]} of an ONNX model."""

    def dims(v):
        return [d.dim_value if d.HasField("dim_value") else d.dim_param for d in v.type.tensor_type.shape.dim]

    init = {i.name for i in proto.graph.initializer}
    return {
        "inputs": [(v.name, v.type.tensor_type.elem_type, dims(v)) for v in proto.graph.input if v.name not in init],
        "outputs": [(v.name, v.type.tensor_type.elem_type, dims(v)) for v in proto.graph.output],
    }


def metadata(proto: onnx.ModelProto) -> dict:
    return {p.key: p.value for p in proto.metadata_props}
