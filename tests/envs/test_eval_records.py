"""eval-policy streams each finished episode to a JSONL and resumes a stopped run exactly."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from affsim.envs.episode_log import EpisodeLog, read_log
from affsim.envs.evaluate import EvalConfig, run

SMALL = {"categories": ["Mug", "Knife"], "n_points": 512, "n_cameras": 1}


class Height:
    """A deterministic predictor (the planner's generator still draws per episode)."""

    def __init__(self, stop_at: int | None = None) -> None:
        self.calls, self.stop_at = 0, stop_at

    def predict(self, points: np.ndarray, instruction: str) -> np.ndarray:
        self.calls += 1
        if self.calls == self.stop_at:
            raise KeyboardInterrupt  # the user's Ctrl-C, in the middle of an episode
        z = points[:, 2]
        return ((z - z.min()) / max(float(np.ptp(z)), 1e-6)).astype(np.float32)

    def predict_batch(self, points: np.ndarray, instructions) -> np.ndarray:
        return np.stack([self.predict(p, q) for p, q in zip(points, instructions, strict=True)])

    def __repr__(self) -> str:
        return "Height()"


def _cfg(out: Path, episodes: int, **kw) -> EvalConfig:
    return EvalConfig(
        env="affsim/Touch-v0",
        episodes=episodes,
        out=str(out),
        env_kwargs=SMALL,
        progress=False,
        **kw,
    )


def _jsonl_records(path: Path) -> list[dict]:
    return [r for r in map(json.loads, path.read_text().splitlines()) if "episode" in r]


def test_a_stopped_run_resumes_to_the_uninterrupted_records(tmp_path: Path) -> None:
    whole = run(_cfg(tmp_path / "whole.json", 3, predictor=Height()))
    assert _jsonl_records(tmp_path / "whole.jsonl") == whole.records  # streamed as they finished

    # stopped by Ctrl-C in episode 2: episodes 0 and 1 are on disk, no summary
    out = tmp_path / "stopped.json"
    with pytest.raises(KeyboardInterrupt):
        run(_cfg(out, 3, predictor=Height(stop_at=3)))
    assert not out.exists()
    assert [r["episode"] for r in _jsonl_records(out.with_suffix(".jsonl"))] == [0, 1]
    resumed = run(_cfg(out, 3, predictor=Height(), resume=True))
    assert resumed.summary["resumed_episodes"] == 2
    assert resumed.records == whole.records
    assert (
        json.loads(out.read_text())["records"]
        == json.loads((tmp_path / "whole.json").read_text())["records"]
    )

    # a run of 2 episodes continued to 3 (the policy's generator is restored too)
    short = tmp_path / "short.json"
    run(_cfg(short, 2, predictor=Height()))
    longer = run(_cfg(short, 3, predictor=Height(), resume=True))
    assert longer.records == whole.records

    # a torn last line (killed mid-write) is dropped; nothing is left to run
    with open(short.with_suffix(".jsonl"), "a") as f:
        f.write('{"episode": 3, "seed"')
    again = run(_cfg(short, 3, predictor=Height(), resume=True))
    assert again.records == whole.records and again.summary["resumed_episodes"] == 3
    assert len(_jsonl_records(short.with_suffix(".jsonl"))) == 3


def test_resume_restores_the_policys_generator(tmp_path: Path) -> None:
    # the random policy draws every action: without its generator's state the
    # resumed episode 2 would repeat episode 0's draws
    whole = run(_cfg(tmp_path / "whole.json", 3, policy="random"))
    run(_cfg(tmp_path / "part.json", 2, policy="random"))
    resumed = run(_cfg(tmp_path / "part.json", 3, policy="random", resume=True))
    assert resumed.records == whole.records


def test_resume_refuses_another_configuration(tmp_path: Path) -> None:
    path = tmp_path / "r.jsonl"
    log, kept, state = EpisodeLog.open(path, {"env": "affsim/Touch-v0", "seed": 0}, resume=True)
    log.write([{"episode": 0, "success": True}], 1, {"s": 1})
    log.close()
    assert (kept, state) == ([], None)
    header, records, state, _ = read_log(path)
    assert header["seed"] == 0
    assert records == [{"episode": 0, "success": True}] and state == {"s": 1}
    with pytest.raises(ValueError, match="seed: 0 there, 1 now"):
        EpisodeLog.open(path, {"env": "affsim/Touch-v0", "seed": 1}, resume=True)
    # without --resume a new run starts afresh
    log, kept, _ = EpisodeLog.open(path, {"env": "affsim/Touch-v0", "seed": 1}, resume=False)
    log.close()
    assert kept == [] and read_log(path)[1] == []
    (tmp_path / "x.jsonl").write_text('{"something": "else"}\n')
    with pytest.raises(ValueError, match="not an affsim eval-policy records log"):
        EpisodeLog.open(tmp_path / "x.jsonl", {}, resume=True)


@pytest.mark.subprocess
def test_a_model_scored_here_and_planned_in_workers_gives_the_same_records(tmp_path: Path) -> None:
    one = run(_cfg(tmp_path / "one.json", 3, predictor=Height()))
    two = run(_cfg(tmp_path / "two.json", 3, predictor=Height(), workers=2))
    assert two.records == one.records
