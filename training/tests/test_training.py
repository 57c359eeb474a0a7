"""Tests of the nngtl training code on a tiny synthetic dataset (runs in ~1-2 min on 2 cores)."""

import json
import os
import shutil
import subprocess

import numpy as np
import onnx
import pytest
import torch

from nngtl_train import data as D
from nngtl_train import evaluate as E
from nngtl_train import export as X
from nngtl_train import golden as G
from nngtl_train import metrics as M
from nngtl_train import models as NN
from nngtl_train import synthetic, train

S, T = 4, 8
NMAX = S + T + 1
GRID = 200
COUNT = 6


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    d = str(tmp_path_factory.mktemp("data"))
    synthetic.write_dataset(d, COUNT, states=S, transitions=T, grid=GRID, shard_size=4, seed=3)
    return d


@pytest.fixture(scope="module")
def trained(dataset, tmp_path_factory):
    out = str(tmp_path_factory.mktemp("models"))
    rc = train.main(["--data", dataset, "--out", out, "--epochs-state", "2", "--epochs-path", "2",
                     "--batch", "2", "--seed", "5", "--threads", "2", "--log-every", "0"])
    assert rc == 0
    return out


# ----- data format and loading ----------------------------------------------

def test_synthetic_dataset_has_the_documented_format(dataset):
    man = json.load(open(os.path.join(dataset, "manifest.json")))
    assert man["count"] == COUNT and len(man["shards"]) == 2
    assert man["maxima"] == {"states": S, "transitions": T, "nodes": NMAX, "props": 7, "node_features": 13,
                             "grid": GRID}
    z = np.load(os.path.join(dataset, man["shards"][0]["file"]))
    n = man["shards"][0]["count"]
    want = {"map": (np.int8, (n, 8, GRID, GRID)), "path": (np.uint8, (n, GRID, GRID)),
            "node_feat": (np.float32, (n, NMAX, 13)), "adj": (np.uint8, (n, NMAX, NMAX)),
            "node_mask": (np.uint8, (n, NMAX)), "state_label": (np.uint8, (n, S)),
            "num_states": (np.int32, (n,)), "num_nodes": (np.int32, (n,)), "seed": (np.uint64, (n,)),
            "expert_cost": (np.float32, (n,))}
    for k, (dt, shape) in want.items():
        assert z[k].dtype == dt and z[k].shape == shape, k
    # one pool node per instance, self-loops on all real nodes
    for b in range(n):
        nn_ = int(z["num_nodes"][b])
        assert z["node_feat"][b, :, 12].sum() == 1
        assert (np.diag(z["adj"][b])[:nn_] == 1).all() and (z["node_mask"][b, :nn_] == 1).all()


def test_load_and_split(dataset):
    data = D.load_dataset(dataset)
    assert len(data) == COUNT
    assert data.maxima.nodes == NMAX and data.maxima.states == S and data.maxima.grid == GRID
    tr, ho = D.split_indices(len(data))
    assert list(ho) == [5] and list(tr) == [0, 1, 2, 3, 4]
    tr, ho = D.split_indices(5000)
    assert len(ho) == 500 and ho[0] == 4500 and tr[-1] == 4499


def test_corrupt_shard_is_refused_with_the_file_named(dataset, tmp_path):
    bad = str(tmp_path / "bad")
    shutil.copytree(dataset, bad)
    target = os.path.join(bad, "shard-00001.npz")
    raw = bytearray(open(target, "rb").read())
    raw[len(raw) // 2] ^= 0xFF
    open(target, "wb").write(bytes(raw))
    with pytest.raises(D.DatasetError) as e:
        D.load_dataset(bad)
    assert "shard-00001.npz" in str(e.value) and "sha256" in str(e.value)
    # the training command refuses it too, before training anything
    with pytest.raises(D.DatasetError, match="shard-00001.npz"):
        train.main(["--data", bad, "--out", str(tmp_path / "m"), "--epochs-state", "1", "--epochs-path", "1"])
    assert not os.path.exists(tmp_path / "m" / "statenet.pt")


def test_missing_shard_is_refused(dataset, tmp_path):
    bad = str(tmp_path / "bad")
    shutil.copytree(dataset, bad)
    os.remove(os.path.join(bad, "shard-00000.npz"))
    with pytest.raises(D.DatasetError, match="shard-00000.npz"):
        D.load_dataset(bad)


# ----- augmentation ------------------------------------------------------------

# where cell (r, c) of an n x n grid goes under transform k (written out, not computed)
EXPECTED = {
    0: lambda r, c, n: (r, c),
    1: lambda r, c, n: (n - 1 - c, r),
    2: lambda r, c, n: (n - 1 - r, n - 1 - c),
    3: lambda r, c, n: (c, n - 1 - r),
    4: lambda r, c, n: (r, n - 1 - c),
    5: lambda r, c, n: (n - 1 - c, n - 1 - r),
    6: lambda r, c, n: (n - 1 - r, c),
    7: lambda r, c, n: (c, r),
}


def test_dihedral_moves_a_known_pixel_as_expected():
    n, r, c = 7, 1, 4
    a = np.zeros((2, n, n), dtype=np.int8)
    a[1, r, c] = 1
    seen = set()
    for k in range(8):
        out = D.dihedral(a, k)
        got = tuple(int(v) for v in np.argwhere(out[1])[0])
        assert got == EXPECTED[k](r, c, n), k
        assert D.dihedral_cell(r, c, n, k) == got
        seen.add(out.tobytes())
    assert len(seen) == 8  # eight distinct transforms


def test_augmented_samples_keep_map_and_path_aligned(tmp_path):
    d = str(tmp_path / "d")
    synthetic.write_dataset(d, 3, states=S, transitions=T, grid=GRID, shard_size=3, seed=1)
    data = D.load_dataset(d)
    r, c = 17, 150
    data.map[:] = 0
    data.path[:] = 0
    data.map[:, 2, r, c] = 1  # region of proposition 1 at (r, c)
    data.map[:, 0, r + 1, c] = 1  # an obstacle just below it
    data.path[:, r, c] = 1
    ds = D.NngtlDataset(data, [0, 1, 2], augment=True, seed=9)
    kinds = set()
    for epoch in range(12):
        ds.set_epoch(epoch)
        for i in range(3):
            s = ds[i]
            k = int(s["transform"])
            kinds.add(k)
            want = EXPECTED[k](r, c, GRID)
            assert tuple(np.argwhere(s["map"][2].numpy())[0]) == want
            assert tuple(np.argwhere(s["path"].numpy())[0]) == want
            assert tuple(np.argwhere(s["map"][0].numpy())[0]) == EXPECTED[k](r + 1, c, GRID)
            assert torch.equal(s["node_feat"], torch.from_numpy(data.node_feat[i]))  # graph unchanged
    assert kinds == set(range(8))
    # seeded: the same (seed, epoch, index) gives the same transform
    ds2 = D.NngtlDataset(data, [0, 1, 2], augment=True, seed=9)
    ds2.set_epoch(4)
    ds.set_epoch(4)
    assert [ds.transform_of(i) for i in range(3)] == [ds2.transform_of(i) for i in range(3)]


# ----- graph attention -----------------------------------------------------------

def reference_hetero(layer: NN.HeteroGAT, h, node_feat, adj):
    """Plain per-node loops of dense masked attention for every edge type."""
    B, N, _ = h.shape
    D_ = layer.d_out
    wh_all = layer.lin(h)
    out = torch.zeros(B, N, D_)
    cols = NN.TYPE_COLUMN
    for b in range(B):
        for i in range(N):
            acc, cnt = torch.zeros(D_), 0
            for k, (src, dst, _) in enumerate(NN.EDGE_TYPES):
                conv = layer.convs[k]
                wh = wh_all[b, :, k * D_:(k + 1) * D_]
                js = [j for j in range(N) if adj[b, i, j] > 0 and node_feat[b, i, cols[dst]] > 0
                      and node_feat[b, j, cols[src]] > 0]
                if not js:
                    continue
                if hasattr(conv, "att_src"):
                    e = torch.stack([F_leaky(wh[i] @ conv.att_dst + wh[j] @ conv.att_src) for j in js])
                    a = torch.softmax(e, 0)
                else:
                    a = torch.ones(1)
                acc = acc + (a.unsqueeze(1) * wh[js]).sum(0) + conv.bias
                cnt += 1
            if cnt:
                out[b, i] = acc / cnt
    return out


def F_leaky(x):
    return torch.nn.functional.leaky_relu(x, 0.2)


def test_dense_hetero_gat_matches_a_per_node_reference(dataset):
    data = D.load_dataset(dataset)
    torch.manual_seed(0)
    layer = NN.HeteroGAT(13, 5)
    nf = torch.from_numpy(data.node_feat[:3].copy())
    adj = torch.from_numpy(data.adj[:3].astype(np.float32))
    with torch.no_grad():
        got = layer(nf, NN.GraphMasks(nf, adj))
        want = reference_hetero(layer, nf, nf, adj)
    assert torch.isfinite(got).all()
    assert torch.allclose(got, want, atol=1e-5), (got - want).abs().max()
    pad = torch.from_numpy(data.node_mask[:3].astype(np.float32)) == 0
    assert (got[pad] == 0).all()  # padded rows give exactly zero, not NaN


def test_batched_edge_types_equal_one_attention_per_type(dataset):
    """HeteroGAT.forward (the edge types stacked, the exported form) is
    forward_per_type (one DenseGAT after another), with and without a context
    vector."""
    data = D.load_dataset(dataset)
    torch.manual_seed(1)
    layer = NN.HeteroGAT(13 + 4, 6)
    nf = torch.from_numpy(data.node_feat[:3].copy())
    adj = torch.from_numpy(data.adj[:3].astype(np.float32))
    g = NN.GraphMasks(nf, adj)
    ctx = torch.randn(3, 4)
    with torch.no_grad():
        for context, split in ((None, 0), (ctx, 13)):
            h = nf if context is not None else torch.cat([nf, torch.randn(3, nf.shape[1], 4)], dim=2)
            got = layer(h, g, context, split)
            want = layer.forward_per_type(h, g, context, split)
            assert torch.allclose(got, want, atol=1e-6), (got - want).abs().max()


def test_context_split_equals_concatenation(dataset):
    data = D.load_dataset(dataset)
    nf = torch.from_numpy(data.node_feat[:2].copy())
    g = NN.GraphMasks(nf, torch.from_numpy(data.adj[:2].astype(np.float32)))
    torch.manual_seed(0)
    layer = NN.HeteroGAT(9, 4)
    h, v = torch.randn(2, NMAX, 6), torch.randn(2, 3)
    with torch.no_grad():
        a = layer(h, g, context=v, split=6)
        b = layer(torch.cat([h, v.unsqueeze(1).expand(2, NMAX, 3)], dim=2), g)
    assert torch.allclose(a, b, atol=1e-5)


@pytest.mark.parametrize("size", ["full", "compact", "narrow"])
def test_outputs_ignore_the_amount_of_padding(dataset, size):
    """Real-node outputs must not change when more padding nodes are appended."""
    data = D.load_dataset(dataset)
    x = [torch.from_numpy(np.asarray(a[:2], dtype=np.float32)) for a in
         (data.map, data.node_feat, data.adj, data.node_mask)]
    extra = 5
    xp = [x[0], torch.nn.functional.pad(x[1], (0, 0, 0, extra)), torch.nn.functional.pad(x[2], (0, extra, 0, extra)),
          torch.nn.functional.pad(x[3], (0, extra))]
    for kind in ("statenet", "pathnet"):
        torch.manual_seed(1)
        m = NN.build(kind, NN.SIZES[kind][size]).eval()
        with torch.no_grad():
            a, b = m(*x), m(*xp)
        if kind == "statenet":
            b = b[:, :NMAX]
        assert torch.allclose(a, b, atol=1e-5), kind


def test_cropping_padding_nodes_keeps_the_losses(tmp_path):
    d = str(tmp_path / "d")
    synthetic.write_dataset(d, 3, states=S, transitions=T, grid=GRID, shard_size=3, seed=4, real_states=3,
                            real_transitions=3)
    data = D.load_dataset(d)
    b = next(iter(torch.utils.data.DataLoader(D.NngtlDataset(data, [0, 1, 2]), batch_size=3)))
    c = train.crop_nodes(b, S)
    assert c["node_feat"].shape[1] < NMAX and c["node_feat"].shape[1] >= S
    for kind, loss_fn in (("statenet", train.state_loss), ("pathnet", train.make_path_loss("weighted", 3.0))):
        torch.manual_seed(2)
        m = NN.build(kind).eval()
        with torch.no_grad():
            assert float(loss_fn(m, b, S)) == pytest.approx(float(loss_fn(m, c, S)), rel=1e-5), kind


def test_pooling_and_repeating_are_the_block_mean_and_the_block_copy():
    torch.manual_seed(3)
    x = torch.randn(2, 8, 12, 12)
    want = x.reshape(2, 8, 6, 2, 6, 2).mean(dim=(3, 5))
    assert torch.allclose(NN.pool_map(x, 2), want, atol=1e-6)
    y = torch.randn(2, 6, 6)
    want = y.repeat_interleave(2, dim=1).repeat_interleave(2, dim=2)
    assert torch.equal(NN.repeat_cells(y, 2), want)
    assert NN.pool_map(x, 1) is x and NN.repeat_cells(y, 1) is y


def test_compact_pathnet_keeps_the_output_shape_with_one_value_per_two_by_two_cells(dataset):
    data = D.load_dataset(dataset)
    x = [torch.from_numpy(np.asarray(a[:2], dtype=np.float32)) for a in
         (data.map, data.node_feat, data.adj, data.node_mask)]
    torch.manual_seed(2)
    m = NN.build("pathnet", NN.PATHNET_COMPACT).eval()
    with torch.no_grad():
        h = m(*x)
    assert h.shape == (2, GRID, GRID)
    assert torch.equal(h[:, 0::2, 0::2], h[:, 1::2, 1::2]) and torch.equal(h[:, 0::2, 0::2], h[:, 0::2, 1::2])
    assert h.std() > 0  # not a constant map
    # fewer parameters than the full-size net, and the graph layers StateNet can seed
    full = NN.build("pathnet")
    assert NN.count_parameters(m) < NN.count_parameters(full) / 1.5
    s = NN.build("statenet", NN.STATENET_COMPACT)
    assert NN.init_pathnet_from_statenet(m, s) == ["gat.1", "gat.2", "gat.3", "gat.4"]


def test_narrow_nets_keep_the_interface_with_fewer_parameters(dataset):
    """`--pathnet-size narrow`: the compact net's shapes in and out, about
    half its parameters, and StateNet can still seed its graph layers;
    `--statenet-size narrow` likewise (padding invariance of both: the
    parametrised test above)."""
    data = D.load_dataset(dataset)
    x = [torch.from_numpy(np.asarray(a[:2], dtype=np.float32)) for a in
         (data.map, data.node_feat, data.adj, data.node_mask)]
    torch.manual_seed(4)
    m = NN.build("pathnet", NN.SIZES["pathnet"]["narrow"]).eval()
    with torch.no_grad():
        h = m(*x)
    assert h.shape == (2, GRID, GRID) and h.std() > 0
    compact = NN.build("pathnet", NN.PATHNET_COMPACT)
    assert NN.count_parameters(m) < 0.6 * NN.count_parameters(compact)
    s = NN.build("statenet", NN.STATENET_COMPACT)
    assert NN.init_pathnet_from_statenet(m, s) == ["gat.1", "gat.2", "gat.3", "gat.4"]
    # `--statenet-size narrow`: a probability per node, under a third of the
    # compact StateNet's parameters
    torch.manual_seed(4)
    sn = NN.build("statenet", NN.SIZES["statenet"]["narrow"]).eval()
    with torch.no_grad():
        p = sn(*x)
    assert p.shape == (2, NMAX) and float(p.min()) >= 0.0 and float(p.max()) <= 1.0
    assert NN.count_parameters(sn) < 0.3 * NN.count_parameters(s)


def test_density_output_and_loss(dataset, tmp_path):
    data = D.load_dataset(dataset)
    x = [torch.from_numpy(np.asarray(a[:2], dtype=np.float32)) for a in
         (data.map, data.node_feat, data.adj, data.node_mask)]
    torch.manual_seed(5)
    m = NN.build("pathnet", dict(NN.PATHNET_COMPACT, output="density", density_floor=0.05)).eval()
    with torch.no_grad():
        h = m(*x)
        lg = m.logits(*x)
    assert h.shape == (2, GRID, GRID)
    assert float(h.min()) >= 0.05 - 1e-6 and torch.allclose(h.amax(dim=(1, 2)), torch.ones(2))
    # the loss is the cross entropy of the label's shares above the floor
    label = torch.full((2, GRID, GRID), 0.05)
    label[0, 3, 4] = 1.0
    label[1, 10:12, 10:12] = 0.55
    got = NN.density_loss(lg, label, 0.05)
    logp = torch.log_softmax(lg.reshape(2, -1), dim=1)
    want = -(logp[0, 3 * GRID + 4] + logp[1].reshape(GRID, GRID)[10:12, 10:12].mean()) / 2
    assert torch.allclose(got, want, atol=1e-5)
    # a label with nothing above the floor is a flat target
    flat = NN.density_loss(lg, torch.full((2, GRID, GRID), 0.05), 0.05)
    assert torch.allclose(flat, -logp.mean(dim=1).mean(), atol=1e-5)
    # it exports with tract's ops and onnxruntime gives PyTorch's values
    maxima = {"states": S, "transitions": T, "nodes": NMAX, "props": 7, "node_features": 13, "grid": GRID}
    path = str(tmp_path / "pathnet.onnx")
    proto = X.export_onnx(m, "pathnet", path, maxima, example=tuple(a[:1] for a in x))
    assert X.op_types(proto) <= X.ALLOWED_OPS
    ort = pytest.importorskip("onnxruntime")
    got = ort.InferenceSession(path, providers=["CPUExecutionProvider"]).run(
        None, dict(zip(X.INPUT_NAMES, [a[:1].numpy() for a in x])))[0]
    assert np.abs(got - h[:1].numpy()).max() < 1e-4


def test_statenet_stem_folds_into_one_convolution_at_either_size(dataset):
    data = D.load_dataset(dataset)
    x = [torch.from_numpy(np.asarray(a[:2], dtype=np.float32)) for a in
         (data.map, data.node_feat, data.adj, data.node_mask)]
    for size in ("full", "compact"):
        torch.manual_seed(4)
        m = NN.build("statenet", NN.SIZES["statenet"][size]).eval()
        with torch.no_grad():
            a = m(*x)
            m.fold_for_export()
            b = m(*x)
        assert torch.allclose(a, b, atol=1e-5), size


# ----- metrics -------------------------------------------------------------------

def test_roc_auc_and_topk():
    assert M.roc_auc(np.array([0.1, 0.4, 0.35, 0.8]), np.array([0, 0, 1, 1])) == 0.75
    assert M.roc_auc(np.array([0.5, 0.5]), np.array([0, 1])) == 0.5
    r = M.state_metrics(np.array([[0.9, 0.2, 0.8, 0.1, 0.7]]), np.array([[1, 0, 0, 1]]), np.array([4]))
    assert r["topk_hit_rate"] == 0.5 and r["accuracy"] == 0.5 and r["roc_auc"] == 0.5


def test_path_coverage():
    heat = np.zeros((1, 10, 10))
    heat[0, 0, :5] = 1.0  # top 10 free cells are row 0
    label = np.zeros((1, 10, 10))
    label[0, 0, :4] = 1
    label[0, 9, 9] = 1
    map0 = np.zeros((1, 10, 10))
    r = M.summarise_path([M.path_metrics(heat, label, map0)])
    assert r["top10_coverage_mean"] == pytest.approx(0.8)


# ----- training, export, evaluation, golden ---------------------------------------

def test_training_runs_and_changes_parameters(trained):
    met = json.load(open(os.path.join(trained, "metrics.json")))
    for kind in ("statenet", "pathnet"):
        h = met["models"][kind]["history"]
        assert len(h) == 2 and all(np.isfinite(e["train_loss"]) for e in h)
        assert met["models"][kind]["parameters"] > 0 and met["models"][kind]["onnx_bytes"] > 0
    assert met["data"]["count"] == COUNT and met["data"]["split"]["held_out"] == 1
    assert met["models"]["pathnet"]["loss_reason"]
    # the default (narrow) StateNet's attention layers are 32 wide, the narrow
    # PathNet's 64: nothing fits, so nothing is copied (the shipped PathNet was
    # seeded from the compact StateNet through --statenet: models/README.md)
    assert met["models"]["pathnet"]["initialised_from_statenet"] == []
    for k in ("accuracy", "roc_auc", "topk_hit_rate"):
        assert k in met["held_out"]["statenet"]
    assert np.isfinite(met["held_out"]["pathnet"]["bce"])
    # parameters moved away from their initial values
    for kind, seed in (("statenet", 5), ("pathnet", 6)):
        ck = torch.load(os.path.join(trained, f"{kind}.pt"), weights_only=False)
        # train.py's default size is the narrow one (the shipped nets)
        narrow = NN.build(kind, NN.SIZES[kind]["narrow"]).config
        assert {k: ck["config"][k] for k in narrow} == narrow, kind
        torch.manual_seed(seed)
        init = NN.build(kind, ck["config"]).state_dict()
        assert init.keys() == ck["state_dict"].keys(), kind
        moved = [n for n, v in ck["state_dict"].items() if v.dtype.is_floating_point and not torch.equal(v, init[n])]
        assert len(moved) > 10, kind


def test_training_reduces_the_loss_on_repeated_steps(dataset):
    data = D.load_dataset(dataset)
    ds = D.NngtlDataset(data, [0, 1], augment=False)
    b = next(iter(torch.utils.data.DataLoader(ds, batch_size=2)))
    for kind, loss_fn in (("statenet", train.state_loss), ("pathnet", train.make_path_loss("weighted", 3.0))):
        torch.manual_seed(0)
        m = NN.build(kind, {"gat_dropout": 0.0, **({"conv_dropout": 0.0} if kind == "pathnet" else {})})
        m.train()
        opt = torch.optim.Adam(m.parameters(), lr=1e-3)
        losses = []
        for _ in range(6):
            loss = loss_fn(m, b, S)
            opt.zero_grad()
            loss.backward()
            opt.step()
            losses.append(loss.item())
        assert all(np.isfinite(losses)) and losses[-1] < losses[0], (kind, losses)


def test_training_is_deterministic(dataset, trained, tmp_path):
    out = str(tmp_path / "again")
    train.main(["--data", dataset, "--out", out, "--epochs-state", "2", "--epochs-path", "2",
                "--batch", "2", "--seed", "5", "--threads", "2", "--log-every", "0"])
    for kind in ("statenet", "pathnet"):
        a = torch.load(os.path.join(trained, f"{kind}.pt"), weights_only=False)["state_dict"]
        b = torch.load(os.path.join(out, f"{kind}.pt"), weights_only=False)["state_dict"]
        assert all(torch.equal(a[k], b[k]) for k in a), kind


def test_onnx_files_have_the_contract(trained, dataset):
    man_sha = D.load_dataset(dataset).manifest_sha256
    for kind, out_name, out_shape in (("pathnet", "heatmap", [1, GRID, GRID]), ("statenet", "state_prob", [1, NMAX])):
        proto = onnx.load(os.path.join(trained, f"{kind}.onnx"))
        onnx.checker.check_model(proto)
        sig = X.io_signature(proto)
        f32 = onnx.TensorProto.FLOAT
        assert sig["inputs"] == [("map", f32, [1, 8, GRID, GRID]), ("node_feat", f32, [1, NMAX, 13]),
                                 ("adj", f32, [1, NMAX, NMAX]), ("node_mask", f32, [1, NMAX])]
        assert sig["outputs"] == [(out_name, f32, out_shape)]
        meta = X.metadata(proto)
        assert meta["nngtl_model"] == kind and meta["nmax"] == str(NMAX) and meta["states"] == str(S)
        assert meta["grid"] == str(GRID) and meta["node_features"] == "13"
        assert meta["data_manifest_sha256"] == man_sha and meta["data_count"] == str(COUNT)
        assert proto.opset_import[0].version == X.OPSET
        assert X.op_types(proto) <= X.ALLOWED_OPS
        assert not X.op_types(proto) & {"ScatterND", "NonZero", "Loop", "If", "Shape", "ConstantOfShape", "Expand"}
        assert X.constant_nodes(proto) == []  # no weight arithmetic left for the runtime


def test_onnx_matches_pytorch(trained, dataset):
    ort = pytest.importorskip("onnxruntime")
    data = D.load_dataset(dataset)
    x = [np.ascontiguousarray(np.asarray(a[5:6], dtype=np.float32)) for a in
         (data.map, data.node_feat, data.adj, data.node_mask)]
    for kind in ("pathnet", "statenet"):
        model, _ = E.load_checkpoint(os.path.join(trained, f"{kind}.pt"))
        with torch.no_grad():
            want = model(*[torch.from_numpy(a) for a in x]).numpy()
        sess = ort.InferenceSession(os.path.join(trained, f"{kind}.onnx"), providers=["CPUExecutionProvider"])
        got = sess.run(None, dict(zip(X.INPUT_NAMES, x)))[0]
        assert got.shape == want.shape and np.abs(got - want).max() < 1e-4, kind


def test_evaluate_command(trained, dataset, tmp_path, capsys):
    out = str(tmp_path / "eval.json")
    assert E.main(["--data", dataset, "--models", trained, "--json", out]) == 0
    r = json.load(open(out))
    assert r["held_out_instances"] == 1
    assert "statenet" in r and "pathnet" in r and r["backend"]
    torch_r = E.main(["--data", dataset, "--models", trained, "--backend", "torch", "--json", out + ".t"])
    assert torch_r == 0
    rt = json.load(open(out + ".t"))
    assert rt["pathnet"]["bce"] == pytest.approx(r["pathnet"]["bce"], rel=1e-4)


@pytest.mark.parametrize("with_data", [True, False])
def test_golden_files(trained, dataset, tmp_path, with_data):
    out = str(tmp_path / "golden")
    G.main(["--models", trained, "--out", out] + (["--data", dataset] if with_data else []))
    shapes = {"map": (1, 8, GRID, GRID), "node_feat": (1, NMAX, 13), "adj": (1, NMAX, NMAX),
              "node_mask": (1, NMAX), "heatmap": (1, GRID, GRID), "state_prob": (1, NMAX)}
    arrs = {}
    for k, shape in shapes.items():
        a = np.load(os.path.join(out, f"{k}.npy"))
        assert a.shape == shape and a.dtype == np.dtype("<f4") and a.flags["C_CONTIGUOUS"], k
        arrs[k] = a
    if with_data:
        data = D.load_dataset(dataset)
        assert np.array_equal(arrs["map"][0], data.map[5].astype(np.float32))
    ort = pytest.importorskip("onnxruntime")
    for kind, name in (("pathnet", "heatmap"), ("statenet", "state_prob")):
        sess = ort.InferenceSession(os.path.join(trained, f"{kind}.onnx"), providers=["CPUExecutionProvider"])
        got = sess.run(None, {k: arrs[k] for k in X.INPUT_NAMES})[0]
        assert np.abs(got - arrs[name]).max() < 1e-4


@pytest.mark.skipif(not os.environ.get("NNGTL_BIN"), reason="NNGTL_BIN not set")
def test_rust_models_check(tmp_path):
    """Trains one step at the Rust encoder's maxima (32 states, 128 transition
    nodes unless NNGTL_TEST_STATES / NNGTL_TEST_TRANSITIONS say otherwise) and
    has `nngtl models check` load and run both ONNX files with tract."""
    states = int(os.environ.get("NNGTL_TEST_STATES", "32"))
    transitions = int(os.environ.get("NNGTL_TEST_TRANSITIONS", "128"))
    d, out = str(tmp_path / "data"), str(tmp_path / "models")
    synthetic.write_dataset(d, 3, states=states, transitions=transitions, grid=GRID, shard_size=3, seed=2)
    assert train.main(["--data", d, "--out", out, "--epochs-state", "1", "--epochs-path", "1", "--batch", "2",
                       "--log-every", "0"]) == 0
    r = subprocess.run([os.environ["NNGTL_BIN"], "models", "check", out], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr


def test_truncated_distance_is_exact_within_its_radius():
    from nngtl_train import labels as L

    rng = np.random.default_rng(3)
    mask = rng.random((2, 40, 40)) < 0.01
    mask[0, 5, 7] = True
    d = L.truncated_sq_distance(mask, 9)
    yy, xx = np.mgrid[:40, :40]
    for b in range(2):
        pts = np.argwhere(mask[b])
        brute = np.min((yy[None] - pts[:, 0, None, None]) ** 2 + (xx[None] - pts[:, 1, None, None]) ** 2, axis=0)
        inside = brute <= 81
        assert np.array_equal(d[b][inside], brute[inside].astype(np.float32))
        assert np.all(d[b][~inside] > 81)


def test_target_label_is_hot_on_the_visited_region_only():
    from nngtl_train import labels as L

    g = 50
    m = np.zeros((1, 8, g, g), dtype=np.int8)
    m[0, 1, 10:13, 10:13] = 1  # l1: the path passes through it
    m[0, 2, 40:43, 40:43] = 1  # l2: the path never comes near
    path = np.zeros((1, g, g), dtype=np.uint8)
    path[0, 11, 0:12] = 1
    y = L.target_label(m, path)
    assert y[0, 11, 11] == 1.0, "inside the visited region"
    assert y[0, 41, 41] == L.FLOOR, "an unvisited region stays at the floor"
    assert abs(y[0, 11, 2] - L.PATH_WEIGHT) < 1e-6, "on the path, away from the region"
    assert y.min() == np.float32(L.FLOOR) and y.max() <= 1.0
    prior = L.hand_prior(m)
    assert prior[0, 41, 41] == 1.0 and prior[0, 11, 11] == 1.0, "the hand prior has every region"
    u8 = L.label_u8("target", m, path)
    assert u8.dtype == np.uint8 and u8[0, 11, 11] == 255


def one_region_and_a_path(g: int = 50):
    """A map with region l1 at cells 10..12 and a path along row 11 into it."""
    m = np.zeros((1, 8, g, g), dtype=np.int8)
    m[0, 1, 10:13, 10:13] = 1
    path = np.zeros((1, g, g), dtype=np.uint8)
    path[0, 11, 0:12] = 1
    return m, path


def test_sharp_label_is_the_target_squared():
    from nngtl_train import labels as L

    m, path = one_region_and_a_path()
    target = L.target_label(m, path)
    sharp = L.label_u8("sharp", m, path)
    assert sharp.dtype == np.uint8
    assert np.array_equal(sharp, np.rint(np.square(target) * 255).astype(np.uint8))
    assert sharp[0, 11, 11] == 255, "inside the visited region, as the target"
    assert sharp[0, 11, 2] == round(L.PATH_WEIGHT**2 * 255), "the corridor squared"
    assert sharp[0, 41, 41] == round(L.FLOOR**2 * 255), "the floor squared"


def test_route_label_weighs_the_path_as_the_regions():
    from nngtl_train import labels as L

    m, path = one_region_and_a_path()
    route = L.label_u8("route", m, path)
    sharp = L.label_u8("sharp", m, path)
    assert route[0, 11, 2] == 255, "on the path, away from the region: as heavy as the region"
    assert sharp[0, 11, 2] < 30
    assert route[0, 11, 11] == 255 and route[0, 41, 41] == sharp[0, 41, 41], "regions and floor as sharp's"
    assert route[0, 14, 2] < route[0, 12, 2] < 255, "the corridor falls off across the path"


def test_floor_plan_parts_get_their_own_label(dataset, tmp_path):
    """--floor-label: the parts made with --floorplans (their manifest says so)
    get that label, the others --label's."""
    other = str(tmp_path / "floor")
    synthetic.write_dataset(other, 4, states=S, transitions=T, grid=GRID, shard_size=4, seed=9)
    a, b = D.load_dataset(dataset), D.load_dataset(other)
    assert not D.is_floorplans(a)
    b.manifest["options"] = {"floorplans": True}
    assert D.is_floorplans(b)
    joined, ranges = D.join_datasets([a, b])
    parts = [(r, "route") for p, r in zip([a, b], ranges) if D.is_floorplans(p)]
    D.attach_label(joined, "sharp", parts)
    assert np.array_equal(joined.label[:COUNT], L_u8("sharp", a))
    assert np.array_equal(joined.label[COUNT:], L_u8("route", b))
    assert joined.label_kind == f"sharp, route on {COUNT}..{COUNT + 4}"


def L_u8(kind, data):
    from nngtl_train import labels as L

    return L.label_u8(kind, data.map, data.path)


def test_two_data_sets_train_together_fine_tuned_and_scored_apart(dataset, trained, tmp_path):
    """--data twice: each keeps its own last 10% held out and metrics.json scores
    each; --init-statenet / --init-pathnet start from trained weights."""
    other = str(tmp_path / "other")
    synthetic.write_dataset(other, 4, states=S, transitions=T, grid=GRID, shard_size=4, seed=9)
    a, b = D.load_dataset(dataset), D.load_dataset(other)
    joined, ranges = D.join_datasets([a, b])
    assert ranges == [(0, COUNT), (COUNT, COUNT + 4)]
    assert len(joined) == COUNT + 4
    assert np.array_equal(joined.map[COUNT:], b.map)
    tr, held, per_part = D.split_ranges(ranges)
    assert [list(h) for h in per_part] == [[COUNT - 1], [COUNT + 3]]
    assert sorted(list(tr) + list(held)) == list(range(COUNT + 4))
    out = str(tmp_path / "tuned")
    rc = train.main(["--data", dataset, "--data", other, "--out", out, "--epochs-state", "1",
                     "--epochs-path", "1", "--batch", "2", "--seed", "5", "--threads", "2", "--log-every", "0",
                     "--init-statenet", os.path.join(trained, "statenet.pt"),
                     "--init-pathnet", os.path.join(trained, "pathnet.pt")])
    assert rc == 0
    with open(os.path.join(out, "metrics.json")) as f:
        m = json.load(f)
    assert sorted(m["held_out_by_data"]) == sorted([os.path.abspath(dataset), os.path.abspath(other)])
    assert m["models"]["pathnet"]["initialised_from"]["from"] == os.path.abspath(os.path.join(trained, "pathnet.pt"))
    assert m["models"]["statenet"]["initialised_from"]["from"] == os.path.abspath(os.path.join(trained, "statenet.pt"))
    assert m["models"]["statenet"]["reused"] is None
    assert [p["count"] for p in m["data"]["parts"]] == [COUNT, 4]
    # Fine-tuning moved the weights it started from.
    start = torch.load(os.path.join(trained, "pathnet.pt"), weights_only=False)["state_dict"]
    tuned = torch.load(os.path.join(out, "pathnet.pt"), weights_only=False)["state_dict"]
    assert set(start) == set(tuned)
    assert any(not torch.equal(start[k], tuned[k]) for k in start if start[k].is_floating_point())
