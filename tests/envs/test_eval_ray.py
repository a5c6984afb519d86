"""eval-policy --backend ray: the local backend's records, whatever the chunking
or the worker count, after a worker's death, and across a resume."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from affsim.envs import eval_ray
from affsim.envs.evaluate import EvalConfig, run

pytest.importorskip("ray")  # the [ray] extra; scripts/setup.sh installs it

pytestmark = [pytest.mark.subprocess, pytest.mark.slow]

SMALL = {"categories": ["Mug", "Knife"], "n_points": 512, "n_cameras": 1}
ROOT = Path(__file__).resolve().parents[2]
HEIGHT = f"{ROOT / 'examples' / 'my_predictor.py'}:HeightPredictor"

# A predictor whose worker process dies once, the first time it is asked
# (a marker file says it already has): Ray must run that task again.
DYING = """
import os
from pathlib import Path
import numpy as np

class Dying:
    def __init__(self, marker):
        self.marker = Path(marker)
    def predict(self, points, instruction):
        if not self.marker.exists():
            self.marker.write_text("died")
            os._exit(1)
        return np.asarray(points, np.float32)[:, 2] * 0 + 1.0
    def predict_batch(self, points, instructions):
        return np.stack([self.predict(p, q) for p, q in zip(points, instructions)])
"""

# A predictor that writes its process id to a file each time one is built.
COUNTED = """
import os
import numpy as np

class Counted:
    def __init__(self, log):
        with open(log, "a") as fh:
            fh.write(f"{os.getpid()}\\n")
    def predict(self, points, instruction):
        return np.asarray(points, np.float32)[:, 2] * 0 + 1.0
    def predict_batch(self, points, instructions):
        return np.stack([self.predict(p, q) for p, q in zip(points, instructions)])
"""


def _cfg(tmp_path: Path, name: str, **kw) -> EvalConfig:
    base = {"env": "affsim/Touch-v1", "episodes": 5, "env_kwargs": SMALL, "progress": False}
    return EvalConfig(**{**base, **kw}, out=str(tmp_path / f"{name}.json"))


def test_ray_gives_the_local_records_for_the_oracle_and_a_model(tmp_path: Path) -> None:
    local = run(_cfg(tmp_path, "local"))
    ray_run = run(_cfg(tmp_path, "ray", backend="ray", workers=2))
    assert ray_run.records == local.records
    model = {"env": "affsim/Grasp-v1", "predictor": HEIGHT, "episodes": 4}
    local = run(_cfg(tmp_path, "local-model", **model))
    ray_run = run(_cfg(tmp_path, "ray-model", backend="ray", workers=2, **model))
    assert ray_run.records == local.records
    assert json.loads((tmp_path / "ray-model.json").read_text())["records"] == local.records


def test_chunking_resume_and_a_dead_worker_change_no_record(tmp_path: Path) -> None:
    import ray

    ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        whole = run(_cfg(tmp_path, "whole", backend="ray", workers=2))
        # a second evaluation in the same session gets its own env and policy in
        # the workers (the task suite's case), not the first one's
        rnd = run(_cfg(tmp_path, "rnd", backend="ray", workers=2, policy="random"))
        assert rnd.records == run(_cfg(tmp_path, "rnd-local", policy="random")).records
        assert rnd.records != whole.records
        # one episode per task
        bar, one = _Collect(), _cfg(tmp_path, "x", backend="ray", workers=2)
        eval_ray.ray_episodes(one, one.make_kwargs(), bar, 0, chunk=1)
        assert bar.records == whole.records
        # 3 episodes, then resumed to 5
        run(_cfg(tmp_path, "part", backend="ray", workers=2, episodes=3))
        resumed = run(_cfg(tmp_path, "part", backend="ray", workers=2, resume=True))
        assert resumed.summary["resumed_episodes"] == 3 and resumed.records == whole.records
        # a worker dies in its first task: Ray runs the task again, no record lost
        (tmp_path / "dying.py").write_text(DYING)
        spec = {"predictor": f"{tmp_path / 'dying.py'}:Dying"}
        (tmp_path / "done").write_text("")  # the local reference never dies
        local = run(
            _cfg(
                tmp_path, "dying-local", **spec, predictor_kwargs={"marker": str(tmp_path / "done")}
            )
        )
        marker = {"predictor_kwargs": {"marker": str(tmp_path / "died")}}
        died = run(_cfg(tmp_path, "dying-ray", backend="ray", workers=2, **spec, **marker))
        assert (tmp_path / "died").exists() and died.records == local.records
        # the model is built once per worker process, not once per episode or task
        (tmp_path / "counted.py").write_text(COUNTED)
        log = tmp_path / "built.txt"
        counted = _cfg(
            tmp_path,
            "counted",
            backend="ray",
            workers=2,
            episodes=6,
            predictor=f"{tmp_path / 'counted.py'}:Counted",
            predictor_kwargs={"log": str(log)},
        )
        eval_ray.ray_episodes(counted, counted.make_kwargs(), _Collect(), 0, chunk=1)
        pids = log.read_text().split()
        assert 1 <= len(pids) <= 2 and len(set(pids)) == len(pids), pids
    finally:
        ray.shutdown()


class _Collect:
    def __init__(self) -> None:
        self.records: list[dict] = []

    def add(self, new: list[dict]) -> None:
        self.records.extend(new)


def test_no_cluster_and_no_ray_are_clear_errors(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    with pytest.raises(RuntimeError, match="could not start or reach the Ray cluster at 'auto'"):
        run(_cfg(tmp_path, "auto", backend="ray", address="auto"))
    monkeypatch.setitem(sys.modules, "ray", None)
    with pytest.raises(RuntimeError, match=r"pip install -e '\.\[ray\]'"):
        run(_cfg(tmp_path, "none", backend="ray", overwrite=True))
    with pytest.raises(ValueError, match=r"--address 'auto' is for --backend ray"):
        EvalConfig(address="auto")
