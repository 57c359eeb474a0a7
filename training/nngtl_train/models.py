"""PathNet and StateNet (paper section IV-C) at widths that train on two CPU cores.

The automaton graph is processed as DENSE MASKED attention over the padded
node set, so that the models export to ONNX with fixed shapes and run in
tract: no scatter, no dynamic node count.

Node types come from node_feat columns 10..13 (one-hot [state, transition,
pool], all zero = padding). An edge j -> i exists iff adj[b, i, j] == 1. The
edge types of the heterogeneous graph follow from the endpoint types:
state->transition, transition->state, state->pool, transition->pool and a
self-loop type per node type (the data format has no other same-type edges).
One attention (GAT) per edge type; a node's output is the mean over the edge
types that reach it.
"""

from __future__ import annotations

import torch
import torch.nn as nn
import torch.nn.functional as F

# (source type, destination type, how the attention is evaluated). The data
# format fixes the structure this relies on: exactly one pool node, and the
# only same-type edges are self-loops (one on every real node). So
#  - "dense": attention over the full masked N x N adjacency (state->transition,
#    transition->state);
#  - "pool": only the pool row has in-edges: the same attention computed for
#    that one row in O(N) instead of O(N^2);
#  - "self": a node's only same-type in-neighbour is itself, so the softmax
#    over one neighbour is 1 and the layer is W h_i + b on nodes of that type.
# All three give exactly what dense masked attention over the same edges gives.
EDGE_TYPES = (
    ("state", "transition", "dense"),
    ("transition", "state", "dense"),
    ("state", "pool", "pool"),
    ("transition", "pool", "pool"),
    ("state", "state", "self"),
    ("transition", "transition", "self"),
    ("pool", "pool", "self"),
)
TYPE_COLUMN = {"state": 10, "transition": 11, "pool": 12}
NEG = -1.0e9  # masked attention logit: finite, so fully masked rows stay finite


def node_types(node_feat: torch.Tensor) -> dict[str, torch.Tensor]:
    return {name: node_feat[:, :, col] for name, col in TYPE_COLUMN.items()}


class GraphMasks:
    """Per-forward precomputation of the edge-type masks, shared by all layers.

    For each edge type: `mask` (dense [B, N, N] or pool [B, 1, N] 0/1), `bias`
    (0 on edges, NEG elsewhere, same shape), `has` ([B, N, 1] 1 where the
    destination node has at least one in-edge of this type) and, for the pool
    kind, `dst` ([B, N, 1] one-hot of the pool node).
    """

    def __init__(self, node_feat: torch.Tensor, adj: torch.Tensor):
        types = node_types(node_feat)
        pool = types["pool"]
        # the pool node's in-adjacency row: [B, 1, N]
        pool_row = torch.matmul(pool.unsqueeze(1), adj)
        self.types = []
        for src, dst, kind in EDGE_TYPES:
            t = {"kind": kind}
            if kind == "dense":
                m = adj * types[dst].unsqueeze(2) * types[src].unsqueeze(1)
                t["mask"], t["bias"] = m, (1.0 - m) * NEG
                t["has"] = torch.clamp(m.sum(dim=-1, keepdim=True), max=1.0)
            elif kind == "pool":
                m = pool_row * types[src].unsqueeze(1)  # [B, 1, N]
                t["mask"], t["bias"] = m, (1.0 - m) * NEG
                t["dst"] = pool.unsqueeze(2)  # [B, N, 1]
                t["has"] = t["dst"] * torch.clamp(m.sum(dim=-1, keepdim=True), max=1.0)
            else:
                t["has"] = types[dst].unsqueeze(2)
            self.types.append(t)
        # The same, stacked for HeteroGAT's batched form: the four attention
        # types (the two pool types as dense rows: only the pool node's row
        # has in-edges, so the dense masked attention over them is the pool
        # kind's, row for row) and the three self types.
        dense = []
        for src, dst, kind in EDGE_TYPES:
            if kind != "self":
                dense.append(adj * types[dst].unsqueeze(2) * types[src].unsqueeze(1))
        m4 = torch.stack(dense, dim=1)  # [B, 4, N, N]
        self.mask4, self.bias4 = m4, (1.0 - m4) * NEG
        self.has4 = torch.stack([t["has"] for t in self.types if t["kind"] != "self"], dim=1)  # [B, 4, N, 1]
        self.has_self = torch.stack([t["has"] for t in self.types if t["kind"] == "self"], dim=1)  # [B, 3, N, 1]
        self.count = torch.clamp(sum(t["has"] for t in self.types), min=1.0)  # [B, N, 1]


class DenseGAT(nn.Module):
    """Single-head graph attention of one edge type over a masked dense adjacency.

    h'_i = sum_j alpha_ij W h_j + b,  alpha_i. = softmax_j(LeakyReLU(a_dst.W h_i + a_src.W h_j))
    over the j with an edge j -> i of this type. Nodes without such an edge
    output 0. W h is computed by the owning HeteroGAT (one fused projection
    for all edge types) and passed in as `wh`.
    """

    def __init__(self, d_out: int, kind: str = "dense"):
        super().__init__()
        self.kind = kind
        self.bias = nn.Parameter(torch.zeros(d_out))
        if kind != "self":
            bound = (6.0 / (d_out + 1)) ** 0.5
            self.att_src = nn.Parameter(torch.empty(d_out).uniform_(-bound, bound))
            self.att_dst = nn.Parameter(torch.empty(d_out).uniform_(-bound, bound))

    def forward(self, wh: torch.Tensor, t: dict) -> torch.Tensor:
        if self.kind == "self":
            return (wh + self.bias) * t["has"]
        s_dst = torch.matmul(wh, self.att_dst.unsqueeze(1))  # [B, N, 1]
        s_src = torch.matmul(wh, self.att_src.unsqueeze(1)).transpose(1, 2)  # [B, 1, N]
        if self.kind == "pool":
            s_dst = (s_dst * t["dst"]).sum(dim=1, keepdim=True)  # [B, 1, 1]: the pool node's score
        e = F.leaky_relu(s_dst + s_src, 0.2) + t["bias"]
        alpha = torch.softmax(e, dim=-1) * t["mask"]
        out = torch.matmul(alpha, wh) + self.bias  # dense [B, N, D]; pool [B, 1, D]
        return out * t["has"]  # pool: broadcast onto the pool node's row only


class HeteroGAT(nn.Module):
    """One DenseGAT per edge type, mean over the edge types that reach a node.

    The per-type projections W_t (d_in -> d_out, no bias) are stored as one
    Linear(d_in, n_types * d_out) and applied in one matrix product; block t of
    its output is W_t h. Each block is Xavier-initialised on its own.
    """

    def __init__(self, d_in: int, d_out: int):
        super().__init__()
        self.d_out = d_out
        self.lin = nn.Linear(d_in, len(EDGE_TYPES) * d_out, bias=False)
        with torch.no_grad():
            for t in range(len(EDGE_TYPES)):
                nn.init.xavier_uniform_(self.lin.weight[t * d_out:(t + 1) * d_out])
        self.convs = nn.ModuleList([DenseGAT(d_out, kind) for _, _, kind in EDGE_TYPES])

    def project(self, h, context, split):
        """W h for every edge type, [B, N, types * d_out] (see forward)."""
        if context is None:
            return self.lin(h)
        w = self.lin.weight
        return F.linear(h, w[:, :split]) + F.linear(context, w[:, split:]).unsqueeze(1)

    def forward(self, h: torch.Tensor, g: GraphMasks, context: torch.Tensor | None = None,
                split: int = 0) -> torch.Tensor:
        """`context` [B, C]: a per-graph vector appended to every node's features
        (input = [h, context], h holding the first `split` features). Computed as
        W[:, :split] h + W[:, split:] context, which equals W [h; context] without
        materialising the concatenation or projecting the same vector N times.

        The edge types are evaluated together: the four attentions as one
        masked attention over a [B, 4, N, N] stack, the three self types as
        one product. The same function as `forward_per_type` (each DenseGAT
        in turn), with a quarter of the operations in the exported graph
        (tract's optimisation of a graph costs per operation)."""
        # [B, 7, N, D]: one product with the projection's weights viewed as
        # [7, d_in, D] (a constant of the exported graph). A reshape of the
        # projected features would bake the exported node count in, and the
        # Rust side types the same graph for fewer nodes (its buckets).
        w7 = self.lin.weight.reshape(len(EDGE_TYPES), self.d_out, -1).transpose(1, 2)
        if context is None:
            wh = torch.matmul(h.unsqueeze(1), w7)
        else:
            wh = (torch.matmul(h.unsqueeze(1), w7[:, :split])
                  + torch.matmul(context.unsqueeze(1).unsqueeze(1), w7[:, split:]))
        att = [c for c in self.convs if c.kind != "self"]
        own = [c for c in self.convs if c.kind == "self"]
        k = len(att)
        wa = wh[:, :k]  # [B, 4, N, D]
        a_src = torch.stack([c.att_src for c in att]).unsqueeze(2)  # [4, D, 1]
        a_dst = torch.stack([c.att_dst for c in att]).unsqueeze(2)
        s_dst = torch.matmul(wa, a_dst)  # [B, 4, N, 1]
        s_src = torch.matmul(wa, a_src).transpose(2, 3)  # [B, 4, 1, N]
        e = F.leaky_relu(s_dst + s_src, 0.2) + g.bias4
        alpha = torch.softmax(e, dim=-1) * g.mask4
        bias4 = torch.stack([c.bias for c in att]).unsqueeze(1)  # [4, 1, D]
        out = (torch.matmul(alpha, wa) + bias4) * g.has4  # [B, 4, N, D]
        bias_self = torch.stack([c.bias for c in own]).unsqueeze(1)  # [3, 1, D]
        total = out.sum(dim=1) + ((wh[:, k:] + bias_self) * g.has_self).sum(dim=1)
        return total / g.count

    def forward_per_type(self, h: torch.Tensor, g: GraphMasks, context: torch.Tensor | None = None,
                         split: int = 0) -> torch.Tensor:
        """forward, one DenseGAT per edge type in turn (the reference)."""
        wh_all = self.project(h, context, split)
        total = None
        count = None
        # one split (backward: one concatenation) rather than seven slices
        for conv, t, wh in zip(self.convs, g.types, torch.split(wh_all, self.d_out, dim=2)):
            out = conv(wh, t)
            total = out if total is None else total + out
            count = t["has"] if count is None else count + t["has"]
        return total / torch.clamp(count, min=1.0)


def masked_mean(h: torch.Tensor, node_mask: torch.Tensor) -> torch.Tensor:
    """[B, N, D], [B, N] -> [B, D]: mean over real nodes."""
    m = node_mask.unsqueeze(2)
    return (h * m).sum(dim=1) / torch.clamp(m.sum(dim=1), min=1.0)


def broadcast_map(v: torch.Tensor, like: torch.Tensor) -> torch.Tensor:
    """[B, C] -> [B, C, H, W] with the spatial size of `like` ([B, *, H, W]).

    Written as an arithmetic broadcast so the exported graph has fixed shapes
    and no Shape/ConstantOfShape/Expand chain.
    """
    return v.unsqueeze(2).unsqueeze(3) + 0.0 * like[:, :1]


# ----- PathNet ---------------------------------------------------------------

def conv_block(c_in: int, c_out: int, dropout: float) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(c_in, c_out, 4, stride=2, padding=1, bias=False),
        nn.BatchNorm2d(c_out),
        nn.Dropout2d(dropout),
        nn.LeakyReLU(0.2),
    )


def up_block(c_in: int, c_out: int, dropout: float, output_padding: int = 0) -> nn.Sequential:
    return nn.Sequential(
        nn.ConvTranspose2d(c_in, c_out, 4, stride=2, padding=1, output_padding=output_padding, bias=False),
        nn.BatchNorm2d(c_out),
        nn.Dropout2d(dropout),
        nn.ReLU(),
    )


PATHNET_DEFAULTS = dict(
    in_channels=8,
    node_features=13,
    grid=200,
    pool=1,
    enc_widths=(8, 16, 32, 64, 128),
    gat_widths=(64, 64, 64, 64, 64),
    dec_widths=(64, 32, 16, 8, 8),
    graph_skip_channels=32,
    graph_skip_block=2,
    conv_dropout=0.1,
    gat_dropout=0.1,
    output="sigmoid",
    density_floor=0.05,
)

# The compact PathNet (`train.py --pathnet-size compact`): the map averaged over 2 x 2
# cells first, so the U-Net runs at 100 x 100 (four blocks down to 6 x 6 and
# four back), narrower decoder; its logits repeated over the 2 x 2 cells.
# Same inputs and output shape as the full-size net.
PATHNET_COMPACT = dict(
    pool=2,
    enc_widths=(16, 32, 64, 64),
    dec_widths=(32, 16, 8, 8),
    graph_skip_channels=16,
    graph_skip_block=1,
)

# A narrower compact PathNet (`--pathnet-size narrow`, measured, not shipped):
# encoder 8-16-32-32, decoder 16-8-8-8, graph skip 8 (193k parameters).
PATHNET_NARROW = dict(
    PATHNET_COMPACT,
    enc_widths=(8, 16, 32, 32),
    dec_widths=(16, 8, 8, 8),
    graph_skip_channels=8,
)


def pool_map(x: torch.Tensor, p: int) -> torch.Tensor:
    """[B, C, H, W] -> [B, C, H/p, W/p]: the mean of each p x p block, as a
    depthwise convolution with constant weights (tract runs it as a
    convolution; a reshape and a mean cost it 3 ms on 200 x 200 x 8)."""
    if p == 1:
        return x
    c = x.shape[1]
    w = torch.full((c, 1, p, p), 1.0 / (p * p), dtype=x.dtype, device=x.device)
    return F.conv2d(x, w, stride=p, groups=c)


def repeat_cells(x: torch.Tensor, p: int) -> torch.Tensor:
    """[B, h, w] -> [B, h p, w p]: each value repeated over a p x p block, as
    a transposed convolution with a kernel of ones (fixed shapes in the
    exported graph)."""
    if p == 1:
        return x
    w = torch.ones(1, 1, p, p, dtype=x.dtype, device=x.device)
    return F.conv_transpose2d(x.unsqueeze(1), w, stride=p).squeeze(1)


class PathNet(nn.Module):
    """Map encoder + automaton encoder + fusion + U-Net decoder -> [B, G, G] heatmap.

    With the defaults (the full-size net) the resolutions for a 200 x 200 map
    are 200 -> 100 -> 50 -> 25 -> 12 -> 6 and back (12 -> 25 with
    output_padding = 1). Skips: each decoder block's output is concatenated
    with the map encoder block of the same resolution; at the resolution of
    encoder block `graph_skip_block` (25 x 25) also with the third graph
    layer's pooled vector (projected, broadcast); at the last with the input
    map itself. The bottleneck gets the linear projection of all five pooled
    graph vectors, broadcast over 6 x 6. With `pool` = p the map is first
    averaged over p x p cells and the logits repeated over them.
    """

    def __init__(self, **cfg):
        super().__init__()
        c = dict(PATHNET_DEFAULTS)
        c.update(cfg)
        self.config = {k: (list(v) if isinstance(v, tuple) else v) for k, v in c.items()}
        enc, gat, dec = list(c["enc_widths"]), list(c["gat_widths"]), list(c["dec_widths"])
        n = len(enc)
        if n < 2 or len(dec) != n or len(gat) < 3:
            raise ValueError("PathNet needs as many decoder as encoder widths (at least two) and three graph layers")
        self.pool = int(c["pool"])
        grid = int(c["grid"])
        if grid % self.pool:
            raise ValueError(f"PathNet: grid {grid} is not a multiple of pool {self.pool}")
        self.skip_block = int(c["graph_skip_block"])
        if not 0 <= self.skip_block < n - 1:
            raise ValueError(f"PathNet: graph_skip_block must be below {n - 1}")
        cd, gd = c["conv_dropout"], c["gat_dropout"]

        chans = [c["in_channels"]] + enc
        self.encoder = nn.ModuleList([conv_block(chans[i], chans[i + 1], cd) for i in range(n)])
        # spatial size after each encoder block (4x4, stride 2, padding 1: floor(s / 2))
        sizes = [grid // self.pool]
        for _ in range(n):
            sizes.append(sizes[-1] // 2)

        dims = [c["node_features"]] + gat
        self.gat = nn.ModuleList([HeteroGAT(dims[i], dims[i + 1]) for i in range(len(gat))])
        self.gat_dropout = nn.Dropout(gd)

        self.fuse = nn.Linear(sum(gat), enc[-1])
        self.graph_skip = nn.Linear(gat[2], c["graph_skip_channels"])

        # decoder block i reads the block before (bottleneck: map + fused graph)
        # joined with encoder block n-1-i; the last block's output meets the map
        d_in = [2 * enc[-1]]
        for i in range(1, n):
            k = n - 1 - i
            d_in.append(dec[i - 1] + enc[k] + (c["graph_skip_channels"] if k == self.skip_block else 0))
        # output_padding makes each block's output the size of the skip it meets
        pads = [sizes[n - 1 - i] - 2 * sizes[n - i] for i in range(n)]
        self.decoder = nn.ModuleList([up_block(d_in[i], dec[i], cd, output_padding=pads[i]) for i in range(n)])
        self.head = nn.Conv2d(dec[-1] + c["in_channels"], 1, 1)

    def graph_encode(self, node_feat, adj, node_mask):
        masks = GraphMasks(node_feat, adj)
        h = node_feat
        pooled = []
        for layer in self.gat:
            h = self.gat_dropout(F.relu(layer(h, masks)))
            pooled.append(masked_mean(h, node_mask))
        return pooled

    def logits(self, map_, node_feat, adj, node_mask) -> torch.Tensor:
        n = len(self.encoder)
        m = pool_map(map_, self.pool)
        skips = []
        x = m
        for block in self.encoder:
            x = block(x)
            skips.append(x)  # full size: 100, 50, 25, 12, 6
        pooled = self.graph_encode(node_feat, adj, node_mask)
        g = self.fuse(torch.cat(pooled, dim=1))  # [B, C_last]
        x = torch.cat([x, broadcast_map(g, x)], dim=1)
        for i in range(n - 1):
            x = self.decoder[i](x)
            k = n - 2 - i
            s = skips[k]
            if k == self.skip_block:
                x = torch.cat([x, s, broadcast_map(self.graph_skip(pooled[2]), s)], dim=1)
            else:
                x = torch.cat([x, s], dim=1)
        x = self.decoder[n - 1](x)
        x = torch.cat([x, m], dim=1)
        # the 1x1 conv to one channel, written as a weighted channel sum (same
        # parameters and result as self.head(x); the conv kernel for 16 -> 1
        # channels at 200 x 200 was a third of the training step on CPU)
        w = self.head.weight[:, :, 0, 0].unsqueeze(2).unsqueeze(3)  # [1, C, 1, 1]
        out = (x * w).sum(dim=1) + self.head.bias  # [B, G/p, G/p] logits
        return repeat_cells(out, self.pool)

    def forward(self, map_, node_feat, adj, node_mask) -> torch.Tensor:
        """The heatmap in [0, 1]. `output` = "sigmoid": each cell's
        probability (trained with binary cross entropy); "density": the
        logits are a log-density over the map (trained with `density_loss`),
        shown as floor + (1 - floor) * density / its maximum, so the most
        likely cell is 1 and every cell at least the floor, as the hand
        prior's blobs are."""
        logits = self.logits(map_, node_feat, adj, node_mask)
        if self.config.get("output", "sigmoid") == "density":
            f = float(self.config.get("density_floor", 0.05))
            top = logits.amax(dim=(1, 2), keepdim=True)
            return f + (1.0 - f) * torch.exp(logits - top)
        return torch.sigmoid(logits)


def density_loss(logits: torch.Tensor, label: torch.Tensor, floor: float) -> torch.Tensor:
    """Cross entropy between the label above its floor, normalised per map,
    and the softmax of the logits over all cells ([B, H, W] both): what the
    sampler uses is the heatmap's share of mass per cell, so the loss is on
    shares. A map whose label has nothing above the floor counts as flat."""
    b = logits.shape[0]
    t = torch.clamp(label - floor, min=0.0).reshape(b, -1)
    total = t.sum(dim=1, keepdim=True)
    t = torch.where(total > 0, t / torch.clamp(total, min=1e-12), torch.full_like(t, 1.0 / t.shape[1]))
    logp = torch.log_softmax(logits.reshape(b, -1), dim=1)
    return -(t * logp).sum(dim=1).mean()


# ----- StateNet ----------------------------------------------------------------

class ResBlock(nn.Module):
    def __init__(self, c_in: int, c_out: int, stride: int):
        super().__init__()
        self.conv1 = nn.Conv2d(c_in, c_out, 3, stride=stride, padding=1, bias=False)
        self.bn1 = nn.BatchNorm2d(c_out)
        self.conv2 = nn.Conv2d(c_out, c_out, 3, padding=1, bias=False)
        self.bn2 = nn.BatchNorm2d(c_out)
        self.short = None
        if stride != 1 or c_in != c_out:
            self.short = nn.Sequential(nn.Conv2d(c_in, c_out, 1, stride=stride, bias=False), nn.BatchNorm2d(c_out))

    def forward(self, x):
        y = F.relu(self.bn1(self.conv1(x)))
        y = self.bn2(self.conv2(y))
        s = x if self.short is None else self.short(x)
        return F.relu(y + s)


STATENET_DEFAULTS = dict(
    in_channels=8,
    node_features=13,
    stem=4,
    res_widths=(16, 32, 64, 128),
    map_dim=256,
    lift_dim=256,
    gat_widths=(64, 64, 64, 64, 64),
    head_hidden=64,
    gat_dropout=0.1,
)

# The compact StateNet (`train.py --statenet-size compact`): an 8 x 8, stride 8 stem
# (200 -> 25), so the residual stages run at 25 -> 13 -> 7 -> 4; narrower lift.
STATENET_COMPACT = dict(
    stem=8,
    lift_dim=128,
    map_dim=128,
)

# A narrower compact StateNet (`--statenet-size narrow`, measured, not
# shipped): residual stages 8-16-32-64, 64-wide map vector and lift,
# 32-wide attention layers and head (151k parameters).
STATENET_NARROW = dict(
    STATENET_COMPACT,
    res_widths=(8, 16, 32, 64),
    map_dim=64,
    lift_dim=64,
    gat_widths=(32, 32, 32, 32, 32),
    head_hidden=32,
)


class StateNet(nn.Module):
    """Map -> 256-vector; node features lifted to 256 by attention; map vector
    concatenated to every node; five attention layers; two dense layers; a
    two-class softmax per node. forward() gives P(class 1) for every node.

    The map encoder stands in for the paper's ImageNet ResNet-50 (no weights
    can be downloaded here): 1x1 conv 8 -> 3, a 4x4 stride-4 stem (200 -> 50;
    cheaper than ResNet's 7x7 stride-2 conv + max pool, same output size), four
    residual stages of two 3x3 convs each (50 -> 50 -> 25 -> 13 -> 7), global
    average pool, a dense layer to 256.
    """

    def __init__(self, **cfg):
        super().__init__()
        c = dict(STATENET_DEFAULTS)
        c.update(cfg)
        self.config = {k: (list(v) if isinstance(v, tuple) else v) for k, v in c.items()}
        rw = list(c["res_widths"])
        self.to_rgb = nn.Conv2d(c["in_channels"], 3, 1)
        st = int(c["stem"])
        self.stem_conv = nn.Conv2d(3, rw[0], st, stride=st, bias=False)
        self.stem = nn.Sequential(nn.BatchNorm2d(rw[0]), nn.ReLU())
        stages = []
        prev = rw[0]
        for i, w in enumerate(rw):
            stages.append(ResBlock(prev, w, 1 if i == 0 else 2))
            prev = w
        self.stages = nn.Sequential(*stages)
        self.map_fc = nn.Linear(prev, c["map_dim"])

        self.lift = HeteroGAT(c["node_features"], c["lift_dim"])
        self.lift_dim = int(c["lift_dim"])
        gw = list(c["gat_widths"])
        dims = [c["lift_dim"] + c["map_dim"]] + gw
        self.gat = nn.ModuleList([HeteroGAT(dims[i], dims[i + 1]) for i in range(len(gw))])
        self.gat_dropout = nn.Dropout(c["gat_dropout"])
        self.fc1 = nn.Linear(gw[-1], c["head_hidden"])
        self.fc2 = nn.Linear(c["head_hidden"], 2)

    def composed_stem(self) -> tuple[torch.Tensor, torch.Tensor]:
        """Weight [C, 8, k, k] and bias [C] of stem_conv(to_rgb(.)) as one conv."""
        w_rgb = self.to_rgb.weight[:, :, 0, 0]  # [3, 8]
        w_stem = self.stem_conv.weight  # [C, 3, 4, 4]
        w = torch.matmul(w_stem.permute(0, 2, 3, 1), w_rgb).permute(0, 3, 1, 2)
        b = (w_stem.sum(dim=(2, 3)) * self.to_rgb.bias).sum(dim=1)
        return w, b

    def fold_for_export(self) -> None:
        """Bakes the composed stem into a plain Conv2d so the exported graph has
        one Conv with constant weights (call on a copy: eval/export only)."""
        w, b = self.composed_stem()
        k = w.shape[-1]
        conv = nn.Conv2d(w.shape[1], w.shape[0], k, stride=k)
        with torch.no_grad():
            conv.weight.copy_(w)
            conv.bias.copy_(b)
        self.stem_folded = conv

    def map_encode(self, map_):
        # to_rgb (1x1, 8 -> 3) then stem_conv (4x4 stride 4, no padding) is one
        # linear map: applied as a single 8 -> C conv with the composed weight
        # and bias, which is exact and avoids a full-resolution 3-channel tensor
        # (the 1x1 conv at 200 x 200 was the costliest op of a training step).
        folded = getattr(self, "stem_folded", None)
        if folded is not None:
            x = folded(map_)
        else:
            w, b = self.composed_stem()
            x = F.conv2d(map_, w, b, stride=w.shape[-1])
        x = self.stages(self.stem(x))
        return self.map_fc(x.mean(dim=(2, 3)))

    def logits(self, map_, node_feat, adj, node_mask) -> torch.Tensor:
        """[B, N, 2] class logits."""
        masks = GraphMasks(node_feat, adj)
        v = self.map_encode(map_)  # [B, M]
        h = self.lift(node_feat, masks)
        # the first layer reads [lifted node features, map vector] on every node
        h = self.gat_dropout(F.relu(self.gat[0](h, masks, context=v, split=self.lift_dim)))
        for layer in self.gat[1:]:
            h = self.gat_dropout(F.relu(layer(h, masks)))
        return self.fc2(F.relu(self.fc1(h)))

    def forward(self, map_, node_feat, adj, node_mask) -> torch.Tensor:
        p = torch.softmax(self.logits(map_, node_feat, adj, node_mask), dim=-1)
        return p[:, :, 1] * node_mask


# The sizes `train.py --pathnet-size / --statenet-size` offer: overrides of
# the defaults (full = the defaults, the nets shipped before the compact ones).
SIZES = {
    "pathnet": {"full": {}, "compact": PATHNET_COMPACT, "narrow": PATHNET_NARROW},
    "statenet": {"full": {}, "compact": STATENET_COMPACT, "narrow": STATENET_NARROW},
}


def build(kind: str, config: dict | None = None) -> nn.Module:
    cfg = dict(config or {})
    if kind == "pathnet":
        return PathNet(**cfg)
    if kind == "statenet":
        return StateNet(**cfg)
    raise ValueError(f"unknown model kind {kind!r}")


def count_parameters(model: nn.Module) -> int:
    return sum(p.numel() for p in model.parameters())


def init_pathnet_from_statenet(path: PathNet, state: StateNet) -> list[str]:
    """Copies StateNet attention layers into PathNet's graph encoder where shapes match.

    PathNet gat[k] <- StateNet gat[k] for every k whose parameter shapes all agree
    (with the default widths: k = 1..4; gat[0] differs because StateNet's first
    of the five layers reads the 256 + 256 concatenation of lifted node features
    and map vector, while PathNet's reads the 13 raw node features). Returns
    the names of the copied layers.
    """
    copied = []
    for k, (dst, src) in enumerate(zip(path.gat, state.gat)):
        sd_dst, sd_src = dst.state_dict(), src.state_dict()
        if sd_dst.keys() == sd_src.keys() and all(sd_dst[n].shape == sd_src[n].shape for n in sd_dst):
            dst.load_state_dict(sd_src)
            copied.append(f"gat.{k}")
    return copied
