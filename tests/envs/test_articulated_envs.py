"""affsim/Open-v0 and affsim/Push-v0 through gym.make: the reset state, the oracle opens, random does not.

The episode checks rebuild each episode's object from its info
(``make_object(category, object_seed)``), so that what the info says about
joints is checked against the object itself, not against the env's own code.
"""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from affsim import envs  # noqa: F401  (registers the ids)
from affsim.cli import main
from affsim.envs.articulated import AJAR, OPEN_TERMS, PUSH_TERMS
from affsim.envs.config import OPEN_PAIRS, PUSH_PAIRS
from affsim.envs.policies import OraclePolicy, RandomPolicy
from affsim.objects import make_object
from affsim.sim.scoring import OPEN_MOTION, PUSH_MOTION, required_motion

# A microwave's door shows plenty of points in a cheap cloud; the oracle needs
# its handle seen from three cameras.
INFO = {"n_points": 512, "n_cameras": 1}
ORACLE = {"n_points": 2048, "n_cameras": 3}
JOINT_KEYS = (
    "joint",
    "joint_kind",
    "joint_start",
    "joint_end",
    "joint_motion",
    "required_motion",
    "joint_values",
)


def _object(info: dict):
    return make_object(info["category"], info["object_seed"])


def _region_joint_names(obj, affordance: str) -> set[str]:
    carrying = {p.name for p in obj.parts if affordance in p.affordances}
    return {j.name for j in obj.joints if carrying & set(j.parts)}


@pytest.fixture(scope="module")
def open_env():
    env = gym.make("affsim/Open-v0", categories=sorted(OPEN_PAIRS), **INFO)
    yield env
    env.close()


@pytest.fixture(scope="module")
def push_env():
    env = gym.make("affsim/Push-v0", **INFO)
    yield env
    env.close()


# ------------------------------------------------------------------ reset state


@pytest.mark.parametrize("category", sorted(OPEN_PAIRS))
def test_open_starts_every_joint_shut_and_names_the_region_joints(open_env, category: str) -> None:
    _, info = open_env.reset(seed=11, options={"category": category})
    obj = _object(info)
    assert info["category"] == category and info["affordance"] in OPEN_PAIRS[category]
    # every simulated joint of the object, each at its rest (shut)
    assert set(info["joint_values"]) == {j.name for j in obj.joints}
    for j in obj.joints:
        assert info["joint_values"][j.name] == pytest.approx(j.rest, abs=1e-6)
    # the region's joints: those whose link carries the asked affordance, and they are not empty
    assert info["region_joints"] and set(info["region_joints"]) == _region_joint_names(
        obj, info["affordance"]
    )
    moving = {p for j in obj.joints if j.name in info["region_joints"] for p in j.parts}
    assert set(info["region_parts"]) <= moving  # the asked region lies on the joints that count


def test_push_starts_its_region_joint_ajar(push_env) -> None:
    values = []
    for seed in range(4):
        _, info = push_env.reset(seed=seed)
        obj = _object(info)
        assert info["category"] == "Door" and info["affordance"] == "push"
        (name,) = info["region_joints"]
        joint = next(j for j in obj.joints if j.name == name)
        lo, hi = joint.range
        q = info["joint_values"][name]
        # AJAR of the way through its range: far enough from both stops that a push on
        # either face can move it by Push-v0's bar
        assert lo + AJAR[0] * (hi - lo) - 1e-6 <= q <= lo + AJAR[1] * (hi - lo) + 1e-6
        need = required_motion(joint.kind, joint.range, PUSH_MOTION)
        assert q - lo > need and hi - q > need
        values.append(q)
    assert len(set(np.round(values, 6))) == len(values)  # drawn per episode, not one fixed angle


# ------------------------------------------------------------------ episodes


def _run(env, policy_cls, seed: int, options: dict | None = None):
    obs, info = env.reset(seed=seed, options=options)
    policy = policy_cls(env, seed=0)
    policy.seed_episode(seed)
    _, reward, terminated, truncated, step = env.step(policy(obs, info))
    return info, reward, terminated, truncated, step


def _check_step_info(reset: dict, reward, terminated, truncated, step: dict, terms, table) -> None:
    assert terminated and not truncated and reward == float(step["success"])
    assert tuple(step["terms"]) == terms and all(
        isinstance(v, bool) for v in step["terms"].values()
    )
    for key in JOINT_KEYS:
        assert key in step, key
    assert step["joint"] in reset["region_joints"]
    assert step["joint_start"] == pytest.approx(reset["joint_values"][step["joint"]], abs=1e-9)
    assert step["joint_end"] == step["joint_values"][step["joint"]]
    assert set(step["joint_values"]) == set(reset["joint_values"])
    obj = _object(reset)
    joint = next(j for j in obj.joints if j.name == step["joint"])
    assert step["joint_kind"] == joint.kind
    assert step["required_motion"] == pytest.approx(required_motion(joint.kind, joint.range, table))
    assert step["terms"]["moved_enough"] == (step["joint_motion"] >= step["required_motion"])


# Seeds whose oracle episode succeeds with a margin (the door swings well past 30 degrees).
OPEN_CASES = [("Microwave", 0), ("Microwave", 3), ("Dishwasher", 1)]


@pytest.mark.parametrize(("category", "seed"), OPEN_CASES)
def test_the_oracle_opens(category: str, seed: int) -> None:
    env = gym.make("affsim/Open-v0", **ORACLE)
    reset, reward, terminated, truncated, step = _run(
        env, OraclePolicy, seed, {"category": category}
    )
    _check_step_info(reset, reward, terminated, truncated, step, OPEN_TERMS, OPEN_MOTION)
    assert step["success"] and reward == 1.0, (step["stop"], step["part"], step["joint_motion"])
    assert step["blowup"] == "" and step["stop"] == "distance"
    assert step["joint_motion"] >= step["required_motion"] == pytest.approx(np.deg2rad(30.0))
    # it opened (Open-v0 counts the signed motion)
    assert step["joint_end"] - step["joint_start"] == pytest.approx(step["joint_motion"])
    assert step["part"] in reset["region_parts"] and step["distance_to_region"] == 0.0
    assert step["terms"]["held"] and not step["pushed"]
    env.close()


@pytest.mark.parametrize("seed", [0, 2, 5])
def test_the_oracle_pushes(push_env, seed: int) -> None:
    reset, reward, terminated, truncated, step = _run(push_env, OraclePolicy, seed)
    _check_step_info(reset, reward, terminated, truncated, step, PUSH_TERMS, PUSH_MOTION)
    assert step["success"], (step["stop"], step["part"], step["joint_motion"])
    assert step["blowup"] == "" and step["terms"]["start_clear"] and step["terms"]["hit_object"]
    assert step["joint_motion"] >= step["required_motion"] == pytest.approx(np.deg2rad(10.0))
    assert abs(step["joint_end"] - step["joint_start"]) == pytest.approx(step["joint_motion"])
    assert step["part"] in reset["region_parts"]


def test_random_actions_fail(open_env, push_env) -> None:
    for env, terms, table in (
        (open_env, OPEN_TERMS, OPEN_MOTION),
        (push_env, PUSH_TERMS, PUSH_MOTION),
    ):
        for seed in range(3):
            reset, reward, terminated, truncated, step = _run(env, RandomPolicy, seed, None)
            _check_step_info(reset, reward, terminated, truncated, step, terms, table)
            assert not step["success"] and reward == 0.0


# ------------------------------------------------------------------ bad input


@pytest.mark.parametrize(
    ("env_id", "categories", "match"),
    [
        (
            "affsim/Open-v0",
            ["Mug"],
            r"\['Mug'\] have no open task; valid: Dishwasher, Door, Microwave, Refrigerator, StorageFurniture",
        ),
        ("affsim/Push-v0", ["Microwave"], r"\['Microwave'\] have no push task; valid: Door"),
        ("affsim/Push-v0", ["Mug", "Knife"], "have no push task; valid: Door"),
    ],
)
def test_a_category_without_the_task_names_the_valid_ones(
    env_id: str, categories, match: str
) -> None:
    assert set(OPEN_PAIRS) == {
        "Dishwasher",
        "Door",
        "Microwave",
        "Refrigerator",
        "StorageFurniture",
    }
    assert set(PUSH_PAIRS) == {"Door"}
    with pytest.raises(ValueError, match=match):
        gym.make(env_id, categories=categories, **INFO)


def test_an_affordance_the_category_lacks_is_refused(open_env) -> None:
    with pytest.raises(ValueError, match="affordance"):
        open_env.reset(seed=0, options={"category": "Microwave", "affordance": "push"})


# ------------------------------------------------------------------ the CLI


def test_eval_policy_runs_open_v0(tmp_path: Path, capsys) -> None:
    out = tmp_path / "open.json"
    argv = ["eval-policy", "--env", "affsim/Open-v0", "--policy", "oracle", "--episodes", "2"]
    argv += [
        "--categories",
        "Microwave",
        "--env-kwargs",
        json.dumps(ORACLE),
        "-o",
        str(out),
        "--no-progress",
    ]
    assert main(argv) == 0
    assert "Microwave" in capsys.readouterr().out
    data = json.loads(out.read_text())
    assert data["env"] == "affsim/Open-v0" and data["episodes"] == 2
    records = data["records"]
    assert len(records) == 2 and out.with_suffix(".jsonl").exists()
    for r in records:
        assert isinstance(r["success"], bool) and tuple(r["terms"]) == OPEN_TERMS
        assert r["category"] == "Microwave" and r["joint_kind"] == "hinge" and r["stop"]
        assert r["success"] == (
            r["terms"]["moved_enough"] and r["terms"]["first_contact_in_region"]
        )
    assert data["successes"] == sum(r["success"] for r in records)
    assert sum(data["stops"].values()) == 2 and "hinge" in data["per_joint_kind"]


def test_open_v0_redraws_a_door_without_a_handle_and_refuses_one_pinned_by_index() -> None:
    # Microwave seeds 1 and 2 open by a push button: nothing to pull.
    assert make_object("Microwave", 1).params["variant"].startswith("button")
    env = gym.make("affsim/Open-v0", categories=["Microwave"], n_points=512, n_cameras=1).unwrapped
    for seed in range(4):
        _, info = env.reset(seed=seed)
        assert "handle" in make_object("Microwave", info["object_seed"]).part_names
    with pytest.raises(ValueError, match="no handle to pull"):
        env.reset(seed=0, options={"object_index": 1})
