"""A checkpoint's bytes are a function of its contents (killed-and-resumed runs compare by sha256)."""

from __future__ import annotations

import torch
from safetensors import safe_open
from safetensors.torch import load_file

from affsim.model.checkpoint import write_weights


def test_the_same_weights_give_the_same_file_bytes(tmp_path) -> None:
    # safetensors keeps the metadata in a Rust HashMap: its key order was random
    # per call, so two saves of the same tensors differed (found by benchmarks.faults).
    state = {"w": torch.arange(6, dtype=torch.float32).reshape(2, 3), "b": torch.ones(3)}
    files = []
    for i in range(16):
        p = tmp_path / f"{i}.safetensors"
        write_weights(state, p, "adllm")
        files.append(p.read_bytes())
    assert len(set(files)) == 1
    p = tmp_path / "0.safetensors"
    with safe_open(str(p), framework="pt") as f:
        assert f.metadata() == {"format": "affsim-checkpoint-v1", "kind": "adllm"}
    loaded = load_file(str(p))
    assert all(torch.equal(loaded[k], v) for k, v in state.items())
