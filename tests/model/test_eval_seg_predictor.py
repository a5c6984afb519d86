"""affsim eval-seg --predictor: a user's predictor file (or object) scored on a dataset split."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

from affsim.cli import main
from affsim.dataset.build import BuildConfig, build
from affsim.model.eval_config import EvalSegConfig
from affsim.model.evaluation import run_eval_seg

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def data(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("seg_ds")
    cfg = BuildConfig(
        out=str(out),
        shapes_per_category=1,
        categories=("Mug", "Knife"),
        views=("full",),
        n_points=256,
        split_fractions=(0.0, 0.0, 1.0),
    )
    build(cfg, progress=False)
    return out


@pytest.fixture
def scratch(tmp_path: Path, monkeypatch) -> Path:
    """A folder outside the repo with the example predictor as mypred.py, made the cwd."""
    assert ROOT not in tmp_path.parents
    example = (ROOT / "examples" / "my_predictor.py").read_text()
    (tmp_path / "mypred.py").write_text(example)
    monkeypatch.chdir(tmp_path)
    yield tmp_path
    sys.modules.pop("mypred", None)
    while str(tmp_path) in sys.path:
        sys.path.remove(str(tmp_path))


def test_eval_seg_takes_a_predictor_file(scratch: Path, data: Path, capsys) -> None:
    argv = ["eval-seg", "--predictor", "./mypred.py:HeightPredictor", "--data", str(data)]
    assert main([*argv, "--predictor-kwargs", '{"power": 1.0}']) == 0
    printed = capsys.readouterr().out
    out = scratch / "reports/eval-seg/mypred.HeightPredictor_test.json"
    assert (
        "| mypred.HeightPredictor |" in printed and f"wrote {out.relative_to(scratch)}" in printed
    )
    doc = json.loads(out.read_text())
    assert doc["predictor_spec"] == "./mypred.py:HeightPredictor" and "checkpoint" not in doc
    assert doc["predictor_kwargs"] == {"power": 1.0} and doc["n_samples"] == len(doc["records"]) > 0
    assert 0.0 <= doc["class_level"]["miou"] <= 1.0


def test_eval_seg_takes_a_predictor_object(scratch: Path, data: Path) -> None:
    sys.path.append(str(scratch))
    from mypred import HeightPredictor

    res = run_eval_seg(
        EvalSegConfig(predictor=HeightPredictor(), data=str(data), out=str(scratch / "o.json"))
    )
    assert res.settings["name"] == "HeightPredictor" and res.out.exists()
    assert np.isfinite(res.metrics.class_level.miou)


def test_eval_seg_wants_one_of_checkpoint_and_predictor(scratch: Path, data: Path, capsys) -> None:
    assert main(["eval-seg", "--data", str(data)]) == 2
    assert "exactly one of checkpoint" in capsys.readouterr().err
    both = ["eval-seg", "--data", str(data), "--checkpoint", "c", "--predictor", "mypred:X"]
    assert main(both) == 2
    assert main(["eval-seg", "--data", str(data), "--predictor", "mypred:Nope"]) == 2
    assert "has no 'Nope'" in capsys.readouterr().err
    with pytest.raises(ValueError, match="need a MODULE:FACTORY"):
        EvalSegConfig(predictor=object(), data="d", predictor_kwargs={"a": 1})
