"""An articulated object keeps its joints through the object library, and plays Open-v0 from it."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

from affsim import envs  # noqa: F401  (registers the ids)
from affsim.envs.policies import OraclePolicy
from affsim.library import read_object, write_object
from affsim.objects import make_object
from affsim.sim.scene_model import SceneConfig, model_key, scene_object_inputs

ARTICULATED = SceneConfig(articulated=True)


def _same_joint(a, b) -> bool:
    return (
        (a.name, a.kind, a.parts, a.range, a.value, a.rest, a.damping, a.friction, a.counterbalanced)
        == (b.name, b.kind, b.parts, b.range, b.value, b.rest, b.damping, b.friction, b.counterbalanced)
        and np.array_equal(a.axis, b.axis)
        and np.array_equal(a.anchor, b.anchor)
    )


@pytest.mark.parametrize(("category", "seed"), [("StorageFurniture", 2), ("Dishwasher", 1), ("Microwave", 0)])
def test_joints_read_back_exactly_and_compile_to_the_same_articulated_model(tmp_path, category, seed) -> None:
    obj = make_object(category, seed)
    assert obj.joints
    back = read_object(write_object(tmp_path / "lib", obj, "thing"))
    assert len(back.joints) == len(obj.joints)
    assert all(_same_joint(a, b) for a, b in zip(obj.joints, back.joints, strict=True))
    assert model_key(scene_object_inputs(back, ARTICULATED), ARTICULATED) == model_key(
        scene_object_inputs(obj, ARTICULATED), ARTICULATED
    )


def test_a_manifest_without_joints_reads_as_a_static_object_and_a_bad_joint_is_named(tmp_path) -> None:
    folder = write_object(tmp_path / "lib", make_object("Microwave", 0), "oven")
    manifest = folder / "object.json"
    doc = json.loads(manifest.read_text())
    bad = {**doc, "joints": [{**doc["joints"][0], "range": [1.0, 1.0]}]}
    del doc["joints"]  # as written before joints were stored
    manifest.write_text(json.dumps(doc))
    assert read_object(folder).joints == ()
    manifest.write_text(json.dumps(bad))
    with pytest.raises(ValueError, match=r"object\.json has a bad joint .*lo < hi.*re-import"):
        read_object(folder)


def test_open_v0_plays_a_library_of_articulated_objects(tmp_path) -> None:
    lib = tmp_path / "lib"
    write_object(lib, make_object("Microwave", 0), "oven-0")  # a bar handle on its door
    write_object(lib, make_object("Mug", 0), "mug-0")  # nothing opens on it: never drawn
    env = gym.make("affsim/Open-v0", objects=str(lib), split="all", n_points=2048)
    policy = OraclePolicy(env, seed=0)
    obs, info = env.reset(seed=0)
    assert info["object_id"] == "oven-0" and info["region_joints"] == ("door",)
    policy.seed_episode(0)
    _, _, _, _, step = env.step(policy(obs, info))
    assert step["joint"] == "door" and step["joint_motion"] > 0.1, step["stop"]
