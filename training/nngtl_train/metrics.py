"""Held-out metrics of both networks (plain numpy, no sklearn)."""

from __future__ import annotations

import math

import numpy as np

TOP_FRACTION = 0.1


def path_metrics(heat: np.ndarray, label: np.ndarray, map0: np.ndarray, top_fraction: float = TOP_FRACTION) -> dict:
    """PathNet metrics over a batch of instances.

    heat [B, G, G] probabilities, label [B, G, G] 0/1, map0 [B, G, G] map channel 0
    (1 = obstacle). For each instance the free cells (map0 != 1) are ranked by
    heat; `coverage` is the share of label-1 cells inside the top
    ceil(top_fraction * free) of them (ties broken by cell index, so the count is
    exact). Returns per-instance lists to be pooled by `summarise_path`.
    """
    heat = np.asarray(heat, dtype=np.float64)
    label = np.asarray(label) > 0
    free = np.asarray(map0) != 1
    coverage, hits, positives, bce_sum, cells = [], 0, 0, 0.0, 0
    eps = 1e-7
    for b in range(heat.shape[0]):
        h = heat[b][free[b]]
        y = label[b][free[b]]
        k = int(math.ceil(top_fraction * h.size))
        top = np.argsort(-h, kind="stable")[:k]
        npos = int(y.sum())
        hit = int(y[top].sum())
        if npos > 0:
            coverage.append(hit / npos)
        hits += hit
        positives += npos
        p = np.clip(heat[b], eps, 1 - eps)
        yy = label[b]
        bce_sum += float(-(yy * np.log(p) + (~yy) * np.log(1 - p)).sum())
        cells += p.size
    return {"coverage": coverage, "hits": hits, "positives": positives, "bce_sum": bce_sum, "cells": cells}


def mass_metrics(heats: dict, path: np.ndarray, visited: np.ndarray, map0: np.ndarray) -> dict:
    """What C-2 uses: the share of a heatmap's mass (over the free cells, as
    the sampler normalises it) on the cells of the regions the optimal
    prefix visits, and on the optimal prefix's cells.

    heats: name -> [B, G, G] heatmap (e.g. "pathnet", "hand_prior");
    path, visited: [B, G, G] bool; map0: map channel 0 (1 = obstacle).
    Returns per-instance lists (pooled by `summarise_mass`), with the
    chance shares (the cells' share of the free cells: a flat heatmap).
    """
    free = np.asarray(map0) != 1
    path = np.asarray(path) > 0
    visited = np.asarray(visited, dtype=bool)
    out = {f"{n}_{w}": [] for n in list(heats) + ["chance"] for w in ("regions", "path")}
    for b in range(free.shape[0]):
        f = free[b]
        if not visited[b].any() or not path[b].any():
            continue
        nfree = max(1, int(f.sum()))
        out["chance_regions"].append(float((visited[b] & f).sum()) / nfree)
        out["chance_path"].append(float((path[b] & f).sum()) / nfree)
        for n, h in heats.items():
            hb = np.asarray(h[b], dtype=np.float64) * f
            total = hb.sum()
            if total <= 0:
                out[f"{n}_regions"].append(0.0)
                out[f"{n}_path"].append(0.0)
                continue
            out[f"{n}_regions"].append(float(hb[visited[b]].sum() / total))
            out[f"{n}_path"].append(float(hb[path[b]].sum() / total))
    return out


def summarise_mass(parts: list[dict]) -> dict:
    """Means of `mass_metrics` lists over all instances: `mass_<heatmap>_<where>`."""
    keys = parts[0].keys() if parts else []
    res = {}
    for k in keys:
        v = [x for p in parts for x in p[k]]
        res[f"mass_{k}"] = float(np.mean(v)) if v else float("nan")
    res["mass_instances"] = len([x for p in parts for x in p.get("chance_regions", [])])
    return res


def summarise_path(parts: list[dict]) -> dict:
    cov = [c for p in parts for c in p["coverage"]]
    hits = sum(p["hits"] for p in parts)
    pos = sum(p["positives"] for p in parts)
    cells = sum(p["cells"] for p in parts)
    return {
        "top10_coverage_mean": float(np.mean(cov)) if cov else float("nan"),
        "top10_coverage_pooled": hits / pos if pos else float("nan"),
        "bce": sum(p["bce_sum"] for p in parts) / cells if cells else float("nan"),
        "instances_with_path": len(cov),
        "chance_coverage": TOP_FRACTION,
    }


def roc_auc(scores: np.ndarray, labels: np.ndarray) -> float:
    """Area under the ROC curve = P(score of a random positive > a random negative),
    ties counted one half (Mann-Whitney U with average ranks)."""
    s = np.asarray(scores, dtype=np.float64)
    y = np.asarray(labels) > 0
    npos, nneg = int(y.sum()), int((~y).sum())
    if npos == 0 or nneg == 0:
        return float("nan")
    order = np.argsort(s, kind="mergesort")
    ranks = np.empty(len(s), dtype=np.float64)
    sorted_s = s[order]
    i = 0
    while i < len(s):
        j = i
        while j + 1 < len(s) and sorted_s[j + 1] == sorted_s[i]:
            j += 1
        ranks[order[i:j + 1]] = 0.5 * (i + j) + 1.0
        i = j + 1
    return float((ranks[y].sum() - npos * (npos + 1) / 2.0) / (npos * nneg))


def state_metrics(prob: np.ndarray, label: np.ndarray, num_states: np.ndarray,
                  trivial: np.ndarray | None = None) -> dict:
    """StateNet metrics. prob [B, >=S], label [B, S], num_states [B]; only the
    first num_states[b] entries of instance b count. `trivial` [B, S] marks
    the states whose features give their label away (initial, feasible
    accepting): `nontrivial_*` are computed without them."""
    scores, labels, topk, base = [], [], [], []
    nt_scores, nt_labels = [], []
    for b in range(prob.shape[0]):
        n = int(num_states[b])
        p = np.asarray(prob[b, :n], dtype=np.float64)
        y = np.asarray(label[b, :n]) > 0
        scores.append(p)
        labels.append(y)
        if trivial is not None:
            keep = ~(np.asarray(trivial[b, :n]) > 0)
            nt_scores.append(p[keep])
            nt_labels.append(y[keep])
        k = int(y.sum())
        if k > 0:
            top = np.argsort(-p, kind="stable")[:k]
            topk.append(float(y[top].mean()))
            base.append(k / n)
    s = np.concatenate(scores) if scores else np.zeros(0)
    y = np.concatenate(labels) if labels else np.zeros(0, dtype=bool)
    return {
        "accuracy": float(((s >= 0.5) == y).mean()) if len(s) else float("nan"),
        "roc_auc": roc_auc(s, y),
        "topk_hit_rate": float(np.mean(topk)) if topk else float("nan"),
        "chance_topk_hit_rate": float(np.mean(base)) if base else float("nan"),
        "majority_accuracy": float(max(y.mean(), 1 - y.mean())) if len(y) else float("nan"),
        "state_nodes": int(len(s)),
        "positive_share": float(y.mean()) if len(y) else float("nan"),
        **(_nontrivial(nt_scores, nt_labels) if trivial is not None else {}),
    }


def _nontrivial(scores: list, labels: list) -> dict:
    s = np.concatenate(scores) if scores else np.zeros(0)
    y = np.concatenate(labels) if labels else np.zeros(0, dtype=bool)
    return {
        "nontrivial_state_nodes": int(len(s)),
        "nontrivial_roc_auc": roc_auc(s, y),
        "nontrivial_accuracy": float(((s >= 0.5) == y).mean()) if len(s) else float("nan"),
        "nontrivial_positive_share": float(y.mean()) if len(y) else float("nan"),
    }
