"""affsim.benchmarks.rl end to end at a tiny budget: a smoke test (no success rate is asserted)."""

from __future__ import annotations

import json
from dataclasses import replace

import pytest

pytest.importorskip("stable_baselines3", reason="stable-baselines3 is not installed")

from affsim.benchmarks.rl import RUNS, RLConfig, run, train

pytestmark = pytest.mark.slow  # PPO end to end: the full suite only

TINY = RLConfig(
    touch_steps=16,
    grasp_steps=256,
    evals=1,
    touch_eval_episodes=2,
    grasp_eval_episodes=1,
    objects_per_split=1,
    throughput_steps=30,
    runs=("touch", "grasp_gt"),
    progress=False,
)


@pytest.mark.subprocess
def test_rl_benchmark_runs_end_to_end(tmp_path) -> None:
    results = tmp_path / "RESULTS.md"
    cfg = replace(TINY, out=str(tmp_path / "rl"), results=str(results))
    result = run(cfg)
    assert (tmp_path / "rl" / "curves.png").stat().st_size > 1000
    data = json.loads((tmp_path / "rl" / "curves.json").read_text())
    assert set(data["runs"]) == {"touch", "grasp_gt"}
    grasp = result.curves["grasp_gt"]
    # Evaluated before and after training (learn rounds up to whole rollouts).
    assert grasp.steps[0] == 0 and grasp.steps[-1] >= 256 and len(grasp.steps) == 2
    assert all(0 <= s <= grasp.episodes for s in grasp.successes)
    assert data["throughput"]["one_process"] > 0 and data["throughput"]["async"] > 0
    text = results.read_text()
    assert "<!-- begin rl -->" in text and "python -m affsim.benchmarks.rl" in text


def test_training_is_deterministic_given_the_seed() -> None:
    cfg = replace(TINY, n_envs=1, grasp_steps=64)
    a, b = train(RUNS["grasp"], cfg), train(RUNS["grasp"], cfg)
    assert a.policy_digest == b.policy_digest
    assert (a.successes, a.returns, a.random_return) == (b.successes, b.returns, b.random_return)
