"""affsim eval-seg: evaluate_predictor plumbing, reference predictors, tables and the CLI."""

from __future__ import annotations

import argparse
import json
import sys
import types
from pathlib import Path

import numpy as np
import pytest

from affsim.cli import main
from affsim.dataset.build import BuildConfig, build
from affsim.dataset.reader import IrasDataset
from affsim.model.commands import add_eval_seg
from affsim.model.eval_config import EvalSegConfig, config_from_args
from affsim.model.eval_scoring import evaluate_predictor
from affsim.model.eval_tables import format_tables
from affsim.model.evaluation import run_eval_seg
from affsim.model.reference import RandomPredictor

PAPER_COLUMNS = ("mIoU^c", "Acc^c", "mAcc^c", "mIoU^i", "mAcc^i", "mPrec^i", "mRec^i", "mAP50^i")


@pytest.fixture(scope="module")
def data(tmp_path_factory) -> Path:
    # test shapes only, small clouds: 2 shapes x 2 categories x 3 views, ~40 items in ~2 s
    out = tmp_path_factory.mktemp("evalseg_ds")
    cfg = BuildConfig(
        out=str(out),
        shapes_per_category=2,
        categories=("Mug", "Knife"),
        views=("full", "partial"),
        n_points=512,
        n_views=2,
        split_fractions=(0.0, 0.0, 1.0),
    )
    build(cfg, progress=False)
    return out


@pytest.fixture(scope="module")
def dataset(data: Path) -> IrasDataset:
    return IrasDataset(data, "test", views=("full", "partial"))


class PerfectPredictor:
    """Knows every item's region, looked up by (points, question): 100% if the plumbing is right."""

    def __init__(self, dataset: IrasDataset) -> None:
        self.table: dict[tuple[bytes, str], np.ndarray] = {}
        for i in range(len(dataset)):
            it = dataset[i]
            key = (np.ascontiguousarray(it.points, np.float32).tobytes(), it.question)
            assert key not in self.table, "two items with the same cloud and question"
            self.table[key] = it.mask.astype(np.float32)

    def predict_batch(self, points: np.ndarray, instructions) -> np.ndarray:
        return np.stack(
            [self.table[(p.tobytes(), q)] for p, q in zip(points, instructions, strict=True)]
        )


def test_perfect_predictor_scores_100(dataset: IrasDataset) -> None:
    res = evaluate_predictor(PerfectPredictor(dataset), dataset, batch_size=5, progress=False)
    m = res.metrics
    assert m.n_samples == len(dataset) == len(res.records) > 30
    cl, inst = m.class_level, m.instance_level
    assert (cl.miou, cl.acc, cl.macc) == (1.0, 1.0, 1.0)
    assert (inst.miou, inst.macc, inst.mprec, inst.mrec, inst.map50) == (1.0,) * 5
    assert m.soft.ap == 1.0 and m.soft.auc == 1.0
    # aIoU's threshold 0 selects everything: each sample loses (1 - GT/N) / 20
    for aff, row in m.per_affordance.items():
        if row.n:
            sel = [r for r in res.records if r["affordance"] == aff]
            expected = np.mean([1 - (1 - r["gt_points"] / 512) / 20 for r in sel])
            assert row.aiou == pytest.approx(expected) and row.iou == 1.0
    assert 0.95 < m.soft.aiou < 1.0
    assert 0.0 < m.soft.sim < 1.0  # compared with the soft labels, which fall off outside
    assert set(m.per_category) == {"Mug", "Knife"}
    # records follow dataset order
    assert [r["shape_id"] for r in res.records] == [
        dataset[i].shape_id for i in range(len(dataset))
    ]
    assert [r["affordance"] for r in res.records] == [
        dataset[i].affordance for i in range(len(dataset))
    ]
    text = format_tables(res)
    for col in (*PAPER_COLUMNS, "AP", "AUC", "aIoU", "SIM", "MAE", "Per affordance"):
        assert col in text
    assert "| 100.00 | 100.00 | 100.00 |" in text
    assert "no samples" in text and "lay" in text  # absent classes are named, not averaged


def test_random_predictor_is_chance_level_and_deterministic(dataset: IrasDataset) -> None:
    a = evaluate_predictor(RandomPredictor(0), dataset, batch_size=8, progress=False)
    b = evaluate_predictor(RandomPredictor(0), dataset, batch_size=3, progress=False)
    assert a.as_dict()["records"] == b.as_dict()["records"]  # batch size changes nothing
    assert a.metrics.as_dict() == b.metrics.as_dict()
    m = a.metrics
    assert m.instance_level.miou < 0.5 and m.class_level.miou < 0.5
    assert abs(m.soft.auc - 0.5) < 0.05
    c = evaluate_predictor(RandomPredictor(1), dataset, progress=False)
    assert c.metrics.instance_level.miou != m.instance_level.miou
    assert a.settings["predictor"] == "RandomPredictor(seed=0)"


def test_max_items_and_bad_predictor_output(dataset: IrasDataset) -> None:
    res = evaluate_predictor(RandomPredictor(0), dataset, max_items=5, progress=False)
    assert res.metrics.n_samples == 5 and [r["index"] for r in res.records] == list(range(5))

    class TooHigh:
        def predict_batch(self, points, instructions):
            return np.full(points.shape[:2], 2.0, np.float32)

    class WrongShape:
        def predict_batch(self, points, instructions):
            return np.zeros(points.shape[0], np.float32)

    with pytest.raises(
        ValueError, match=r"TooHigh.predict_batch scores must be finite and in \[0, 1\]"
    ):
        evaluate_predictor(TooHigh(), dataset, max_items=2, progress=False)
    with pytest.raises(ValueError, match=r"WrongShape\.predict_batch returned shape"):
        evaluate_predictor(WrongShape(), dataset, max_items=2, progress=False)
    with pytest.raises(ValueError, match="batch_size must be a positive integer, got 0"):
        evaluate_predictor(RandomPredictor(0), dataset, batch_size=0, progress=False)


def test_random_predictor_contract() -> None:
    rng = np.random.default_rng(0)
    pts = rng.random((3, 100, 3)).astype(np.float32)
    p = RandomPredictor(7)
    s = p.predict_batch(pts, ["a", "b", "c"])
    assert s.shape == (3, 100) and s.dtype == np.float32 and 0 <= s.min() and s.max() < 1
    np.testing.assert_array_equal(s[1], p.predict(pts[1], "b"))  # same cloud, same scores
    assert not np.array_equal(p.predict(pts[1], "b"), p.predict(pts[1], "c"))
    assert not np.array_equal(s, RandomPredictor(8).predict_batch(pts, ["a", "b", "c"]))
    with pytest.raises(ValueError, match="seed must be a non-negative integer, got -1"):
        RandomPredictor(-1)
    with pytest.raises(ValueError, match="2 instructions for 3 clouds"):
        p.predict_batch(pts, ["a", "b"])


def test_config_validation_quotes_bad_values() -> None:
    ok = {"checkpoint": "runs/a/best.pt", "data": "ds"}
    # named by the run folder, not the generic file or folder name ("best", "checkpoint")
    assert EvalSegConfig(**ok).out_path == Path("reports/eval-seg/a_test.json")
    folder = {"checkpoint": "model/checkpoints/adllm", "data": "ds"}
    assert EvalSegConfig(**folder).out_path == Path("reports/eval-seg/adllm_test.json")
    run = {"checkpoint": "runs/r1/checkpoint", "data": "ds", "views": ("full", "partial")}
    assert EvalSegConfig(**run).name == "r1"
    assert EvalSegConfig(checkpoint="m/adllm.v2/model.safetensors", data="d").name == "adllm.v2"
    assert EvalSegConfig(**run).out_path == Path("reports/eval-seg/r1_test_full+partial.json")
    few = {**folder, "instruction_split": "open", "max_items": 5}
    assert EvalSegConfig(**few).out_path == Path("reports/eval-seg/adllm_test_open_first5.json")
    assert EvalSegConfig(**ok, views=["full", "partial"]).views == ("full", "partial")
    for bad, match in (
        ({"split": "dev"}, "'dev'"),
        ({"views": ("side",)}, "side"),
        ({"views": ()}, "views must be a non-empty"),
        ({"threshold": 1.2}, "1.2"),
        ({"batch_size": 0}, "got 0"),
        ({"max_items": -3}, "got -3"),
        ({"instruction_split": "secret"}, "'secret'"),
        ({"style": "poetry"}, "'poetry'"),
        ({"checkpoint": ""}, "checkpoint must be a non-empty string"),
    ):
        with pytest.raises(ValueError, match=match):
            EvalSegConfig(**{**ok, **bad})


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="affsim")
    add_eval_seg(parser.add_subparsers(dest="command"))
    return parser


def test_cli_parses_the_documented_flags() -> None:
    args = _parser().parse_args(
        "eval-seg --checkpoint c.pt --data ds --split val --views full,partial "
        "--instruction-split open --style template --threshold 0.3 --batch-size 4 "
        "--max-items 9 --device cpu -o r.json".split()
    )
    cfg = config_from_args(args)
    assert cfg == EvalSegConfig(
        checkpoint="c.pt",
        data="ds",
        split="val",
        views=("full", "partial"),
        instruction_split="open",
        style="template",
        threshold=0.3,
        batch_size=4,
        max_items=9,
        out="r.json",
        device="cpu",
    )
    defaults = config_from_args(
        _parser().parse_args(["eval-seg", "--checkpoint", "c", "--data", "d"])
    )
    assert defaults == EvalSegConfig(checkpoint="c", data="d")


def test_affsim_help_lists_the_command(capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["eval-seg", "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    for flag in (
        "--checkpoint",
        "--data",
        "--split",
        "--views",
        "--instruction-split",
        "--threshold",
        "--batch-size",
        "--max-items",
        "--out",
    ):
        assert flag in out


def test_missing_checkpoint_is_a_clear_error(capsys, data: Path, tmp_path: Path) -> None:
    missing = tmp_path / "nope.pt"
    assert main(["eval-seg", "--checkpoint", str(missing), "--data", str(data)]) == 2
    err = capsys.readouterr().err
    assert "affsim eval-seg: error" in err and str(missing) in err


@pytest.fixture
def fake_predictor_module(monkeypatch) -> list:
    """A stand-in model.predictor whose checkpoints load as RandomPredictor."""
    calls: list = []

    class AffordancePredictor:
        @staticmethod
        def from_checkpoint(path, *, device="cpu", batch_size=8):
            calls.append((path, device, batch_size))
            return RandomPredictor(0)

    module = types.ModuleType("affsim.model.predictor")
    module.AffordancePredictor = AffordancePredictor
    monkeypatch.setitem(sys.modules, "affsim.model.predictor", module)
    return calls


def test_run_writes_json_and_the_cli_prints_tables(
    fake_predictor_module: list, data: Path, tmp_path: Path, capsys
) -> None:
    ckpt = tmp_path / "tiny.pt"
    ckpt.write_bytes(b"")
    out = tmp_path / "eval.json"
    cfg = EvalSegConfig(checkpoint=str(ckpt), data=str(data), max_items=6, out=str(out))
    res = run_eval_seg(cfg)
    assert res.out == out and fake_predictor_module == [(str(ckpt), "cpu", 8)]
    doc = json.loads(out.read_text())
    assert doc["checkpoint"] == str(ckpt) and doc["split"] == "test" and doc["n_samples"] == 6
    assert len(doc["records"]) == 6 and "miou" in doc["class_level"]
    assert doc["per_affordance"]["lay"]["iou"] is None
    argv = ["eval-seg", "--checkpoint", str(ckpt), "--data", str(data), "--max-items", "4"]
    assert main([*argv, "--views", "full,partial", "-o", str(tmp_path / "cli.json")]) == 0
    printed = capsys.readouterr().out
    assert (
        "mIoU^c" in printed
        and "| tiny |" in printed
        and f"wrote {tmp_path / 'cli.json'}" in printed
    )
    assert main([*argv, "--split", "train"]) == 2  # no train shapes in this dataset
    assert "no IRAS items in split 'train'" in capsys.readouterr().err


def test_the_affsim_cli_finds_the_command() -> None:
    from importlib.metadata import entry_points

    eps = {ep.name: ep.value for ep in entry_points(group="affsim.commands")}
    assert eps.get("eval-seg") == "affsim.model.commands:add_eval_seg"


def test_commands_module_imports_only_argparse() -> None:
    import ast

    import affsim.model.commands

    tree = ast.parse(Path(affsim.model.commands.__file__).read_text())
    top = [n for n in tree.body if isinstance(n, (ast.Import, ast.ImportFrom))]
    names = {a.name for n in top for a in n.names} | {
        n.module for n in top if isinstance(n, ast.ImportFrom)
    }
    assert names <= {"argparse", "__future__", "annotations"}
