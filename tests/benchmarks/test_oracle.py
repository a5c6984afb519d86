"""The oracle benchmark's episodes: one real grasp and the redraw of hidden regions."""

from __future__ import annotations

from pathlib import Path

import pytest

from affsim.benchmarks import oracle
from affsim.benchmarks.oracle import (
    MIN_VISIBLE_POINTS,
    REDRAW_STRIDE,
    Episode,
    OracleConfig,
    _setup,
    run_episode,
)
from affsim.envs import config
from affsim.objects import make_object


def test_an_oracle_knife_grasp_lifts_by_the_handle() -> None:
    rec = run_episode(Episode("grasp", "Knife", "grasp", 0))
    assert rec["planned"] and rec["lifted_and_held"] and rec["success"]
    assert rec["in_region"] == 1.0 and rec["redraws"] == 0 and rec["blowup"] == ""


@pytest.mark.parametrize("seed", [0, 4])
def test_an_oracle_hat_is_lifted_by_its_brim(seed: int) -> None:
    # Hats rest crown-down; the planner pinches the brim's free edge with a
    # guessed far contact: square on seed 0's bucket hat, tilted on seed 4's
    # fedora, whose brim curls down to the table and hangs when lifted.
    assert make_object("Hat", seed).params["variant"] == ("bucket", "fedora")[seed > 0]
    rec = run_episode(Episode("grasp", "Hat", "grasp", seed))
    assert rec["planned"] and rec["lifted_and_held"] and rec["success"]
    assert rec["in_region"] == 1.0


def test_a_closed_dishwasher_asked_contain_is_redrawn() -> None:
    # Seed 6's dishwasher has its door shut: its tub ("contain") is hidden, so
    # the episode takes the next object of that seed, whose tub shows.
    assert "closed" in make_object("Dishwasher", 6).params["variant"]
    scene, _, scores, cloud, redraws = _setup(Episode("touch", "Dishwasher", "contain", 6))
    assert redraws == 1
    assert scene.obj.seed == 6 + REDRAW_STRIDE
    assert (scores >= 0.5).sum() >= MIN_VISIBLE_POINTS and len(cloud.points) == 4096


def test_oracle_touches_near_the_table_and_through_a_door_ajar_still_succeed() -> None:
    # Issue 23: the probe now stops at the table and refuses enclosed starts.
    # Seed 1's knife tip lies just above the table (the table stops the sweep
    # between two steps); seed 0's refrigerator is reached through a door
    # only slightly open, a slit that 26 ray directions did not find.
    for category, affordance in (("Knife", "stab"), ("Refrigerator", "contain")):
        rec = run_episode(Episode("touch", category, affordance, 1 if category == "Knife" else 0))
        assert rec["success"] and rec["start_blocked"] == "", (category, rec)


def test_the_oracle_uses_the_envs_grasp_pairs() -> None:
    assert oracle.GRASP_PAIRS is config.GRASP_PAIRS


def test_oracle_config_is_what_the_cli_parsed() -> None:
    cfg = OracleConfig(tasks="grasp", grasp_seeds=3, categories=("Mug", "Knife"))
    assert cfg.touch_seeds == 0 and cfg.out == Path("reports/oracle-grasp.json")
    assert cfg.command == (
        "python -m affsim.benchmarks.oracle --tasks grasp --workers 2 --grasp-seeds 3"
        " --categories Mug,Knife"
    )
    assert cfg.section[0] == "oracle-grasp"
    assert OracleConfig().out == Path("reports/oracle.json")
    with pytest.raises(ValueError, match="tasks"):
        OracleConfig(tasks="push")
