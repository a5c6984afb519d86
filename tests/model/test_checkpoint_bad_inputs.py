"""Damaged checkpoint files found by the bad-input probe: each a clear error naming the file."""

from __future__ import annotations

import json
import os
import pickle
from pathlib import Path

import pytest
import torch

from affsim.model.checkpoint import load_train_state, read_info


def _folder(tmp_path: Path, config: object) -> Path:
    ck = tmp_path / "checkpoint"
    ck.mkdir()
    (ck / "config.json").write_text(config if isinstance(config, str) else json.dumps(config))
    return ck


def _valid_config() -> dict:
    from affsim import vocab
    from affsim.model.checkpoint import FORMAT

    return {
        "format": FORMAT,
        "kind": "openad",
        "model_config": {},
        "train_config": {},
        "step": 3,
        "affordances": list(vocab.AFFORDANCES),
    }


@pytest.mark.parametrize("text", ["{oops", "[1, 2]", '"a string"', ""])
def test_config_that_is_not_a_json_object_names_the_file(tmp_path, text) -> None:
    ck = _folder(tmp_path, text)
    with pytest.raises(ValueError, match=r"config\.json"):
        read_info(ck)


@pytest.mark.parametrize("step", [-3, 1.5, "7", None, True])
def test_step_must_be_a_non_negative_integer(tmp_path, step) -> None:
    cfg = _valid_config()
    cfg["step"] = step
    with pytest.raises(ValueError, match=r"config\.json.*step"):
        read_info(_folder(tmp_path, cfg))


def test_a_valid_config_still_reads(tmp_path) -> None:
    assert read_info(_folder(tmp_path, _valid_config())).step == 3


class _Evil:
    def __reduce__(self):
        return (os.system, ("true",))


def test_an_unsafe_train_state_names_the_file_and_runs_nothing(tmp_path) -> None:
    ck = _folder(tmp_path, _valid_config())
    (ck / "train_state.pt").write_bytes(pickle.dumps(_Evil()))
    with pytest.raises(pickle.UnpicklingError, match=r"train_state\.pt"):
        load_train_state(ck)


def test_a_truncated_train_state_names_the_file(tmp_path) -> None:
    ck = _folder(tmp_path, _valid_config())
    torch.save({"optimizer": {}, "scheduler": {}}, ck / "train_state.pt")
    data = (ck / "train_state.pt").read_bytes()
    (ck / "train_state.pt").write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match=r"train_state\.pt"):
        load_train_state(ck)
