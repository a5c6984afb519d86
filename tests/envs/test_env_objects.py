"""Envs on your own objects (issue 15 item 5): objects= a library, paths or instances."""

from __future__ import annotations

import json
import warnings

import gymnasium as gym
import numpy as np
import pytest

from affsim import envs  # noqa: F401  (registers the ids)
from affsim.envs.config import EnvConfig
from affsim.envs.objects import load_objects, object_split
from affsim.envs.policies import OraclePolicy
from affsim.importers import load_labeled_mesh
from affsim.importers.example_mesh import write_kettle
from affsim.library import write_object
from affsim.objects import make_object

SMALL = {"n_points": 512, "n_cameras": 1}
ALL_ENVS = ("affsim/Touch-v0", "affsim/Grasp-v0", "affsim/GraspControl-v0")
KETTLE_MASS = 0.8


@pytest.fixture(scope="module")
def kettle_lib(tmp_path_factory, session_cache_dir):
    root = tmp_path_factory.mktemp("kettle")
    mesh, labels = write_kettle(root / "src")
    # the session's cache: the kettle's CoACD pieces once, out of the user's ~/.cache
    with warnings.catch_warnings(), pytest.MonkeyPatch.context() as mp:
        warnings.simplefilter("ignore")
        mp.setenv("AFFSIM_CACHE_DIR", str(session_cache_dir))
        obj = load_labeled_mesh(mesh, labels, category="Kettle", units="m", mass=KETTLE_MASS)
    lib = root / "lib"
    write_object(lib, obj, "kettle")
    return lib


def _obs_equal(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(
        np.array_equal(a[k], b[k]) if isinstance(a[k], np.ndarray) else a[k] == b[k] for k in a
    )


@pytest.mark.parametrize("env_id", ALL_ENVS)
def test_every_env_draws_the_library_object_with_the_same_seeding(env_id, kettle_lib) -> None:
    env = gym.make(env_id, objects=str(kettle_lib), split="all", **SMALL)
    obs, info = env.reset(seed=3)
    assert info["category"] == "Kettle" and info["object_id"] == "kettle"
    assert info["affordance"] in ("grasp", "contain", "wrap_grasp", "pour")
    assert "kettle" in obs["instruction"]
    assert info["gt_mask"].any() and not info["gt_mask"].all()
    again, info2 = env.reset(seed=3)
    assert _obs_equal(obs, again) and info["question"] == info2["question"]
    assert np.array_equal(info["gt_mask"], info2["gt_mask"])
    env.action_space.seed(0)
    _, _, _, _, step = env.step(env.action_space.sample())
    assert step["object_id"] == "kettle"
    env.close()


def test_grasp_asks_grasp_type_regions_touch_asks_them_all(kettle_lib) -> None:
    grasp = gym.make("affsim/Grasp-v0", objects=str(kettle_lib), split="all", **SMALL)
    touch = gym.make("affsim/Touch-v0", objects=str(kettle_lib), split="all", **SMALL)
    asked_g = {grasp.reset(seed=s)[1]["affordance"] for s in range(12)}
    asked_t = {touch.reset(seed=s)[1]["affordance"] for s in range(16)}
    assert asked_g == {"grasp", "wrap_grasp"}
    assert asked_t == {"grasp", "contain", "wrap_grasp", "pour"}
    _, info = touch.reset(seed=0, options={"affordance": "pour", "object_index": 0})
    assert info["affordance"] == "pour" and info["region_parts"] == ("spout",)
    with pytest.raises(ValueError, match="reset option 'affordance' must name one of"):
        grasp.reset(seed=0, options={"affordance": "pour"})


def test_splits_are_by_object_id_and_deterministic(tmp_path, kettle_lib) -> None:
    ids = [f"kettle-{i}" for i in range(40)]
    splits = [object_split(i) for i in ids]
    assert splits == [object_split(i) for i in ids]  # from the id alone
    assert set(splits) == {"train", "val", "test"}
    obj = load_objects([str(kettle_lib)])[0][1]
    lib = tmp_path / "many"
    for oid in ids[:12]:
        write_object(lib, obj, oid)
    for split in ("train", "val", "test"):
        want = {i for i in ids[:12] if object_split(i) == split}
        if not want:
            with pytest.raises(ValueError, match=r"none of the 12 objects.*split='all'"):
                gym.make("affsim/Touch-v0", objects=str(lib), split=split, **SMALL)
            continue
        env = gym.make("affsim/Touch-v0", objects=str(lib), split=split, **SMALL)
        seen = {env.reset(seed=s)[1]["object_id"] for s in range(30)}
        assert seen <= want and len(seen) >= min(2, len(want))
    # object_split("kettle") is train: the one-object library has no test split
    assert object_split("kettle") == "train"
    with pytest.raises(ValueError, match=r"kettle: train.*split='all'"):
        gym.make("affsim/Grasp-v0", objects=str(kettle_lib), split="test", **SMALL)


def test_objects_as_paths_and_instances(kettle_lib) -> None:
    # JSON kwargs: a path or a list of paths (a library or an object folder).
    cfg = EnvConfig(task="grasp", objects=[str(kettle_lib), str(kettle_lib / "kettle")])
    kwargs = cfg.to_kwargs()
    assert json.loads(json.dumps(kwargs))["objects"] == [
        str(kettle_lib),
        str(kettle_lib / "kettle"),
    ]
    with pytest.raises(ValueError, match="ids \\['kettle'\\] appear twice"):
        gym.make("affsim/Grasp-v0", **kwargs)
    # Python only: instances, mixed categories; a mug keeps the Mug table's pairs.
    kettle = load_objects([str(kettle_lib)])[0][1]
    env = gym.make("affsim/Grasp-v0", objects=[kettle, make_object("Mug", 5)], split="all", **SMALL)
    cats = {env.reset(seed=s)[1]["category"] for s in range(10)}
    assert cats == {"Kettle", "Mug"}
    _, info = env.reset(seed=0, options={"category": "Mug"})
    assert info["object_id"] == "Mug-1" and info["object_seed"] == 5
    with pytest.raises(TypeError, match="objects must be a library folder"):
        gym.make("affsim/Grasp-v0", objects=[3])
    with pytest.raises(ValueError, match="'all' needs objects="):
        gym.make("affsim/Grasp-v0", split="all")


def test_procedural_episodes_report_their_object_id() -> None:
    env = gym.make("affsim/Grasp-v0", categories=["Mug"], **SMALL)
    _, info = env.reset(seed=0)
    assert info["object_id"] == f"Mug/{info['object_seed']}"


@pytest.mark.slow
def test_oracle_grasps_the_kettle_by_its_handle(kettle_lib) -> None:
    # Bar (issue 15): >= 9/10 in Grasp-v0 with pinned seeds 0..9 (measured 10/10, and
    # 20/20 over seeds 0..19); about 8 s.
    env = gym.make("affsim/Grasp-v0", objects=str(kettle_lib), split="all", affordances=["grasp"])
    wins, parts = 0, set()
    for seed in range(10):
        obs, info = env.reset(seed=seed)
        _, reward, _, _, step = env.step(OraclePolicy(env, seed=seed)(obs, info))
        wins += int(reward)
        parts.update(step["parts"])
    assert env.unwrapped.scene.model.body("object").mass[0] == pytest.approx(KETTLE_MASS)
    assert wins >= 9, wins
    assert parts == {"handle"}


def test_eval_policy_runs_on_a_library_through_the_cli(tmp_path, kettle_lib) -> None:
    from affsim.cli import main

    out = tmp_path / "eval.json"
    kwargs = {"objects": str(kettle_lib), "affordances": ["grasp"], **SMALL}
    rc = main(
        ["eval-policy", "--env", "affsim/Grasp-v0", "--episodes", "2", "--split", "all",
         "--env-kwargs", json.dumps(kwargs), "-o", str(out)]
    )  # fmt: skip
    assert rc == 0
    summary = json.loads(out.read_text())
    assert set(summary["per_category"]) == {"Kettle"}


@pytest.mark.slow
def test_task_suite_plays_on_a_library(tmp_path, kettle_lib) -> None:
    from affsim.benchmarks import tasks

    cfg = tasks.TasksConfig(
        episodes=2,
        instruction_split="closed",  # a new category has templates, not paraphrases
        out=str(tmp_path / "tasks"),
        env_kwargs=(("n_points", 1024), ("n_cameras", 1)),
        results=False,
        checkpoints=str(tmp_path / "no-checkpoints"),  # references only
        objects=str(kettle_lib),
        split="all",
    )
    doc = tasks.run(cfg)
    assert doc["objects"] == str(kettle_lib) and doc["split"] == "all"
    assert list(doc["envs"]) == list(tasks.RIGID_ENV_IDS)  # a library's objects have no joints
    for env_id in tasks.RIGID_ENV_IDS:
        rows = doc["envs"][env_id]
        # the prior has no training shapes of a Kettle: no row, rather than a wrong one
        assert list(rows) == ["Random", "Oracle", "Whole object"]
        assert all(set(r["per_category"]) == {"Kettle"} for r in rows.values())
    md = tasks.to_markdown(doc)
    assert f"Objects of the library `{kettle_lib}`" in md and "Category prior" not in md
