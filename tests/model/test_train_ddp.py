"""affsim train under torchrun: each rank's share of a step's batch, and 2 processes against 1.

The end-to-end runs are ROPS with the tiny Point Transformer (BatchNorm
everywhere, shared across ranks by affsim.model.dist_norm; no dropout), two
parts per cloud and extra dense clouds: a configuration that is exact up to
rounding (affsim.model.train_dist says which are not).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest
import torch
import torch.distributed as tdist
from safetensors.torch import load_file

from affsim.model.augment import AugmentConfig
from affsim.model.checkpoint import load_train_state
from affsim.model.dist_norm import GlobalBatchNorm1d, share_batch_norm
from affsim.model.runtime import LossWeights
from affsim.model.train import run_train
from affsim.model.train_batches import dense_batch, training_batch, training_datasets
from affsim.model.train_config import TrainConfig
from affsim.model.train_dist import check_shares, shard_batch, shard_clouds, start
from affsim.model.train_setup import build_runtime
from tests.model.helpers import TINY_BACKBONE, TINY_TRAIN

ROOT = Path(__file__).resolve().parents[2]
TERMS = ("loss", "mask", "dense", "dense_extra", "grad_norm")


@pytest.fixture(scope="module")
def base(tiny_dataset: Path) -> dict:
    return dict(
        TINY_TRAIN,
        data=str(tiny_dataset),
        stage="rops",
        steps=4,
        batch_size=4,
        prompts_per_cloud=2,
        dense_clouds=2,
        eval_every=2,
        save_every=2,
        backbone_overrides=TINY_BACKBONE,
    )


def _cfg(base: dict, out: Path, **kw) -> TrainConfig:
    return TrainConfig(out=str(out), **{**base, **kw})


# ------------------------------------------------------------------ in process


@pytest.mark.parametrize("ppc", [1, 2])
def test_the_shares_of_a_batch_make_the_batch(base, tmp_path, ppc) -> None:
    cfg = _cfg(base, tmp_path, prompts_per_cloud=ppc)
    train, _ = training_datasets(cfg)
    groups = train.cloud_groups() if ppc > 1 else None
    _, batch = training_batch(cfg, train, groups, 3, AugmentConfig())
    for world in (1, 2, 4):
        shares = [shard_batch(batch, r, world) for r in range(world)]
        assert torch.equal(torch.cat([s.points for s in shares]), batch.points)
        assert torch.equal(torch.cat([s.labels for s in shares]), batch.labels)
        assert [t for s in shares for t in s.texts] == batch.texts
        if ppc == 1:
            assert all(s.cloud is None and len(s) == cfg.batch_size // world for s in shares)
        else:
            # whole clouds, re-indexed from 0 in each share
            per = cfg.batch_size // world
            assert all(int(s.cloud.max()) + 1 == per and int(s.cloud.min()) == 0 for s in shares)
            offset = torch.cat([s.cloud + r * per for r, s in enumerate(shares)])
            assert torch.equal(offset, batch.cloud)
    points, labels = dense_batch(cfg, train, groups, 3, AugmentConfig())
    halves = [shard_clouds(points, labels, r, 2) for r in range(2)]
    assert torch.equal(torch.cat([h[0] for h in halves]), points)
    assert torch.equal(torch.cat([h[1] for h in halves]), labels)


def test_a_batch_that_cannot_be_shared_is_refused(base, tmp_path, monkeypatch) -> None:
    with pytest.raises(
        ValueError, match=r"batch_size 3 cannot be split among 2 processes.*--batch-size"
    ):
        check_shares(_cfg(base, tmp_path, batch_size=3), 2)
    with pytest.raises(ValueError, match=r"dense_clouds 3 .* 2 processes.*--dense-clouds"):
        check_shares(_cfg(base, tmp_path, dense_clouds=3), 2)
    check_shares(_cfg(base, tmp_path, batch_size=6, dense_clouds=0), 3)
    # start() refuses before it joins a process group
    monkeypatch.setenv("WORLD_SIZE", "2")
    with pytest.raises(ValueError, match="batch_size 3 cannot be split"):
        start(_cfg(base, tmp_path, batch_size=3))
    monkeypatch.delenv("WORLD_SIZE")
    assert not start(_cfg(base, tmp_path, batch_size=3)).active
    assert not tdist.is_initialized()


def test_term_counts_weigh_shares_into_the_batch_loss(base, tmp_path) -> None:
    # Eval mode: BatchNorm on running statistics, so items do not interact and
    # the shares' terms, weighed by their counts, must give the batch's loss.
    cfg = _cfg(base, tmp_path)
    runtime = build_runtime(cfg, torch.device("cpu"))
    runtime.model.eval()
    train, _ = training_datasets(cfg)
    groups = train.cloud_groups()
    _, batch = training_batch(cfg, train, groups, 1, AugmentConfig())
    points, labels = dense_batch(cfg, train, groups, 1, AugmentConfig())
    w = LossWeights(dense=1.0)
    with torch.no_grad():
        total, _ = runtime.losses(batch, None, w)
        extra = runtime.dense_loss(points, labels)
        for world in (2, 4):
            terms = [
                runtime.loss_terms(shard_batch(batch, r, world), None, w, split=True)
                for r in range(world)
            ]
            assert _weighed(terms) == pytest.approx(float(total), rel=1e-5)
            dense = [
                runtime.dense_loss_terms(*shard_clouds(points, labels, r, 2)) for r in range(2)
            ]
            assert _weighed(dense) == pytest.approx(float(extra), rel=1e-5)


def _weighed(per_rank: list[list]) -> float:
    """The global loss of per-rank LossTerm lists, as DistStep weighs them."""
    out = 0.0
    for i in range(len(per_rank[0])):
        n = sum(float(ts[i].count) for ts in per_rank)
        out += sum(float(ts[i].value) * float(ts[i].count) / max(n, 1.0) for ts in per_rank)
    return out


@pytest.fixture
def one_rank_group():
    """A process group of this process alone: GlobalBatchNorm1d's collectives are then identities."""
    tdist.init_process_group("gloo", store=tdist.HashStore(), rank=0, world_size=1)
    try:
        yield
    finally:
        tdist.destroy_process_group()


@pytest.mark.parametrize("shape", [(64, 5), (6, 5, 7)])
def test_global_batch_norm_is_batch_norm(one_rank_group, shape) -> None:
    torch.manual_seed(0)
    ref = torch.nn.BatchNorm1d(5)
    with torch.no_grad():
        ref.weight.uniform_(0.5, 2.0)
        ref.bias.uniform_(-1.0, 1.0)
    ours = torch.nn.Sequential(torch.nn.BatchNorm1d(5))
    ours[0].load_state_dict(ref.state_dict())
    assert share_batch_norm(ours) == 1 and isinstance(ours[0], GlobalBatchNorm1d)
    assert list(ours.state_dict()) == [f"0.{k}" for k in ref.state_dict()]
    x = torch.randn(*shape) * 3 + 1
    up = torch.randn(*shape)
    grads = []
    for m in (ref, ours):
        xi = x.clone().requires_grad_(True)
        for _ in range(2):  # running statistics move twice
            y = m(xi)
        (y * up).sum().backward()
        grads.append((y.detach(), xi.grad, m.state_dict()))
    (y0, g0, s0), (y1, g1, s1) = grads
    assert torch.allclose(y0, y1, atol=1e-5) and torch.allclose(g0, g1, atol=1e-5)
    assert torch.allclose(ref.weight.grad, ours[0].weight.grad, atol=1e-4)
    assert torch.allclose(ref.bias.grad, ours[0].bias.grad, atol=1e-4)
    for k in s0:
        assert torch.allclose(s0[k].double(), s1[f"0.{k}"].double(), atol=1e-5), k
    ours.eval()
    assert torch.allclose(ours(x), ref.eval()(x), atol=1e-5)
    with pytest.raises(ValueError, match="BatchNorm2d"):
        share_batch_norm(torch.nn.Sequential(torch.nn.BatchNorm2d(3)))


# ------------------------------------------------------------- torchrun runs


def _torchrun(args: list[str]) -> None:
    cmd = [sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc-per-node", "2"]
    env = {**os.environ, "OMP_NUM_THREADS": "1", "HF_HUB_OFFLINE": "1"}
    proc = subprocess.run(
        cmd + args, cwd=ROOT, env=env, capture_output=True, text=True, timeout=600
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]


def _cli_args(cfg: TrainConfig) -> list[str]:
    flags = (
        "data out stage steps batch_size prompts_per_cloud dense_clouds eval_every save_every "
        "log_every warmup_steps val_items llm point_groups point_group_size point_encoder_dim "
        "point_encoder_depth"
    ).split()
    args = []
    for name in flags:
        args += [f"--{name.replace('_', '-')}", str(getattr(cfg, name))]
    overrides = json.dumps(cfg.backbone_overrides)
    return [*args, "--views", ",".join(cfg.views), "--backbone-overrides", overrides]


@pytest.fixture(scope="module")
def runs(base: dict, tmp_path_factory) -> dict[str, Path]:
    """One process; two through ``torchrun -m affsim.cli train``; two stopped at
    step 2 and resumed with two; the same stopped run resumed with one."""
    root = tmp_path_factory.mktemp("ddp")
    one = run_train(_cfg(base, root / "one"), progress=False).checkpoint.parent
    two = _cfg(base, root / "two")
    _torchrun(["-m", "affsim.cli", "train", *_cli_args(two)])
    cut = json.dumps(_cfg(base, root / "cut").to_dict())
    _torchrun(["-m", "tests.model.ddp_driver", cut, "2"])
    shutil.copytree(root / "cut", root / "cut1")
    _torchrun(["-m", "tests.model.ddp_driver", cut])
    run_train(_cfg(base, root / "cut1"), progress=False)
    return {"one": one, "two": root / "two", "cut": root / "cut", "cut1": root / "cut1"}


def _rows(run: Path) -> list[dict]:
    rows = [json.loads(x) for x in (run / "metrics.jsonl").read_text().splitlines()]
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]


def _weights(run: Path) -> dict[str, torch.Tensor]:
    return load_file(str(run / "checkpoint" / "model.safetensors"))


def _assert_same_curve(a: list[dict], b: list[dict]) -> None:
    assert [r["step"] for r in a] == [r["step"] for r in b]
    for x, y in zip(a, b, strict=True):
        shown = set(x) - {"world_size"}
        assert shown == set(y) - {"world_size"}, (x, y)
        for k in shown:
            # grad_norm: the norm sums every gradient, the noise-level ones too
            rel = 1e-4 if k == "grad_norm" else 1e-5
            assert y[k] == pytest.approx(x[k], rel=rel, abs=1e-6), (x["step"], k, x[k], y[k])


def _assert_same_checkpoint(a: Path, b: Path) -> None:
    """The checkpoints of two runs agree up to what rounding explains.

    Rounding-level gradient differences are all there is to see in Adam's first
    moment.  The weights agree to 1e-5 except a few: the Point Transformer has
    biases just before a BatchNorm (its shift makes their exact gradient 0),
    and on a gradient of rounding noise Adam steps by ~lr either way.
    """
    wa, wb = _weights(a), _weights(b)
    assert wa.keys() == wb.keys()
    d = torch.cat([(wa[k].double() - wb[k].double()).abs().flatten() for k in wa])
    assert float((d > 1e-5).double().mean()) < 1e-3, int((d > 1e-5).sum())
    ma, mb = (load_train_state(r / "checkpoint")["optimizer"]["state"] for r in (a, b))
    assert ma.keys() == mb.keys()
    scale = max(float(s["exp_avg"].abs().max()) for s in ma.values())
    worst = max(float((ma[i]["exp_avg"] - mb[i]["exp_avg"]).abs().max()) for i in ma)
    assert worst <= 1e-3 * scale, (worst, scale)


@pytest.mark.slow
@pytest.mark.subprocess
def test_two_processes_give_the_curve_of_one(runs) -> None:
    one, two = _rows(runs["one"]), _rows(runs["two"])
    train_rows = [r for r in two if "loss" in r]
    assert [r["step"] for r in train_rows] == [1, 2, 3, 4]
    assert all(r["world_size"] == 2 for r in train_rows)
    assert all("world_size" not in r for r in one)
    assert all(k in train_rows[0] for k in TERMS)
    _assert_same_curve(one, two)
    _assert_same_checkpoint(runs["one"], runs["two"])
    configs = [
        json.loads((runs[k] / "checkpoint" / "config.json").read_text())["train_config"]
        for k in ("one", "two")
    ]
    assert {k for k in configs[0] if configs[0][k] != configs[1][k]} == {"out"}


@pytest.mark.slow
@pytest.mark.subprocess
def test_two_processes_resume_exactly(runs) -> None:
    # the CLI's uninterrupted run and the driver's stopped and resumed one
    assert _rows(runs["cut"]) == _rows(runs["two"])
    a, b = _weights(runs["two"]), _weights(runs["cut"])
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


@pytest.mark.slow
@pytest.mark.subprocess
def test_a_two_process_run_resumes_in_one(runs) -> None:
    rows = _rows(runs["cut1"])
    assert [r.get("world_size") for r in rows if "loss" in r] == [2, 2, None, None]
    _assert_same_curve(_rows(runs["one"]), rows)
    _assert_same_checkpoint(runs["one"], runs["cut1"])


def test_one_process_is_unchanged_by_the_world_size_seam(base, tmp_path, monkeypatch) -> None:
    # WORLD_SIZE=1 (torchrun --nproc-per-node 1) is the one-process run, bit for bit
    cfg = replace(_cfg(base, tmp_path / "a"), steps=1, eval_every=0, save_every=1)
    run_train(cfg, progress=False)
    monkeypatch.setenv("WORLD_SIZE", "1")
    run_train(replace(cfg, out=str(tmp_path / "b")), progress=False)
    assert _rows(tmp_path / "a") == _rows(tmp_path / "b")
    a, b = _weights(tmp_path / "a"), _weights(tmp_path / "b")
    assert all(torch.equal(a[k], b[k]) for k in a)
