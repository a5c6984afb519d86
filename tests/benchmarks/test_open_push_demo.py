"""make demo's articulated part: the door before and after an oracle pull, and the Open/Push line."""

from __future__ import annotations

import json

import pytest
from PIL import Image

from affsim.benchmarks import demo


def test_config_checks_the_articulated_counts() -> None:
    with pytest.raises(ValueError, match="articulated_episodes must be a positive integer"):
        demo.DemoConfig(articulated_episodes=0)
    with pytest.raises(ValueError, match="door_tries"):
        demo.DemoConfig(door_tries=0)


def test_line_names_each_env_and_policy() -> None:
    rates = {
        "affsim/Open-v0": {
            "oracle": {"successes": 3, "episodes": 4},
            "random": {"successes": 0, "episodes": 4},
        },
        "affsim/Push-v0": {"oracle": {"successes": 4, "episodes": 4}},
    }
    assert demo.articulated_line(rates) == "Open-v0 oracle 3/4 vs random 0/4; Push-v0 oracle 4/4"


def test_door_pictures_and_rates(tmp_path) -> None:
    cfg = demo.DemoConfig(out=str(tmp_path), articulated_episodes=1, door_tries=1)
    door = demo.door_pictures(cfg, tmp_path)
    assert door["seed"] == demo.DOOR_SEED and isinstance(door["success"], bool)
    assert door["before"] == tmp_path / "door_before.png"
    before, after = Image.open(door["before"]), Image.open(door["after"])
    assert before.size == after.size == (640, 480)  # the envs' render size
    assert door["required_motion"] > 0 and door["stop"]
    rates = demo.articulated_rates(cfg, tmp_path / "articulated")
    assert list(rates) == list(demo.ARTICULATED_ENV_IDS)
    for env_id, rows in rates.items():
        assert list(rows) == ["oracle", "random"]
        assert all(r["episodes"] == 1 for r in rows.values())
        name = env_id.split("/")[-1]
        report = json.loads((tmp_path / "articulated" / f"{name}_oracle.json").read_text())
        assert report["env"] == env_id and "stop" in report["records"][0]
