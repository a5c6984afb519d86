"""benchmarks.episode_floor: an episode, its counted steps and its floor's parts."""

from __future__ import annotations

import mujoco
import pytest

from affsim.benchmarks.episode_floor import FloorConfig, _StepCounter, measure, report


@pytest.mark.slow
def test_a_touch_episode_and_its_floor() -> None:
    cfg = FloorConfig(env="affsim/Touch-v0", episodes=1)
    (row,) = measure(cfg)
    assert row.seed == 1000 and row.steps > 100  # settling alone is hundreds of steps
    assert 0 < row.compile and 0 < row.renders and 0 < row.physics
    assert row.episode > row.floor  # the episode does everything the floor does, and more
    body = report(cfg, [row], load=0.0)
    assert "x the floor" in body and f"the episode's {row.steps} mj_step calls" in body
    assert mujoco.mj_step is _StepCounter()._real  # the counter is gone after the episode


def test_the_step_counter_counts_nstep_and_restores_mj_step() -> None:
    m = mujoco.MjModel.from_xml_string("<mujoco><worldbody/></mujoco>")
    d = mujoco.MjData(m)
    real = mujoco.mj_step
    with _StepCounter() as c:
        mujoco.mj_step(m, d)
        mujoco.mj_step(m, d, nstep=5)
    assert c.count == 6 and c.seconds > 0 and mujoco.mj_step is real
    assert d.time == pytest.approx(6 * m.opt.timestep)
