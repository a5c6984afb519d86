"""The episode sampler the envs compose (affsim.envs.episodes): no env, same episodes."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from affsim.envs.config import EnvConfig
from affsim.envs.episodes import (
    EpisodeSampler,
    SceneCache,
    place_and_observe,
    region_points,
)
from affsim.envs.policies import OraclePolicy
from affsim.objects import make_object
from affsim.sim.scene import Scene, SceneConfig
from affsim.sim.sensors import PointCloudSensor

SMALL = {"n_points": 256, "n_cameras": 1, "min_region_points": 20}


def _sampler(task: str, **kwargs) -> EpisodeSampler:
    cfg = EnvConfig(task=task, **kwargs)
    cache = SceneCache(cfg.max_cached_scenes, SceneConfig())
    return EpisodeSampler(cfg, None, cache, PointCloudSensor(cfg.camera_config()))


def test_the_sampler_alone_draws_the_envs_episode() -> None:
    # gymnasium seeds np_random as default_rng(seed): the sampler given that
    # generator draws what reset(seed=) returns, without any env.
    sampler = _sampler("touch", **SMALL)
    env = gym.make("affsim/Touch-v1", **SMALL)
    for seed in (0, 5):
        obs, info = env.reset(seed=seed)
        ep = sampler.sample(np.random.default_rng(seed), {})
        assert ep.info() == {k: info[k] for k in ep.info()}
        np.testing.assert_array_equal(ep.obs["points"], obs["points"])
        assert ep.obs["instruction"] == obs["instruction"]
        np.testing.assert_array_equal(ep.reset_info()["gt_mask"], info["gt_mask"])
        assert ep.object_yaw == info["object_yaw"]
    env.close()
    sampler.close()


def test_the_sampler_honours_options_and_redraws_hidden_regions() -> None:
    sampler = _sampler("grasp", **SMALL)
    ep = sampler.sample(np.random.default_rng(1), {"category": "Knife", "object_index": 4})
    assert (ep.category, ep.affordance, ep.object_index) == ("Knife", "grasp", 4)
    assert ep.object_seed == sampler.config.object_seed(4)
    assert region_points(ep.cloud, ep.affordance) >= 20 or ep.redraws == 20
    assert ep.region_parts and all(len(p) for p in ep.region_parts)
    sampler.close()


def test_the_scene_cache_keeps_the_most_recent_scenes() -> None:
    cache = SceneCache(2, SceneConfig())
    made = []

    def make(seed: int):
        def build():
            made.append(seed)
            return make_object("Knife", seed)

        return build

    a = cache.get(("Knife", 0), make(0))
    assert cache.get(("Knife", 0), make(0)) is a
    cache.get(("Knife", 1), make(1))
    cache.get(("Knife", 0), make(0))  # 0 is now the most recent: 1 is dropped next
    cache.get(("Knife", 2), make(2))
    assert len(cache) == 2 and made == [0, 1, 2]
    assert cache.get(("Knife", 0), make(0)) is a
    cache.get(("Knife", 1), make(1))
    assert made == [0, 1, 2, 1]


def test_place_and_observe_places_in_range_and_observes() -> None:
    scene = Scene(make_object("Mug", 0))
    sensor = PointCloudSensor(EnvConfig(n_points=128, n_cameras=1).camera_config())
    position, yaw, cloud = place_and_observe(scene, np.random.default_rng(0), 0.05, sensor)
    assert position[2] == 0.0 and np.all(np.abs(position[:2]) <= 0.05)
    assert 0.0 <= yaw < 2 * np.pi and cloud.points.shape == (128, 3)
    np.testing.assert_allclose(scene.object_pose()[0][:2], position[:2], atol=1e-9)
    again = place_and_observe(scene, np.random.default_rng(0), 0.05, sensor)
    np.testing.assert_array_equal(again[2].points, cloud.points)
    sensor.close()


def test_the_region_sample_is_drawn_only_when_a_distance_needs_it() -> None:
    # A contact in the region needs no distance: the culled surface sample
    # (a third of a fresh Touch episode) is never drawn; a miss draws it, and
    # it is the same sample a fresh entry draws.
    env = gym.make("affsim/Touch-v1", categories=["Mug"], n_points=512, n_cameras=1)
    obs, info = env.reset(seed=0)
    ep = env.unwrapped._episode
    policy = OraclePolicy(env, seed=0)
    policy.seed_episode(0)
    _, _, _, _, step = env.step(policy(obs, info))
    assert step["success"] and step["distance_to_region"] == 0.0
    assert ep.entry._sample is None
    region = ep.region_world  # read now: drawn
    assert ep.entry._sample is not None and len(region) > 0
    fresh = type(ep.entry)(ep.entry.scene)
    np.testing.assert_array_equal(fresh.xyz, ep.entry.xyz)
    env.close()


def test_a_grasp_on_the_region_draws_no_region_sample() -> None:
    env = gym.make("affsim/Grasp-v1", categories=["Knife"], n_points=1024, n_cameras=1)
    obs, info = env.reset(seed=0)
    policy = OraclePolicy(env, seed=0)
    policy.seed_episode(0)
    _, _, _, _, step = env.step(policy(obs, info))
    assert step["terms"]["all_contacts_in_region"] and step["n_contacts"] > 0
    assert step["distance_to_region"] == 0.0
    assert env.unwrapped._episode.entry._sample is None
    env.close()
