"""The -v1 ids: hidden-region episodes redrawn (as the oracle benchmark draws), GraspControl squeezes."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest

from affsim import envs  # noqa: F401  (registers the ids)
from affsim.envs.evaluate import evaluate_policy

HIDDEN = {  # a closed appliance asked "contain": the region is often inside
    "categories": ["Microwave", "Dishwasher"],
    "affordances": ["contain"],
    "n_points": 1024,
    "n_cameras": 1,
}
SEEDS = range(8)


def _draws(env_id: str, **kwargs) -> list[tuple[int, int]]:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # gymnasium: "v0 is out of date"
        env = gym.make(env_id, **{**HIDDEN, **kwargs})
    out = []
    for s in SEEDS:
        _, info = env.reset(seed=s)
        out.append((int(info["gt_mask"].sum()), info["redraws"]))
    env.close()
    return out


@pytest.mark.slow
def test_v1_redraws_hidden_regions_and_v0_keeps_them() -> None:
    v0, v1 = _draws("affsim/Touch-v0"), _draws("affsim/Touch-v1")
    assert all(r == 0 for _, r in v0) and any(n < 20 for n, _ in v0), "v0: the raw draws"
    assert all(n >= 20 for n, _ in v1), "v1: every asked region shows at least 20 points"
    assert any(r > 0 for _, r in v1)
    # a draw that showed the region is kept as it was
    assert all(a == b for a, b in zip(v0, v1, strict=True) if a[0] >= 20)
    # the same seeds give the same episodes, redraws included; the kwarg is the id's default
    assert _draws("affsim/Touch-v1") == v1
    assert _draws("affsim/Touch-v0", min_region_points=20) == v1
    assert all(r == 0 for _, r in _draws("affsim/Touch-v1", min_region_points=0))


@pytest.mark.slow
def test_the_evaluation_counts_redrawn_episodes(tmp_path) -> None:
    res = evaluate_policy(
        "affsim/Touch-v1",
        policy="random",
        episodes=6,
        env_kwargs=HIDDEN,
        out=str(tmp_path / "e.json"),
        progress=False,
    )
    s = res.summary
    assert s["redrawn"] == sum(r["redraws"] > 0 for r in res.records) > 0
    assert sum(s["redrawn_per_category"].values()) == s["redrawn"]


def test_min_region_points_is_checked() -> None:
    with pytest.raises(ValueError, match="min_region_points"):
        gym.make("affsim/Touch-v1", min_region_points=-1)


def _closed_finger_force(env_id: str) -> float:
    env = gym.make(env_id, categories=["Mug"], n_points=256, n_cameras=1)
    env.reset(seed=0)
    close = np.array([0.0, 0.0, 0.0, 0.0, -1.0], dtype=np.float32)
    for _ in range(3):  # the hand stays above the mug: the fingers close on nothing
        env.step(close)
    u = env.unwrapped
    scene = u._episode.entry.scene
    force = float(np.abs(scene.data.actuator_force[scene.actuators]).mean())
    env.close()
    return force


def test_graspcontrol_v1_closes_with_the_planners_squeeze() -> None:
    from affsim.sim.scene import SceneConfig

    dyn = SceneConfig().dynamics
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        v0 = _closed_finger_force("affsim/GraspControl-v0")
    v1 = _closed_finger_force("affsim/GraspControl-v1")
    # closed past zero, the position actuators press at their force limit, as grasp() does
    # (closed on nothing, each finger sinks 6.7 mm into its soft joint limit, which
    # takes 7% off the force: 37.3 N with the 10 cm hand, 38.9 N with 8 cm)
    assert v1 == pytest.approx(dyn.finger_force, rel=0.1)
    assert v0 < 0.25 * v1  # v0's closed target is the closed position: barely any force
