"""affsim train on a tiny dataset: ROPS -> IRAS, baselines, resume, checkpoints, predictor."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch
from safetensors.torch import load_file

from affsim.model.checkpoint import load_checkpoint, read_info
from affsim.model.predictor import AffordancePredictor
from affsim.model.train import run_train
from affsim.model.train_config import TrainConfig
from tests.model.helpers import TINY_BACKBONE, TINY_TRAIN


@pytest.fixture(scope="module")
def data(tiny_dataset: Path) -> Path:
    return tiny_dataset  # the session's (tests/model/conftest.py): read only


@pytest.fixture(scope="module")
def runs(data: Path, tmp_path_factory) -> dict[str, Path]:
    """ROPS, then IRAS from it: the two stages of 3D-ADLLM, 4 steps each."""
    root = tmp_path_factory.mktemp("runs")
    base = dict(
        TINY_TRAIN,
        data=str(data),
        steps=4,
        eval_every=2,
        save_every=2,
        backbone_overrides=TINY_BACKBONE,
    )
    rops = run_train(TrainConfig(out=str(root / "rops"), stage="rops", **base), progress=False)
    iras = run_train(
        TrainConfig(out=str(root / "iras"), init_from=str(rops.checkpoint), **base), progress=False
    )
    return {"rops": rops.checkpoint, "iras": iras.checkpoint, "root": root, "base": base}


def test_stages_write_checkpoints_logs_and_plots(runs) -> None:
    for name in ("rops", "iras"):
        info = read_info(runs[name])
        assert info.kind == ("rops" if name == "rops" else "adllm") and info.step == 4
        run = runs[name].parent
        rows = [json.loads(x) for x in (run / "metrics.jsonl").read_text().splitlines()]
        assert [r["step"] for r in rows if "loss" in r] == [1, 2, 3, 4]
        assert all(np.isfinite(r["loss"]) for r in rows if "loss" in r)
        assert any("val_miou_i" in r for r in rows)
        assert (run / "plots" / "loss.png").stat().st_size > 1000
    iras_rows = [
        json.loads(x) for x in (runs["iras"].parent / "metrics.jsonl").read_text().splitlines()
    ]
    assert all("text" in r and "mask" in r for r in iras_rows if "loss" in r)


def test_iras_starts_from_the_rops_segmenter(runs, data, tmp_path) -> None:
    rops = load_file(str(runs["rops"] / "model.safetensors"))
    # a zero-step IRAS run holds exactly the ROPS backbone + decoder
    cfg = TrainConfig(
        out=str(tmp_path / "i0"), init_from=str(runs["rops"]), **{**runs["base"], "steps": 1}
    )
    model = _built(cfg)
    for k, v in rops.items():
        if k.startswith("segmenter."):
            assert torch.equal(model.state_dict()[k], v), k


def _built(cfg: TrainConfig):
    from affsim.model.train_setup import build_runtime

    return build_runtime(cfg, torch.device("cpu")).model


@pytest.mark.slow
def test_init_from_a_wrong_checkpoint_is_refused(runs, tmp_path) -> None:
    # a 3D-ADLLM of another configuration cannot warm-start this one
    other = {**runs["base"], "point_groups": 4}
    cfg = TrainConfig(out=str(tmp_path / "x"), init_from=str(runs["iras"]), **other)
    with pytest.raises(ValueError, match="3D-ADLLM of another configuration"):
        _built(cfg)
    with pytest.raises(ValueError, match="starts from a ROPS checkpoint"):
        TrainConfig(data="d", out="o")


@pytest.mark.slow
def test_resume_continues_exactly(runs, data, tmp_path) -> None:
    base = {**runs["base"], "init_from": str(runs["rops"])}  # the settings of runs["iras"]
    stopped = run_train(TrainConfig(out=str(tmp_path / "b"), **base), progress=False, stop_after=3)
    assert read_info(stopped.checkpoint).step == 3
    resumed = run_train(TrainConfig(out=str(tmp_path / "b"), **base), progress=False)
    a = load_file(str(runs["iras"] / "model.safetensors"))
    b = load_file(str(resumed.checkpoint / "model.safetensors"))
    assert a.keys() == b.keys()
    assert all(torch.equal(a[k], b[k]) for k in a), "a resumed run must match an uninterrupted one"
    with pytest.raises(ValueError, match="other settings"):
        run_train(TrainConfig(out=str(tmp_path / "b"), **{**base, "lr": 1e-2}), progress=False)


@pytest.mark.slow
def test_a_damaged_run_is_refused_a_moved_one_resumes(runs, tmp_path) -> None:
    import shutil

    base = {**runs["base"], "init_from": str(runs["rops"])}
    first = run_train(TrainConfig(out=str(tmp_path / "a"), **base), progress=False, stop_after=3)
    # A save cut off by a kill leaves a temporary sibling; the next run drops it.
    (tmp_path / "a" / ".checkpoint.k1ll3d").mkdir()
    # Moved: the folder's new place resumes (the recorded out differs) and
    # ends as the uninterrupted run does.
    shutil.move(tmp_path / "a", tmp_path / "moved")
    resumed = run_train(TrainConfig(out=str(tmp_path / "moved"), **base), progress=False)
    assert read_info(resumed.checkpoint).step == 4
    assert not (tmp_path / "moved" / ".checkpoint.k1ll3d").exists()
    a = load_file(str(runs["iras"] / "model.safetensors"))
    b = load_file(str(resumed.checkpoint / "model.safetensors"))
    assert all(torch.equal(a[k], b[k]) for k in a)
    # config.json lost: refuse rather than restart at step 0 over the weights.
    (resumed.checkpoint / "config.json").unlink()
    weights = (resumed.checkpoint / "model.safetensors").read_bytes()
    with pytest.raises(ValueError, match=r"no config\.json.*Restore config\.json"):
        run_train(TrainConfig(out=str(tmp_path / "moved"), **base), progress=False)
    assert (resumed.checkpoint / "model.safetensors").read_bytes() == weights
    # The whole checkpoint lost but the log kept: refuse too.
    shutil.rmtree(resumed.checkpoint)
    log = (tmp_path / "moved" / "metrics.jsonl").read_text()
    with pytest.raises(ValueError, match=r"records a run but .* is missing"):
        run_train(TrainConfig(out=str(tmp_path / "moved"), **base), progress=False)
    assert (tmp_path / "moved" / "metrics.jsonl").read_text() == log
    assert first.step == 3


@pytest.mark.parametrize("kind", ["openad", "closed_set"])
def test_baselines_train_and_predict(kind, data, tmp_path) -> None:
    cfg = TrainConfig(
        out=str(tmp_path / kind),
        model=kind,
        data=str(data),
        steps=3,
        batch_size=2,
        val_items=4,
        eval_every=0,
        save_every=3,
        backbone="dgcnn",
        backbone_overrides={"k": 8},
    )
    result = run_train(cfg, progress=False)
    pred = AffordancePredictor.from_checkpoint(result.checkpoint)
    pts = np.random.default_rng(0).normal(size=(3, 128, 3)).astype(np.float32)
    s = pred.predict_batch(pts, ["Where do I hold this mug?"] * 3)
    assert s.shape == (3, 128) and s.dtype == np.float32 and (s >= 0).all() and (s <= 1).all()


def test_predictor_normalises_and_batches(runs) -> None:
    pred = AffordancePredictor.from_checkpoint(runs["iras"], batch_size=2)
    rng = np.random.default_rng(0)
    pts = rng.normal(size=(3, 128, 3)).astype(np.float32)
    qs = [
        "Where do I hold this mug?",
        "Which part of the knife cuts?",
        "Where is the grasp region?",
    ]
    batch = pred.predict_batch(pts, qs)
    single = np.stack([pred.predict(p, q) for p, q in zip(pts, qs, strict=True)])
    assert np.allclose(batch, single, atol=1e-5)
    moved = pred.predict_batch(pts * 3.0 + 10.0, qs)  # another frame: the model normalises itself
    assert np.allclose(batch, moved, atol=1e-4)
    ans = pred.answer(pts[0], qs[0], max_new_tokens=4)
    assert ans.scores.shape == (128,) and isinstance(ans.text, str)
    with pytest.raises(ValueError, match="instructions"):
        pred.predict_batch(pts, qs[:2])


def test_release_checkpoint_in_fp16_loads(runs, tmp_path) -> None:
    from affsim.model.checkpoint import save_checkpoint

    model, info = load_checkpoint(runs["iras"])
    out = save_checkpoint(
        tmp_path / "release",
        model,
        kind=info.kind,
        model_config=info.model_config,
        train_config=info.train_config,
        step=info.step,
        dtype=torch.float16,
    )
    assert not (out / "train_state.pt").exists()
    assert all(
        v.dtype == torch.float16
        for v in load_file(str(out / "model.safetensors")).values()
        if v.is_floating_point()
    )
    half, _ = load_checkpoint(out)
    pts = np.random.default_rng(1).normal(size=(1, 128, 3)).astype(np.float32)
    from affsim.model.predictor import AffordancePredictor as P

    a = P(_runtime(model, info), info).predict_batch(pts, ["Where do I hold this mug?"])
    b = P(_runtime(half, info), info).predict_batch(pts, ["Where do I hold this mug?"])
    assert np.abs(a - b).max() < 0.05


def _runtime(model, info):
    from affsim.model.runtime import ModelRuntime

    return ModelRuntime(info.kind, model)


def test_missing_checkpoint_is_a_clear_error(tmp_path) -> None:
    with pytest.raises(FileNotFoundError, match="no checkpoint"):
        AffordancePredictor.from_checkpoint(tmp_path / "nothing")


def test_config_validation() -> None:
    with pytest.raises(ValueError, match="stage"):
        TrainConfig(data="d", out="o", stage="pretrain")
    with pytest.raises(ValueError, match="mask_loss"):
        TrainConfig(data="d", out="o", model="openad", mask_loss="focal")
    cfg = TrainConfig(data="d", out="o", model="openad")
    assert replace(cfg, model="closed_set").kind == "closed_set"


def test_predictor_runs_at_the_training_resolution(runs) -> None:
    from affsim.model.checkpoint import load_checkpoint as load
    from affsim.model.runtime import ModelRuntime

    model, info = load(runs["iras"])
    full = AffordancePredictor(ModelRuntime(info.kind, model), info, model_points=0)
    reduced = AffordancePredictor(ModelRuntime(info.kind, model), info, model_points=64)
    pts = np.random.default_rng(2).normal(size=(2, 128, 3)).astype(np.float32)
    qs = ["Where do I hold this mug?"] * 2
    s = reduced.predict_batch(pts, qs)
    assert s.shape == (2, 128)
    # every point carries the score of one of at most 64 sampled points
    assert all(len(np.unique(row)) <= 64 for row in s)
    assert not np.allclose(s, full.predict_batch(pts, qs))


def test_release_copy_loads_like_the_original(runs, tmp_path) -> None:
    from affsim.model.checkpoint import release_checkpoint

    out = release_checkpoint(runs["rops"], tmp_path / "rel")
    assert sorted(p.name for p in out.iterdir()) == ["config.json", "model.safetensors"]
    a, _ = load_checkpoint(runs["rops"])
    b, info = load_checkpoint(out)
    assert info.kind == "rops"
    for k, v in a.state_dict().items():
        assert torch.allclose(v.float(), b.state_dict()[k].float(), atol=1e-2, rtol=1e-2), k


@pytest.mark.slow
def test_cli_trains_an_ablation_and_evaluates_it(data, tmp_path) -> None:
    import json as _json

    from affsim.cli import main

    out = tmp_path / "ablation"
    args = [
        "train",
        "--data",
        str(data),
        "--out",
        str(out),
        "--llm",
        "tiny",
        "--no-rops",
        "--no-unbalanced",
        "--mask-loss",
        "dice",
        "--steps",
        "2",
        "--batch-size",
        "2",
        "--views",
        "full",
        "--point-groups",
        "8",
        "--point-group-size",
        "16",
        "--point-encoder-dim",
        "32",
        "--point-encoder-depth",
        "1",
        "--val-items",
        "2",
        "--backbone-overrides",
        _json.dumps(TINY_BACKBONE),
        "--categories",
        "Mug",
    ]
    assert main(args) == 0
    info = read_info(out / "checkpoint")
    tc = info.train_config
    assert (tc["no_rops"], tc["unbalanced"], tc["mask_loss"], tc["categories"]) == (
        True,
        False,
        "dice",
        ["Mug"],
    )
    report = tmp_path / "eval.json"
    assert (
        main(
            [
                "eval-seg",
                "--checkpoint",
                str(out / "checkpoint"),
                "--data",
                str(data),
                "--split",
                "test",
                "--max-items",
                "3",
                "-o",
                str(report),
            ]
        )
        == 0
    )
    doc = _json.loads(report.read_text())
    assert len(doc["records"]) == 3


def test_a_trained_adllm_has_every_part_of_the_default_architecture(runs) -> None:
    from affsim.model.adllm import AdllmConfig

    model, info = load_checkpoint(runs["iras"])
    cfg = AdllmConfig.from_dict(info.model_config)
    defaults = AdllmConfig()
    for name in ("affordance_head", "label_route", "aff_norm", "point_token_norm"):
        assert getattr(cfg, name) == getattr(defaults, name), name
    for name in ("logit_bias", "dense_head", "direct"):
        assert getattr(cfg.segmenter, name) == getattr(defaults.segmenter, name), name
    assert isinstance(model.aff_norm, torch.nn.BatchNorm1d)
    assert isinstance(model.point_norm, torch.nn.LayerNorm)


def test_iras_logs_the_affordance_head_and_question_sensitivity(runs) -> None:
    rows = [json.loads(x) for x in (runs["iras"].parent / "metrics.jsonl").read_text().splitlines()]
    assert all("affordance" in r for r in rows if "loss" in r)
    val = [r for r in rows if "val_miou_i" in r]
    assert val and all(0.0 <= r["val_overlap"] <= 1.0 for r in val)
    assert all(0.0 <= r["val_overlap_gt"] < 1.0 for r in val)
    assert all("val_swapped_miou_i" in r for r in val)


def test_rops_starts_its_logits_at_the_region_prior(data, tmp_path) -> None:
    from affsim.model.train_setup import build_runtime, region_share, set_prior

    cfg = TrainConfig(out=str(tmp_path / "r"), stage="rops", data=str(data), **_tiny())
    runtime = build_runtime(cfg, torch.device("cpu"))
    from affsim.dataset.reader import RopsDataset

    share = region_share(RopsDataset(data, "train", views=("full",)))
    assert 0.0 < share < 0.5
    set_prior(runtime, share)
    assert torch.isclose(runtime.model.segmenter.decoder.logit_bias.sigmoid(), torch.tensor(share))


def _tiny() -> dict:
    return dict(TINY_TRAIN, steps=2, backbone_overrides=TINY_BACKBONE)


@pytest.mark.slow
def test_frozen_backbone_and_learning_rate_groups(runs, data, tmp_path) -> None:
    base = {**_tiny(), "init_from": str(runs["rops"]), "data": str(data)}
    cfg = TrainConfig(
        out=str(tmp_path / "f"),
        freeze_backbone=True,
        llm_lr_scale=3.0,
        backbone_lr_scale=0.5,
        **base,
    )
    result = run_train(cfg, progress=False)
    rops = load_file(str(runs["rops"] / "model.safetensors"))
    after = load_file(str(result.checkpoint / "model.safetensors"))
    backbone = [k for k in rops if k.startswith("segmenter.backbone.")]
    # weights and BatchNorm statistics of the frozen backbone are the ROPS ones
    assert backbone and all(torch.equal(rops[k], after[k]) for k in backbone)
    assert any(not torch.equal(rops[k], after[k]) for k in rops if ".decoder." in k)

    from affsim.model.train_setup import build_runtime, param_groups

    groups = {
        g["name"]: g["lr"]
        for g in param_groups(
            build_runtime(replace(cfg, freeze_backbone=False), torch.device("cpu")), cfg
        )
    }
    assert groups == {"llm": 3 * cfg.lr, "backbone": 0.5 * cfg.lr, "rest": cfg.lr}


def test_configs_from_older_checkpoints_keep_their_architecture() -> None:
    from affsim.model.adllm import AdllmConfig

    old = AdllmConfig().to_dict()
    for key in (
        "system_prompt",
        "affordance_head",
        "label_route",
        "aff_norm",
        "point_token_norm",
    ):
        old.pop(key)
    for key in ("logit_bias", "dense_head", "direct"):
        old["segmenter"].pop(key)
    cfg = AdllmConfig.from_dict(old)
    assert cfg.system_prompt is None and not (cfg.affordance_head or cfg.label_route)
    assert not (cfg.aff_norm or cfg.point_token_norm)
    assert not (cfg.segmenter.logit_bias or cfg.segmenter.dense_head or cfg.segmenter.direct)
    assert AdllmConfig.from_dict(AdllmConfig().to_dict()) == AdllmConfig()


def test_prompts_per_cloud_share_one_cloud_and_match_the_flat_loss(data, tmp_path) -> None:
    from affsim.dataset.reader import RopsDataset
    from affsim.model.augment import AugmentConfig
    from affsim.model.runtime import LossWeights
    from affsim.model.train_batches import training_batch
    from affsim.model.train_setup import build_runtime

    cfg = TrainConfig(
        out=str(tmp_path / "g"), stage="rops", data=str(data), prompts_per_cloud=3, **_tiny()
    )
    train = RopsDataset(data, "train", views=("full",), rng_seed=0)
    groups = train.cloud_groups()
    assert sum(len(g) for g in groups) == len(train) and max(len(g) for g in groups) > 1
    _, batch = training_batch(cfg, train, groups, 0, AugmentConfig())
    assert batch.cloud is not None and len(batch) > cfg.batch_size
    first = batch.first_of_clouds()
    assert len(first) == cfg.batch_size
    for i, c in enumerate(batch.cloud.tolist()):
        assert torch.equal(batch.points[i], batch.points[first[c]])
    # the same items, each with its own copy of the cloud, give the same loss
    runtime = build_runtime(cfg, torch.device("cpu"))
    runtime.model.eval()
    w = LossWeights(dense=1.0)
    with torch.no_grad():
        grouped = runtime.losses(batch, None, w)[1]
        flat = runtime.losses(replace(batch, cloud=None), None, w)[1]
    assert grouped["mask"] == pytest.approx(flat["mask"], rel=1e-5)


def test_rops_trains_with_several_parts_per_cloud(data, tmp_path) -> None:
    cfg = TrainConfig(
        out=str(tmp_path / "p"), stage="rops", data=str(data), prompts_per_cloud=4, **_tiny()
    )
    result = run_train(cfg, progress=False)
    rows = [
        json.loads(x) for x in (result.checkpoint.parent / "metrics.jsonl").read_text().splitlines()
    ]
    assert all(np.isfinite(r["mask"]) and np.isfinite(r["dense"]) for r in rows if "loss" in r)


@pytest.mark.slow
def test_the_papers_configuration_trains_on_the_tiny_model(tmp_path) -> None:
    """The whole LLM with LoRA on every layer, 2048 points and the paper's mask
    path alone (no label route, no affordance head) stay selectable."""
    from affsim.dataset.build import BuildConfig, build

    data = tmp_path / "ds2048"
    build(
        BuildConfig(
            out=str(data),
            shapes_per_category=3,
            categories=("Mug",),
            views=("full",),
            n_points=2048,
            split_fractions=(0.34, 0.33, 0.33),
        ),
        progress=False,
    )
    base = dict(_tiny(), data=str(data), points=2048, llm_layers=0)
    rops = run_train(TrainConfig(out=str(tmp_path / "r"), stage="rops", **base), progress=False)
    cfg = TrainConfig(
        out=str(tmp_path / "i"),
        init_from=str(rops.checkpoint),
        label_route=False,
        affordance_weight=0.0,
        **base,
    )
    result = run_train(cfg, progress=False)
    model, info = load_checkpoint(result.checkpoint)
    assert info.model_config["llm"]["num_layers"] is None
    assert not info.model_config["label_route"] and not info.model_config["affordance_head"]
    layers = model.bundle._hf.model.layers
    assert len(layers) == 2  # every layer of the tiny Llama
    for layer in layers:
        for proj in ("q_proj", "k_proj", "v_proj", "o_proj"):
            assert hasattr(getattr(layer.self_attn, proj), "lora_A"), proj
    out = model.eval()(torch.rand(1, 2048, 3) * 2 - 1, ["Where do I hold this mug?"])
    assert out.mask_logits.shape == (1, 2048) and out.affordance_logits is None
