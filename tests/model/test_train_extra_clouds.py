"""Training options that buy segmenter supervision: extra dense-label clouds per
step, and a warm start from a trained 3D-ADLLM."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import torch
from safetensors.torch import load_file

from affsim.model.train import run_train
from affsim.model.train_config import TrainConfig
from affsim.model.train_setup import build_runtime
from tests.model.helpers import TINY_BACKBONE, TINY_TRAIN


@pytest.fixture(scope="module")
def data(tiny_dataset: Path) -> Path:
    return tiny_dataset  # the session's (tests/model/conftest.py): read only


@pytest.fixture(scope="module")
def base(data: Path) -> dict:
    return dict(
        TINY_TRAIN,
        data=str(data),
        steps=3,
        eval_every=0,
        save_every=3,
        backbone_overrides=TINY_BACKBONE,
    )


@pytest.fixture(scope="module")
def rops(base: dict, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("extra_rops") / "rops"
    return run_train(TrainConfig(out=str(out), stage="rops", **base), progress=False).checkpoint


def _weights(ckpt: Path) -> dict[str, torch.Tensor]:
    return load_file(str(ckpt / "model.safetensors"))


def _rows(ckpt: Path) -> list[dict]:
    lines = (ckpt.parent / "metrics.jsonl").read_text().splitlines()
    return [json.loads(x) for x in lines if '"loss"' in x]


@pytest.mark.slow
def test_dense_clouds_train_the_backbone_deterministically(base, rops, tmp_path) -> None:
    cfg = {**base, "init_from": str(rops), "freeze_backbone": False}
    plain = run_train(TrainConfig(out=str(tmp_path / "p"), **cfg), progress=False).checkpoint
    runs = [
        run_train(
            TrainConfig(out=str(tmp_path / f"d{i}"), dense_clouds=3, **cfg), progress=False
        ).checkpoint
        for i in range(2)
    ]
    a, b, p = _weights(runs[0]), _weights(runs[1]), _weights(plain)
    assert all(torch.equal(a[k], b[k]) for k in a), "the same seed must give the same weights"
    backbone = [k for k in a if k.startswith("segmenter.backbone.") and a[k].is_floating_point()]
    # the extra clouds reach the backbone: its weights differ from a run without them
    assert any(not torch.equal(a[k], p[k]) for k in backbone)
    rows = _rows(runs[0])
    assert rows and all(r["dense_extra"] > 0 for r in rows)
    assert all("dense_extra" not in r for r in _rows(plain))


@pytest.mark.slow
def test_dense_clouds_resume_exactly(base, rops, tmp_path) -> None:
    cfg = TrainConfig(out=str(tmp_path / "r"), init_from=str(rops), dense_clouds=2, **base)
    whole = run_train(
        TrainConfig(**{**cfg.to_dict(), "out": str(tmp_path / "w")}), progress=False
    ).checkpoint
    run_train(cfg, progress=False, stop_after=1)
    resumed = run_train(cfg, progress=False).checkpoint
    a, b = _weights(whole), _weights(resumed)
    assert all(torch.equal(a[k], b[k]) for k in a)


def test_dense_clouds_need_a_dense_head() -> None:
    with pytest.raises(ValueError, match="dense_clouds trains the dense label head"):
        TrainConfig(data="d", out="o", model="openad", dense_clouds=4)
    with pytest.raises(ValueError, match="dense_clouds trains the dense label head"):
        TrainConfig(
            data="d", out="o", no_rops=True, dense_weight=0.0, label_route=False, dense_clouds=4
        )
    with pytest.raises(ValueError, match="dense_clouds must be >= 0"):
        TrainConfig(data="d", out="o", no_rops=True, dense_clouds=-1)


@pytest.mark.slow
def test_warm_start_holds_every_trained_weight(base, rops, tmp_path) -> None:
    first = run_train(
        TrainConfig(out=str(tmp_path / "a"), init_from=str(rops), **base), progress=False
    ).checkpoint
    warm = TrainConfig(out=str(tmp_path / "b"), init_from=str(first), **base)
    model = build_runtime(warm, torch.device("cpu")).model
    state = model.trainable_state_dict()
    saved = _weights(first)
    assert saved.keys() == state.keys()
    assert all(torch.equal(state[k], saved[k]) for k in saved)
    # and training on from it moves the weights, keeping the learned logit bias
    after = _weights(run_train(warm, progress=False).checkpoint)
    assert any(not torch.equal(after[k], saved[k]) for k in saved)


def test_a_checkpoint_of_another_kind_is_refused(base, tmp_path) -> None:
    one = {**base, "steps": 1, "save_every": 1, "backbone": "point_transformer"}
    openad = run_train(
        TrainConfig(out=str(tmp_path / "o"), model="openad", **one), progress=False
    ).checkpoint
    cfg = TrainConfig(out=str(tmp_path / "x"), init_from=str(openad), **base)
    with pytest.raises(ValueError, match="not a ROPS or 3D-ADLLM one"):
        build_runtime(cfg, torch.device("cpu"))


@pytest.mark.slow
def test_dense_only_moves_the_backbone_and_dense_head_alone(base, rops, tmp_path) -> None:
    first = run_train(
        TrainConfig(out=str(tmp_path / "a"), init_from=str(rops), **base), progress=False
    ).checkpoint
    cfg = {**base, "init_from": str(first), "dense_clouds": 3, "dense_only": True}
    runs = [
        run_train(TrainConfig(out=str(tmp_path / f"d{i}"), **cfg), progress=False).checkpoint
        for i in range(2)
    ]
    before, a, b = _weights(first), _weights(runs[0]), _weights(runs[1])
    assert a.keys() == before.keys()
    assert all(torch.equal(a[k], b[k]) for k in a), "the same seed must give the same weights"
    trained = ("segmenter.backbone.", "segmenter.dense.")
    moved = {k for k in a if not torch.equal(a[k], before[k])}
    assert moved, "a dense-only run must train something"
    assert all(k.startswith(trained) for k in moved), sorted(
        moved - {k for k in moved if k.startswith(trained)}
    )
    assert any(k.startswith("segmenter.dense.") for k in moved)
    assert any(k.startswith("segmenter.backbone.") for k in moved)
    rows = _rows(runs[0])
    assert rows and all(r["dense_extra"] > 0 and r["loss"] == r["dense_extra"] for r in rows)


@pytest.mark.slow
def test_validation_reports_the_dense_head_alone(base, rops, tmp_path) -> None:
    cfg = TrainConfig(
        out=str(tmp_path / "v"), init_from=str(rops), **{**base, "steps": 1, "save_every": 1}
    )
    metrics = run_train(cfg, progress=False).metrics
    assert 0.0 <= metrics["val_dense_miou_i"] <= 1.0
    assert 0.0 <= metrics["val_dense_miou_c"] <= 1.0


def test_dense_only_needs_dense_clouds_and_a_free_backbone() -> None:
    with pytest.raises(ValueError, match="pass --dense-clouds K"):
        TrainConfig(data="d", out="o", no_rops=True, dense_only=True)
    with pytest.raises(ValueError, match="cannot be frozen"):
        TrainConfig(
            data="d", out="o", no_rops=True, dense_only=True, dense_clouds=2, freeze_backbone=True
        )


@pytest.mark.slow
def test_the_training_record_names_a_dense_only_run(base, rops, tmp_path) -> None:
    from affsim.benchmarks.trained_defaults import summarise, to_markdown

    one = {**base, "eval_every": 1, "steps": 2, "save_every": 2}
    iras = tmp_path / "iras"
    run_train(TrainConfig(out=str(iras), init_from=str(rops), **one), progress=False)
    dense = tmp_path / "dense"
    run_train(
        TrainConfig(
            out=str(dense),
            init_from=str(iras / "checkpoint"),
            dense_only=True,
            dense_clouds=2,
            **one,
        ),
        progress=False,
    )
    rows = [summarise(iras), summarise(dense)]
    assert rows[0]["kind"] == "adllm" and rows[1]["kind"] == "adllm (dense-only)"
    assert [s for s, _ in rows[1]["dense"]] == [1, 2]
    md = to_markdown(rows)
    assert "| dense | adllm (dense-only) | 2 (4 clouds) |" in md
    assert "dense-head mIoU^c by step" in md and "| dense | 1: " in md


@pytest.mark.slow
def test_val_selection_scores_each_setting_on_val(base, rops, data, tmp_path, capsys) -> None:
    from affsim.benchmarks import val_selection

    one = {**base, "steps": 1, "save_every": 1}
    ckpt = run_train(
        TrainConfig(out=str(tmp_path / "a"), init_from=str(rops), **one), progress=False
    ).checkpoint
    row = val_selection.score(ckpt, data, items=4)
    assert len(row) == len(val_selection.SETTINGS) and all(0.0 <= x <= 100.0 for x in row)
    val_selection.main([str(ckpt), "--data", str(data), "--items", "4", "--no-results"])
    out = capsys.readouterr().out
    assert f"| {ckpt} | " in out and "closed full | closed partial | open full" in out
    with pytest.raises(SystemExit):
        val_selection.main([str(ckpt), "--items", "0", "--no-results"])
