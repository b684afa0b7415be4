"""Reproducible training (issue 13): one seed and one command give the same policy, bit for
bit, on the same machine; a different seed gives a different one."""

from __future__ import annotations

import os
import subprocess
import sys
import zipfile

import numpy as np
import pytest

RESTAB = "RodSleeve/Restabilize-v0"


def _train_cli(tmp_path, cfg, name, seed):
    env = dict(os.environ, NUMBA_NUM_THREADS="1", OMP_NUM_THREADS="1")
    r = subprocess.run(
        [sys.executable, "-m", "rodsleeve_cli", "train", "--env", RESTAB, "--config", str(cfg),
         "--seed", str(seed), "--out", str(tmp_path), "--run-name", name, "--no-progress"],
        check=False, capture_output=True, text=True, timeout=600, env=env,
    )
    assert r.returncode == 0, r.stderr
    return tmp_path / name


def _weights(run_dir):
    """Every array of the final model's parameters (policy and optimizer state)."""
    import io

    import torch

    out = {}
    with zipfile.ZipFile(run_dir / "final_model.zip") as z:
        for member in ("policy.pth", "policy.optimizer.pth"):
            state = torch.load(io.BytesIO(z.read(member)), map_location="cpu")
            flat = state if member == "policy.pth" else {
                f"opt{k}{j}": v for k, st in state["state"].items() for j, v in st.items()
            }
            for k, v in flat.items():
                if hasattr(v, "numpy"):
                    out[f"{member}:{k}"] = v.numpy()
    return out


@pytest.mark.slow
def test_same_seed_same_policy_bit_for_bit(tmp_path, tiny_ppo_config):
    pytest.importorskip("torch")
    # the shipped robust PPO entry with a small budget: 4 updates of 8 rods x 128 steps
    cfg = tiny_ppo_config("repro.yaml", n_timesteps=4096, eval_freq=2048, robust=True)
    a = _weights(_train_cli(tmp_path, cfg, "a", 7))
    b = _weights(_train_cli(tmp_path, cfg, "b", 7))
    c = _weights(_train_cli(tmp_path, cfg, "c", 8))
    assert a.keys() == b.keys() and len(a) > 6
    for k in a:
        assert np.array_equal(a[k], b[k]), f"{k} differs between two runs with seed 7"
    assert any(not np.array_equal(a[k], c[k]) for k in a), "seeds 7 and 8 gave the same weights"
    # the whole run folder's results agree too: the validation curve and the exported policy
    assert (tmp_path / "a" / "evaluations.csv").read_text().split("\n")[1].split(",")[2:] == (
        tmp_path / "b" / "evaluations.csv").read_text().split("\n")[1].split(",")[2:]
    pa, pb = np.load(tmp_path / "a" / "policy.npz"), np.load(tmp_path / "b" / "policy.npz")
    assert all(np.array_equal(pa[k], pb[k]) for k in pa.files if k != "meta")
