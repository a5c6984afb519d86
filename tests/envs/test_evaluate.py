"""affsim eval-policy: the rate, its Wilson interval, per-category rates, the JSON."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import gymnasium as gym
import pytest

from affsim.envs.commands import add_eval_policy
from affsim.envs.evaluate import EvalConfig, config_from_args, load_predictor, run
from affsim.envs.policies import RandomPolicy, episode_rng

SMALL = {"categories": ["Mug", "Knife"], "n_points": 512, "n_cameras": 1}


def test_run_writes_summary_and_records(tmp_path: Path) -> None:
    out = tmp_path / "eval.json"
    res = run(EvalConfig(env="affsim/Touch-v0", episodes=3, out=str(out), env_kwargs=SMALL))
    data = json.loads(out.read_text())
    assert data["episodes"] == 3 and len(data["records"]) == 3
    lo, hi = data["ci95"]
    assert 0.0 <= lo <= data["success_rate"] <= hi <= 1.0
    assert set(data["per_category"]) <= {"Mug", "Knife"}
    assert sum(v["episodes"] for v in data["per_category"].values()) == 3
    assert data["env_kwargs"]["split"] == "test"
    assert res.summary["successes"] == sum(r["success"] for r in res.records)


def test_cli_arguments(tmp_path: Path) -> None:
    parser = argparse.ArgumentParser(prog="affsim")
    add_eval_policy(parser.add_subparsers(dest="command"))
    out = tmp_path / "e.json"
    args = parser.parse_args(
        [
            "eval-policy",
            "--env",
            "affsim/Touch-v0",
            "--policy",
            "random",
            "--episodes",
            "2",
            "--categories",
            "Knife",
            "--env-kwargs",
            '{"n_points": 512, "n_cameras": 1}',
            "-o",
            str(out),
        ]
    )
    cfg = config_from_args(args)
    assert cfg.env_kwargs == {"n_points": 512, "n_cameras": 1, "categories": ["Knife"]}
    text = args.handler(args)
    assert "95% Wilson CI" in text and "Knife" in text and out.exists()


def test_bad_config() -> None:
    with pytest.raises(ValueError, match="predictor"):
        EvalConfig(policy="predictor")
    with pytest.raises(ValueError, match="episodes"):
        EvalConfig(episodes=0)


@pytest.mark.subprocess
@pytest.mark.slow
@pytest.mark.parametrize(
    ("env", "policy"),
    [("affsim/Touch-v1", "oracle"), ("affsim/Grasp-v1", "oracle"), ("affsim/Touch-v1", "random")],
)
def test_workers_run_the_same_episodes(tmp_path: Path, env: str, policy: str) -> None:
    # With 2 workers the workers plan (WorkerPlanner), in one process the main
    # process does: every episode's own generator makes them agree.
    base = {"env": env, "policy": policy, "episodes": 3, "env_kwargs": SMALL}
    one = run(EvalConfig(**base, workers=1, out=str(tmp_path / "1.json")))
    two = run(EvalConfig(**base, workers=2, out=str(tmp_path / "2.json")))
    assert one.records == two.records


def test_an_episodes_record_does_not_depend_on_the_episodes_before_it(tmp_path: Path) -> None:
    # episode 2 of a run is episode 0 of a run started at it (the same env and
    # policy seeds): its plan is drawn from its own generator
    base = {"env": "affsim/Grasp-v1", "policy": "random", "env_kwargs": SMALL}
    whole = run(EvalConfig(**base, episodes=3, out=str(tmp_path / "whole.json")))
    env = gym.make("affsim/Grasp-v1", **SMALL)
    obs, info = env.reset(seed=2)
    policy = RandomPolicy(env, seed=0)
    policy.rng = episode_rng(0, 2)
    _, _, _, _, step_info = env.step(policy(obs, info))
    assert whole.records[2]["success"] == bool(step_info["success"])
    assert whole.records[2]["terms"] == step_info["terms"]
    env.close()


def test_the_affsim_cli_finds_the_command() -> None:
    from importlib.metadata import entry_points

    eps = {ep.name: ep.value for ep in entry_points(group="affsim.commands")}
    assert eps.get("eval-policy") == "affsim.envs.commands:add_eval_policy"


def test_an_informed_predictor_factory_with_kwargs(tmp_path: Path) -> None:
    parser = argparse.ArgumentParser(prog="affsim")
    add_eval_policy(parser.add_subparsers(dest="command"))
    args = parser.parse_args(
        [
            "eval-policy",
            "--env",
            "affsim/Touch-v0",
            "--policy",
            "predictor",
            "--predictor",
            "tests.envs.helpers:top_of_category",
            "--predictor-kwargs",
            '{"fraction": 0.25}',
            "--episodes",
            "2",
            "--env-kwargs",
            json.dumps(SMALL),
            "-o",
            str(tmp_path / "informed.json"),
        ]
    )
    cfg = config_from_args(args)
    assert cfg.predictor_kwargs == {"fraction": 0.25}
    text = args.handler(args)
    assert "informed reference" in text
    data = json.loads((tmp_path / "informed.json").read_text())
    assert data["informed"] is True and data["predictor_kwargs"] == {"fraction": 0.25}
    assert data["episodes"] == 2
    plain = run(
        EvalConfig(
            env="affsim/Touch-v0", episodes=1, out=str(tmp_path / "o.json"), env_kwargs=SMALL
        )
    )
    assert plain.summary["informed"] is False


def test_bad_predictor_kwargs() -> None:
    with pytest.raises(ValueError, match="without --predictor"):
        EvalConfig(policy="oracle", predictor_kwargs={"data": "x"})
    parser = argparse.ArgumentParser(prog="affsim")
    add_eval_policy(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["eval-policy", "--predictor-kwargs", "[1]"])
    with pytest.raises(ValueError, match="JSON object"):
        config_from_args(args)
    with pytest.raises(ValueError, match="neither a Predictor nor an InformedPredictor"):
        load_predictor("builtins:object")


def test_outputs_are_named_by_what_made_them() -> None:
    touch = EvalConfig(env="affsim/Touch-v0", predictor="./mypred.py:Factory")
    assert touch.out_path == Path("reports/eval/Touch-v0_predictor-mypred.Factory_test_seed0.json")
    assert touch.records_path == touch.out_path.with_suffix(".jsonl")
    assert EvalConfig().out_path == Path("reports/eval/Grasp-v1_oracle_test_seed0.json")
    val = EvalConfig(policy="random", seed=7, split="val")
    assert val.out_path == Path("reports/eval/Grasp-v1_random_val_seed7.json")
    # questions other than the default are part of the name; the default's are not
    assert (
        EvalConfig(instruction_split="open").out_path.name == "Grasp-v1_oracle_test_seed0_open.json"
    )
    assert EvalConfig(split="train").out_path.name == "Grasp-v1_oracle_train_seed0.json"
    ref = EvalConfig(predictor="affsim.benchmarks.references:whole_object")
    assert ref.out_path.name == (
        "Grasp-v1_predictor-affsim.benchmarks.references.whole_object_test_seed0.json"
    )

    class Named:
        name = "my model/v2 (fp16)"

        def predict(self, points, instruction): ...

        def predict_batch(self, points, instructions): ...

    obj = EvalConfig(predictor=Named())
    assert obj.out_path.name == "Grasp-v1_predictor-my_model_v2_fp16_test_seed0.json"
    assert EvalConfig(out="x/y.json").out_path == Path("x/y.json")
