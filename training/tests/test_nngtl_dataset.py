"""A data set written by the Rust `nngtl dataset`, read with plain numpy and
with this package's loader: shapes, dtypes, and the label covers the expert
path. Needs NNGTL_BIN (the built binary); CI sets it, so there it never skips."""
import json
import os
import subprocess

import numpy as np
import pytest

from nngtl_train import data as nndata

BIN = os.environ.get("NNGTL_BIN")


@pytest.mark.skipif(not BIN and not os.environ.get("CI"), reason="NNGTL_BIN not set")
def test_rust_dataset_reads_with_numpy(tmp_path):
    assert BIN, "CI must set NNGTL_BIN to the built nngtl binary"
    out = tmp_path / "ds"
    r = subprocess.run([BIN, "dataset", str(out), "--count", "7", "--seed", "11", "--per-shard", "4"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["count"] == 7 and len(manifest["shards"]) == 2
    m = manifest["maxima"]
    n_total = 0
    for shard in manifest["shards"]:
        z = np.load(out / shard["file"])
        n = shard["count"]
        n_total += n
        assert z["map"].shape == (n, 8, 200, 200) and z["map"].dtype == np.int8
        assert z["path"].shape == (n, 200, 200) and z["path"].dtype == np.uint8
        assert z["node_feat"].shape == (n, m["nodes"], 13) and z["node_feat"].dtype == np.float32
        assert z["adj"].shape == (n, m["nodes"], m["nodes"]) and z["adj"].dtype == np.uint8
        assert z["state_label"].shape == (n, m["states"])
        assert set(np.unique(z["map"])) <= {-1, 0, 1}
        for i in range(n):
            # exactly one start cell; the expert path's waypoints are labelled
            assert (z["map"][i, 0] == -1).sum() == 1
            k = z["expert_points"][i]
            pts = z["expert"][i, :k]
            covered = 0
            for x, y in pts:
                cells = {(min(199, max(0, int((1 - y - dy) * 200))), min(199, max(0, int((x + dx) * 200))))
                         for dx in (-1e-5, 1e-5) for dy in (-1e-5, 1e-5)}
                covered += any(z["path"][i][rc] == 1 for rc in cells)
            assert covered == k, f"instance {i}: {covered} of {k} waypoints labelled"
            assert z["expert_cost"][i] >= 0.5
            # the initial state is on the expert run
            q0 = int(np.argmax(z["node_feat"][i, :, 0]))
            assert z["state_label"][i, q0] == 1
    assert n_total == 7
    # and the training loader accepts it (checksums, split)
    arrays = nndata.load_dataset(str(out))
    assert arrays.map.shape[0] == 7
