"""The task suite on affsim/Open-v0 and affsim/Push-v0: which envs it runs, and a small run."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from affsim.benchmarks import tasks
from affsim.dataset.build import BuildConfig, build


def test_envs_are_named_short_or_long_and_checked() -> None:
    cfg = tasks.TasksConfig(envs=("Open-v0", "affsim/Push-v0", "Open-v0"))
    assert cfg.envs == ("affsim/Open-v0", "affsim/Push-v0")
    with pytest.raises(ValueError, match=r"not envs of the task suite.*affsim/Open-v0"):
        tasks.TasksConfig(envs=("Open-v1",))
    with pytest.raises(ValueError, match="list of env ids"):
        tasks.TasksConfig(envs="Open-v0")
    assert tasks.ENV_IDS[:2] == tasks.RIGID_ENV_IDS  # the old envs first, as reported before


def test_each_env_gets_its_own_categories_and_empty_ones_are_left_out() -> None:
    both = tasks.env_categories(tasks.TasksConfig(categories=("Mug", "Door")))
    assert both == {
        "affsim/Touch-v1": ["Door", "Mug"],
        "affsim/Grasp-v1": ["Mug"],
        "affsim/Open-v0": ["Door"],
        "affsim/Push-v0": ["Door"],
    }
    # no articulated category: the suite runs Touch-v1 and Grasp-v1 only, as it did
    rigid = tasks.env_categories(tasks.TasksConfig(categories=("Mug", "Knife")))
    assert list(rigid) == list(tasks.RIGID_ENV_IDS)
    assert tasks.env_categories(tasks.TasksConfig(categories=("Door",), envs=("Push-v0",))) == {
        "affsim/Push-v0": ["Door"]
    }
    with pytest.raises(ValueError, match="affsim/Open-v0: none of the categories"):
        tasks.env_categories(tasks.TasksConfig(categories=("Mug",), envs=("Open-v0",)))
    # a library's objects carry no joints: the rigid envs unless asked
    lib = tasks.TasksConfig(objects="lib", split="all", categories=("Kettle",))
    assert list(tasks.env_categories(lib)) == list(tasks.RIGID_ENV_IDS)


def test_the_cli_passes_envs_and_results_name_them(monkeypatch, tmp_path) -> None:
    seen: dict = {}

    def evaluate_rows(cfg, rows, categories, out):
        seen["categories"] = categories
        return {e: {} for e in categories}

    monkeypatch.setattr(tasks, "_evaluate_rows", evaluate_rows)
    monkeypatch.setattr(tasks, "resolve_prior_data", lambda cfg: Path("prior"))
    monkeypatch.setattr(
        tasks, "update_section", lambda key, title, command, md: seen.update(command=command)
    )
    tasks.main(["--episodes", "3", "--envs", "Open-v0,Push-v0", "--out", str(tmp_path)])
    assert list(seen["categories"]) == ["affsim/Open-v0", "affsim/Push-v0"]
    assert seen["command"].endswith("--envs Open-v0,Push-v0")
    doc = json.loads((tmp_path / "tasks.json").read_text())
    assert list(doc["envs"]) == ["affsim/Open-v0", "affsim/Push-v0"]
    seen.clear()
    tasks.main(["--episodes", "3", "--categories", "Mug", "--out", str(tmp_path)])
    assert list(seen["categories"]) == list(tasks.RIGID_ENV_IDS)
    assert "--envs" not in seen["command"]


@pytest.fixture(scope="module")
def door_data(tmp_path_factory):
    out = tmp_path_factory.mktemp("door_ds")
    build(
        BuildConfig(
            out=str(out),
            shapes_per_category=1,
            categories=("Door",),
            n_points=256,
            n_views=1,
            split_fractions=(1.0, 0.0, 0.0),
        ),
        progress=False,
    )
    return out


@pytest.mark.slow
def test_suite_runs_the_references_on_open_and_push(door_data, tmp_path) -> None:
    cfg = tasks.TasksConfig(
        episodes=1,
        out=str(tmp_path / "tasks"),
        env_kwargs=(("n_points", 1024), ("n_cameras", 1)),
        results=False,
        prior_data=str(door_data),
        categories=("Door",),
        checkpoints=str(tmp_path / "no-checkpoints"),  # no model rows: references only
        envs=("Open-v0", "Push-v0"),
    )
    doc = tasks.run(cfg)
    assert list(doc["envs"]) == ["affsim/Open-v0", "affsim/Push-v0"]
    for env_id, rows in doc["envs"].items():
        assert list(rows) == ["Random", "Oracle", "Whole object", "Category prior"]
        for r in rows.values():
            assert r["episodes"] == 1 and set(r["per_category"]) == {"Door"}
        record = json.loads(
            (tmp_path / "tasks" / f"{env_id.split('/')[-1]}_Oracle.json").read_text()
        )["records"][0]
        assert {"joint", "joint_motion", "required_motion", "stop"} <= set(record)
    md = tasks.to_markdown(doc)
    assert "**affsim/Open-v0**" in md and "**affsim/Push-v0**" in md and "| Door |" in md
