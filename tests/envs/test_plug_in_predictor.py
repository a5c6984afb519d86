"""Plugging in a model as a newcomer does: a predictor file in a folder outside the repo.

``affsim eval-policy --predictor ./mypred.py:Factory`` (the console script,
which has no current directory on ``sys.path``) and the three-line Python API.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from affsim.cli import main
from affsim.envs.evaluate import EvalConfig, evaluate_policy, load_predictor

ROOT = Path(__file__).resolve().parents[2]
SMALL = {"categories": ["Mug"], "n_points": 512, "n_cameras": 1}

# a user's whole model: the Predictor protocol of envs/predictor.py in 20 lines
MYPRED = '''
import numpy as np


class Factory:
    """The higher a point, the more it scores."""

    def __init__(self, power=2.0):
        self.power = power

    def predict(self, points, instruction):
        z = np.asarray(points, dtype=np.float32)[:, 2]
        h = (z - z.min()) / max(float(np.ptp(z)), 1e-6)
        return (h**self.power).astype(np.float32)

    def predict_batch(self, points, instructions):
        return np.stack([self.predict(p, q) for p, q in zip(points, instructions)])


NOT_A_PREDICTOR = 3
'''


@pytest.fixture
def scratch(tmp_path: Path, monkeypatch) -> Path:
    """A fresh folder outside the repo holding mypred.py, made the current directory."""
    assert ROOT not in tmp_path.parents
    (tmp_path / "mypred.py").write_text(MYPRED)
    monkeypatch.chdir(tmp_path)
    yield tmp_path
    sys.modules.pop("mypred", None)
    for entry in (str(tmp_path), str(tmp_path.resolve())):
        while entry in sys.path:
            sys.path.remove(entry)


def _affsim() -> list[str]:
    script = Path(sys.executable).with_name("affsim")
    assert script.exists(), f"the affsim console script is not installed beside {sys.executable}"
    return [str(script)]


@pytest.mark.subprocess
def test_one_command_from_a_scratch_folder(scratch: Path) -> None:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env.update(HF_HUB_OFFLINE="1", MUJOCO_GL="egl", OMP_NUM_THREADS="1")
    cmd = [
        *_affsim(),
        "eval-policy",
        "--predictor",
        "./mypred.py:Factory",
        "--episodes",
        "2",
        "--env",
        "affsim/Touch-v0",
        "--env-kwargs",
        json.dumps(SMALL),
        "-o",
        "out.json",
    ]
    done = subprocess.run(cmd, cwd=scratch, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "policy=predictor" in done.stdout and "Traceback" not in done.stderr
    assert "episodes/s" in done.stderr  # the progress bar
    data = json.loads((scratch / "out.json").read_text())
    assert data["policy"] == "predictor" and data["predictor"] == "./mypred.py:Factory"
    assert data["episodes"] == 2 and len(data["records"]) == 2
    lines = [json.loads(x) for x in (scratch / "out.jsonl").read_text().splitlines()]
    assert [r["episode"] for r in lines if "episode" in r] == [0, 1]


def test_three_lines_of_python(scratch: Path, monkeypatch) -> None:
    monkeypatch.syspath_prepend(str(scratch))  # as `python run.py` does for run.py's folder
    # the three lines
    from mypred import Factory

    from affsim.envs.evaluate import evaluate_policy as ev

    result = ev("affsim/Touch-v0", predictor=Factory(), episodes=2, env_kwargs=SMALL)
    assert result.summary["policy"] == "predictor" and result.summary["episodes"] == 2
    assert result.summary["predictor"] == "Factory" and result.out.exists()
    # named by what made it: env, predictor, split, seed
    assert result.out == Path("reports/eval/Touch-v0_predictor-Factory_test_seed0.json")
    assert ev is evaluate_policy


def test_module_spec_resolves_from_the_current_directory(scratch: Path) -> None:
    p = load_predictor("mypred:Factory", {"power": 1.0})
    assert type(p).__name__ == "Factory" and p.power == 1.0
    s = p.predict(np.array([[0, 0, 0], [0, 0, 1]], np.float32), "where?")
    assert s.tolist() == [0.0, 1.0]


def test_file_spec_absolute_and_relative(scratch: Path) -> None:
    a = load_predictor(f"{scratch / 'mypred.py'}:Factory")
    b = load_predictor("./mypred.py:Factory")
    assert type(a) is type(b)  # one module, loaded once


def test_predictor_implies_the_policy() -> None:
    class Obj:
        def predict(self, points, instruction):
            return np.zeros(len(points), np.float32)

        def predict_batch(self, points, instructions):
            return np.zeros(points.shape[:2], np.float32)

    assert EvalConfig(predictor="mypred:Factory").policy == "predictor"
    assert EvalConfig(predictor=Obj()).policy == "predictor"
    assert EvalConfig().policy == "oracle"
    with pytest.raises(ValueError, match="--policy oracle"):
        EvalConfig(policy="oracle", predictor="mypred:Factory")
    with pytest.raises(ValueError, match="need a MODULE:FACTORY"):
        EvalConfig(predictor=Obj(), predictor_kwargs={"a": 1})


def test_bad_specs_are_one_line_errors(scratch: Path, capsys) -> None:
    with pytest.raises(FileNotFoundError, match=r"nope\.py"):
        load_predictor("./nope.py:Factory")
    with pytest.raises(ValueError, match="current directory"):
        load_predictor("nopred:Factory")
    with pytest.raises(ValueError, match=r"has no 'Nope'; it defines: .*Factory"):
        load_predictor("mypred:Nope")
    with pytest.raises(ValueError, match="not a factory"):
        load_predictor("mypred:NOT_A_PREDICTOR")
    with pytest.raises(ValueError, match="MODULE:FACTORY"):
        load_predictor("mypred")
    args = ["eval-policy", "--predictor", "./nope.py:Factory", "--episodes", "1"]
    assert main([*args, "--env", "affsim/Touch-v0"]) == 2
    assert "nope.py" in capsys.readouterr().err


@pytest.mark.slow
@pytest.mark.subprocess
def test_a_users_model_py_does_not_replace_the_model_package(scratch: Path) -> None:
    # affsim's packages are affsim.envs and affsim.model, so a user's own
    # model.py / envs.py / benchmarks.py on the path shadows nothing of affsim
    for name in ("model", "envs", "benchmarks"):
        (scratch / f"{name}.py").write_text("raise ImportError('the user module was imported')\n")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env.update(HF_HUB_OFFLINE="1", MUJOCO_GL="egl", OMP_NUM_THREADS="1", PYTHONPATH=str(scratch))
    for args in (["--help"], ["eval-policy", "--help"], ["train", "--help"], ["eval-seg", "--help"]):
        done = subprocess.run(
            [*_affsim(), *args], cwd=scratch, env=env, capture_output=True, text=True, timeout=120
        )
        assert done.returncode == 0, done.stderr
        assert "Traceback" not in done.stderr and "user module" not in done.stderr
    probe = "import gymnasium as gym; gym.make('affsim/Touch-v0', n_points=256, n_cameras=1)"
    done = subprocess.run(
        [sys.executable, "-c", probe], cwd=scratch, env=env, capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    (scratch / "model.py").write_text(MYPRED)
    p = load_predictor("./model.py:Factory")
    assert type(p).__name__ == "Factory" and p.predict(np.eye(3), "q").shape == (3,)
